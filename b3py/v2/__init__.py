"""Behavior3 v2: the living editor line (zhandouxiaojiji's Electron editor, the VS Code editor,
npm ``behavior3``): tree files of every generation, node palettes, workspaces, checks, build.

What b3py does with v2 files today: read them (pre-1.8, 1.8.x, 1.8.5–2.0 with ``$id`` and
``$override``, 2.1+ with ``uuid``, ``variables`` and ``overrides``), resolve subtrees and
overrides as the VS Code editor does, check every node against the palette (names, groups, child
counts, typed arguments with ``oneof`` and ``options``, input/output slots, declared variables,
expressions) with every problem in one pass, draw them, and build them. Running v2 trees with
v2's own semantics (the stack-resume driver of ``behavior3`` 1.3.0) is not available yet:
``b3py.load`` and ``b3py tick`` say so.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import LoadError, Problem
from .document import FORMAT, Resolved, check, is_v2, parse_tree, read_tree, resolve
from .palette import Palette, Workspace, find_workdir, read_palette, read_workspace

__all__ = ["FORMAT", "Project", "is_v2", "open_tree", "parse_tree", "read_palette", "read_tree",
           "resolve", "check"]

NOT_RUNNABLE = ("running Behavior3 v2 trees (the stack-resume semantics of npm behavior3 "
                "1.3.0) is not available yet; b3py checks, draws and builds them: "
                "`b3py validate`, `b3py show`, `b3py build`")


@dataclass
class Project:
    """A v2 tree with what it is read against: its work folder, palette and workspace."""

    tree: Resolved
    palette: Palette | None
    workspace: Workspace | None
    problems: list[Problem]  # errors and warnings, in one list

    @property
    def errors(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "error"]

    @property
    def warnings(self) -> list[Problem]:
        return [p for p in self.problems if p.severity != "error"]


def open_tree(path: str | Path, palette: str | Path | None = None,
              workdir: str | Path | None = None) -> Project:
    """Read and check a v2 tree file: the work folder, palette and workspace found as the
    editors find them (or given); LoadError when the file itself cannot be read."""
    found_dir, found_pal, found_ws = find_workdir(path)
    wd = Path(workdir) if workdir is not None else found_dir
    probs: list[Problem] = []
    pal = None
    pal_path = Path(palette) if palette is not None else found_pal
    if pal_path is not None:
        try:
            pal = read_palette(pal_path)
            probs += pal.warnings
        except LoadError as e:
            probs += e.problems
    ws = None
    if found_ws is not None and workdir is None:
        try:
            ws = read_workspace(found_ws)
        except LoadError as e:
            probs += e.problems
    tf = read_tree(path)
    res = resolve(tf, wd)
    check_expr = bool(ws and ws.settings.get("checkExpr"))
    probs += check(res, pal, check_expr)
    if pal is None and pal_path is None:
        probs.append(Problem(tf.file, "", "no node palette (node-config.b3-setting) beside the "
                             "tree or its workspace: node names, arguments and slots are not "
                             "checked (give --palette FILE)", "warning"))
    return Project(res, pal, ws, list(dict.fromkeys(probs)))
