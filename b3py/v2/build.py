"""``b3py build``: what the editors' build writes, without the editor.

For each tree: subtrees inlined and patched (``document.resolve``), argument defaults filled,
ids renumbered depth-first from 1 with the tree's ``prefix``, ``name`` set to the file's base
name, every ``$``-key dropped (and ``uuid``, ``overrides``), input/output lists padded to the
palette's slots and cut to them (unless variadic), arguments in the palette's order, leaves given
``children: []``; trees with ``export: false`` are skipped. Written as the editors write it:
``JSON.stringify(tree, null, 2)`` (two-space indent, UTF-8, no final newline), atomically.
Trees of the 2.1+ generation get the VS Code editor's tree keys in its order (version, name,
desc, prefix, export, group, variables, custom, root); older ones keep their own keys, as the
Electron editor does.
The build stops at nothing: every problem of every tree is reported at the end, and the exit
status says whether there were errors.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from b3py.v2.document import Node, Resolved
from b3py.v2.expr import _js_numbers  # noqa: F401  (its old place)
from b3py.v2.palette import NO_DEFAULT, Palette

NODE_KEYS = ("id", "name", "desc", "args", "input", "output", "debug", "disabled", "path")
DROPPED = ("uuid", "overrides")


def node_data(n: Node, palette: Palette | None, counter: list[int], prefix: str) -> dict:
    d = palette.defs.get(n.name) if palette else None
    src = n.data
    out: dict[str, Any] = {"id": f"{prefix}{counter[0]}"}
    counter[0] += 1
    out["name"] = src.get("name")
    if src.get("desc"):
        out["desc"] = src["desc"]
    if d is None or d.args:
        given = src.get("args") if isinstance(src.get("args"), dict) else {}
        if d is None:
            args = dict(given)
        else:
            args = {}
            for a in d.args:
                v = given.get(a.name)
                if v is None and a.default is not NO_DEFAULT:
                    v = a.default
                if v is not None:
                    args[a.name] = v
        if args or (d is not None and d.args):
            out["args"] = args
    elif d is not None and "args" in d.raw:
        out["args"] = {}
    for kind in ("input", "output"):
        given = src.get(kind) if isinstance(src.get(kind), list) else None
        slots = (d.input if kind == "input" else d.output) if d else None
        if slots:
            vals = [v if isinstance(v, str) else "" for v in (given or [])]
            vals += [""] * (len(slots) - len(vals))
            if not d.variadic(slots):
                vals = vals[:len(slots)]
            out[kind] = vals
        elif d is None and given is not None:
            out[kind] = given
    for k in ("debug", "disabled"):
        if src.get(k):
            out[k] = True
    if src.get("path"):
        out["path"] = src["path"]
    out["children"] = [node_data(c, palette, counter, prefix) for c in n.children]
    return out


def build_tree(res: Resolved, palette: Palette | None, *, to_run: bool = False) -> dict | None:
    """The build output of one resolved tree (None for ``export: false``, which the editors'
    build skips; ``to_run``: built all the same, a tree in progress is still run and ticked)."""
    data = res.main.data
    if data.get("export") is False and not to_run:
        return None
    prefix = data.get("prefix") if isinstance(data.get("prefix"), str) else ""
    name = res.main.path.stem if res.main.path is not None else data.get("name")
    if res.main.generation == "2.1+":
        # the VS Code editor's build model (createBuildDataWithContext): these keys, this order
        tf = res.main
        out: dict[str, Any] = {
            "version": data.get("version"), "name": name, "desc": data.get("desc", ""),
            "prefix": prefix, "export": data.get("export", True),
            "group": list(data.get("group") or []),
            "variables": {"imports": tf.imports,
                          "locals": [dict(v) for v in ((data.get("variables") or {}).get("locals")
                                                       or data.get("vars") or [])
                                     if isinstance(v, dict)]},
            "custom": dict(data.get("custom") or {})}
    else:  # the Electron editor's: the file's own keys, in its order
        out = {k: v for k, v in data.items() if not k.startswith("$") and k not in DROPPED}
        out["name"] = name
    out["root"] = node_data(res.root, palette, [1], prefix)
    return out


def dumps(tree: dict) -> str:
    """``JSON.stringify(tree, null, 2)``."""
    return json.dumps(_js_numbers(tree), indent=2, ensure_ascii=False)


def tree_files(workdir: Path) -> list[Path]:
    """The tree files of a work folder: every ``*.json`` under it (as both editors' builds
    walk it; files that are not v2 trees are passed over by the caller), sorted."""
    return sorted(p for p in workdir.rglob("*.json")
                  if not any(part.startswith(".") or part == "node_modules"
                             for part in p.relative_to(workdir).parts))
