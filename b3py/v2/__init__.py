"""Behavior3 v2: the living editor line (zhandouxiaojiji's Electron editor, the VS Code editor,
npm ``behavior3``): tree files of every generation, node palettes, workspaces, checks, build.

What b3py does with v2 files today: read them (pre-1.8, 1.8.x, 1.8.5–2.0 with ``$id`` and
``$override``, 2.1+ with ``uuid``, ``variables`` and ``overrides``), resolve subtrees and
overrides as the VS Code editor does, check every node against the palette (names, groups, child
counts, typed arguments with ``oneof`` and ``options``, input/output slots, declared variables,
expressions) with every problem in one pass, draw them, and build them. Running v2 trees with
v2's own semantics: ``b3py.v2.load(path)`` gives a ``runtime.Tree`` driven as npm ``behavior3``
1.3.0 drives it (``runtime``, ``nodes``); ``b3py.load`` is for classic trees and says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from b3py.base.errors import LoadError, Problem
from b3py.v2.document import FORMAT, Resolved, check, is_v2, parse_tree, read_tree, resolve
from b3py.v2.palette import Palette, Workspace, find_workdir, read_palette, read_workspace

from . import learning as _learning  # noqa: F401  (registers the learning nodes)
from . import nodes as _nodes  # noqa: F401  (registers behavior3 1.3.0's built-in nodes)

__all__ = ["FORMAT", "Project", "is_v2", "load", "open_tree", "parse_tree", "read_palette",
           "read_tree", "resolve", "check"]

NOT_RUNNABLE = ("a v2 tree runs with v2's own semantics (the stack-resume driver of npm "
                "behavior3 1.3.0): load it with b3py.v2.load(path), or `b3py tick FILE`")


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
              workdir: str | Path | None = None, *, data: Any = None,
              parse_warnings: list | None = None, max_nodes: int | None = None,
              nodes: dict | None = None, runtime: bool = False) -> Project:
    """Read and check a v2 tree file: the work folder, palette and workspace found as the
    editors find them (or given); LoadError when the file itself cannot be read. ``data``:
    the file's parse, when the caller has it (``loader.V2TreeFile``). ``nodes``: the user's node
    classes (name → V2Node class), palette entries beside the palette file's. ``runtime``:
    also check it as it will run, against the node classes (the children a class takes where
    the palette does not say: behavior3 1.3.0 throws making a node with fewer), as ``load``
    and ``b3py validate`` do; the editors' own checks (``show``, ``build``) do not."""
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
    tf = read_tree(path, data=data, parse_warnings=parse_warnings)
    res = resolve(tf, wd, max_nodes)
    check_expr = bool(ws and ws.settings.get("checkExpr"))
    if pal is not None and nodes:
        pal = _with_classes(pal, nodes)
    from b3py.v2.runtime import NODE_CLASSES
    classes = {**NODE_CLASSES, **(nodes or {})} if runtime else None
    probs += check(res, pal, check_expr, classes)
    if pal is None and pal_path is None:
        from b3py.v2.palette import builtin_palette
        pal = _with_classes(builtin_palette(), nodes or {})
        probs = [p for p in probs if p.group != "unknown node name"] + \
            [p for p in check(res, pal, check_expr, classes) if p not in probs]
        if not nodes:
            probs.append(Problem(tf.file, "", "no node palette (node-config.b3-setting) beside "
                                 "the tree or its workspace: checked against b3py's built-in "
                                 "palette (behavior3 1.3.0's nodes and the learning nodes); give "
                                 "--palette FILE, or your node classes, for your own nodes",
                                 "warning"))
    return Project(res, pal, ws, list(dict.fromkeys(probs)))


def _with_classes(pal: Palette, nodes: dict) -> Palette:
    """``pal`` with an entry for each given node class it does not define (the class's
    ``descriptor()``, as ``b3py nodes --format v2`` writes it): a class the user gives is a
    palette entry, so a tree using it checks without a palette file naming it."""
    from b3py.v2.palette import parse_palette
    extra = [cls.descriptor() for name, cls in nodes.items()
             if name not in pal.defs and hasattr(cls, "descriptor")]
    if not extra:
        return pal
    given = parse_palette(extra, "<the node classes given>")
    return Palette(pal.file, {**pal.defs, **given.defs}, pal.warnings)


def load(source: str | Path, context: Any = None, *, palette: str | Path | None = None,
         nodes: dict | None = None, seed: Any = None, declared: bool = False,
         data: Any = None, tick_budget: int | None = None, max_nodes: int | None = None) -> Any:
    """A v2 tree ready to tick: read, resolved, checked (LoadError with every error), built as
    the editors build it, and made into node objects (built-ins plus ``nodes``: name → class,
    or a ``b3py.Registry`` holding V2Node classes).
    ``context``: share one between trees (time, timers, events); default: a new one.
    ``declared``: palette nodes without a class get stand-ins (actions and conditions succeed,
    composites run as Sequence, decorators return their child's status).
    ``max_nodes``: most nodes the tree may have with its subtrees inlined (default 1,000,000,
    counted before inlining). ``tick_budget``: node executions one tick may spend (default
    1,000,000) before it ends with ``error`` naming the node (``tree.exhausted``)."""
    from b3py.v2.build import build_tree
    from b3py.v2.runtime import Context, Tree, V2Error
    if hasattr(nodes, "v2_classes"):  # a b3py.Registry: its v2 node classes
        nodes = nodes.v2_classes()
    proj = open_tree(source, palette, data=data, max_nodes=max_nodes, nodes=nodes,
                     runtime=True)
    if proj.errors:
        raise LoadError(proj.errors)
    data = build_tree(proj.tree, proj.palette, to_run=True)  # (export: false too)
    ctx = context if context is not None else Context(nodes, seed=seed)
    if nodes and context is not None:
        ctx.node_classes.update(nodes)
    if declared and proj.palette is not None:
        from b3py.v2.nodes import stand_in
        for name, d in proj.palette.defs.items():
            if name not in ctx.node_classes:
                ctx.node_classes[name] = stand_in(name, d.type)
    name = str(data.get("name") or Path(str(source)).stem)
    missing = _without_class(proj.tree.root, ctx.node_classes)
    if missing:
        raise LoadError(missing)
    from b3py.base.limits import room_for
    room_for(_depth(data["root"]))  # creating and ticking recurse once per level
    try:
        root = ctx.create(data["root"], name)
    except (V2Error, ValueError) as e:
        msg = str(e)
        if "is not registered" in msg:
            from b3py.base.errors import hint
            msg += "; " + hint("give its class with nodes={name: YourV2Node}, or declared=True "
                               "for stand-ins", "give its class with --nodes module:attr, or "
                               "--declared for stand-ins")
        raise LoadError([Problem(proj.tree.main.file, "", msg)]) from None
    tree = Tree(ctx, root, name)
    tree.warnings = proj.warnings
    if tick_budget is not None:
        tree.tick_budget = tick_budget
    return tree


def _depth(root: dict) -> int:
    deepest, stack = 0, [(root, 1)]
    while stack:
        n, d = stack.pop()
        deepest = max(deepest, d)
        stack.extend((c, d + 1) for c in n.get("children") or [])
    return deepest


def _without_class(root: Any, classes: dict) -> list[Problem]:
    """Every node the runtime would build that has no class, where it is written."""
    from b3py.base.errors import hint
    out = []
    stack = [root]
    while stack:
        n = stack.pop()
        if n.data.get("disabled"):
            continue  # not constructed
        if n.name not in classes:
            out.append(Problem(n.file, n.ptr + "/name", f"no class for node {n.name!r}: " + hint(
                "give it with nodes={name: YourV2Node}, or declared=True for stand-ins",
                "give it with --nodes module:attr, or --declared for stand-ins"),
                group="classless node name", subject=n.name))
        stack.extend(reversed(n.children))
    return out
