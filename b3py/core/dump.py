"""A tree as editor 0.3.0 JSON data (``BehaviorTree.dump``): what ``b3py.save`` writes and the
Behavior3 editor imports.

Children keep their order, nodes keep ids, titles, descriptions, properties and positions; every
node gets a ``display`` (the editor's importer needs one). Nodes without a position are laid out
left to right by depth and top to bottom by child order, on the editor's 12-px grid. A tree that
uses subtrees is written as a project whose used trees come first (the editor can only open
that order).
"""

from __future__ import annotations

import math
from typing import Any

from b3py.core.node import BaseNode, SubTree
from b3py.core.status import COMPOSITE, DECORATOR

VERSION = "0.3.0"
EDITOR_BUILTINS = {"Sequence", "Priority", "MemSequence", "MemPriority", "Inverter", "Limiter",
                   "MaxTime", "Repeater", "RepeatUntilFailure", "RepeatUntilSuccess", "Failer",
                   "Succeeder", "Runner", "Error", "Wait"}
DX, DY = 204, 96


def _snap(v: float) -> int:
    return int(round(v / 12.0)) * 12


def _layout(root: BaseNode | None) -> dict[int, dict]:
    pos: dict[int, dict] = {}
    if root is None:
        return pos
    row = [0]

    def place(n: BaseNode, depth: int) -> float:
        kids = [] if isinstance(n, SubTree) else (n.children or ([n.child] if n.child else []))
        if kids:
            ys = [place(k, depth + 1) for k in kids]
            y = (ys[0] + ys[-1]) / 2
        else:
            y = row[0] * DY
            row[0] += 1
        pos[id(n)] = {"x": DX * depth, "y": y}
        return y

    place(root, 1)
    mid = (row[0] - 1) * DY / 2
    for p in pos.values():
        p["y"] = _snap(p["y"] - mid)
    return pos


def _position(d: Any) -> bool:
    """A display with finite numeric x and y (anything else is laid out afresh)."""
    if not isinstance(d, dict):
        return False
    for k in ("x", "y"):
        v = d.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return False
        if isinstance(v, float) and not math.isfinite(v):
            return False
    return True


def _strip(node_id: str, prefix: str) -> str:
    return node_id[len(prefix):] if prefix and node_id.startswith(prefix) else node_id


def _node_entries(root: BaseNode | None, prefix: str, used: dict[str, type]) -> dict[str, dict]:
    out: dict[str, dict] = {}
    auto = _layout(root)
    if root is None:
        return out
    stack = [root]
    while stack:
        n = stack.pop()
        nid = _strip(n.id, prefix)
        is_ref = isinstance(n, SubTree)
        name = n.tree_id if is_ref else type(n).name  # type: ignore[attr-defined]
        if not is_ref:
            used.setdefault(name, type(n))
        d = n.display if _position(n.display) else auto.get(id(n))
        e: dict[str, Any] = {"id": nid, "name": name, "title": n.title,
                             "description": n.description or "",
                             "properties": {} if is_ref else dict(n.properties),
                             "display": {"x": d["x"], "y": d["y"]} if d else {"x": 0, "y": 0}}
        if n.category == COMPOSITE:
            e["children"] = [_strip(c.id, prefix) for c in n.children]
            stack.extend(reversed(n.children))
        elif n.category == DECORATOR and n.child is not None:
            e["child"] = _strip(n.child.id, prefix)
            stack.append(n.child)
        out[nid] = e
    return out


def _raw_orphans(spec: dict | None, have: dict[str, dict]) -> dict[str, dict]:
    if not spec:
        return {}
    return {k: v for k, v in (spec.get("nodes") or {}).items() if k not in have}


def _tree_obj(tid: str, title: str, desc: str, props: dict, root: BaseNode | None,
              prefix: str, spec: dict | None, used: dict[str, type]) -> dict:
    nodes = _node_entries(root, prefix, used)
    nodes.update(_raw_orphans(spec, nodes))
    disp = (spec or {}).get("display") or {"camera_x": 0, "camera_y": 0, "camera_z": 1,
                                           "x": 0, "y": 0}
    return {"version": VERSION, "scope": "tree", "id": tid, "title": title, "description": desc,
            "root": _strip(root.id, prefix) if root is not None else None,
            "properties": dict(props), "nodes": nodes, "display": disp}


def declared_entry(d: dict) -> dict:
    """A custom_nodes entry read from a file, written back with the 0.3.0 keys first."""
    rest = {k: v for k, v in d.items() if k not in ("version", "scope")}
    return {"version": d.get("version", VERSION), "scope": "node", **rest}


def custom_node_entry(name: str, cls: type) -> dict:
    """The editor's custom_nodes entry for a registered class, properties with defaults."""
    return {"version": VERSION, "scope": "node", "name": name, "category": cls.category,
            "title": cls.title or name, "description": (cls.__doc__ or "").strip().split("\n")[0]
            or None, "properties": {p.key: p.default for p in cls.props}}


def dump_tree(tree: Any) -> dict:
    """The tree as an editor 0.3.0 tree export, or a project export when it has subtrees."""
    doc = tree.source
    specs: dict[str, dict] = {}
    declared: dict = getattr(tree, "declared", {}) or {}
    main_spec = None
    if doc is not None:
        proj = doc.project
        trees = proj.get("trees") if isinstance(proj, dict) and "trees" in proj else [proj]
        for t in trees:
            if t.get("id"):
                specs[t["id"]] = t
        main_spec = trees[getattr(tree, "selected_index", 0)]
    used: dict[str, type] = {}
    tid = tree.file_id or tree.id
    # subtrees, used trees first (post-order), each once
    sub: list[dict] = []
    done: set[str] = {tid}

    def visit(n: BaseNode) -> None:
        for k in n.children or ([n.child] if n.child is not None else []):
            visit(k)
        if isinstance(n, SubTree) and n.tree_id not in done:
            done.add(n.tree_id)
            spec = specs.get(n.tree_id, {})
            sub.append(_tree_obj(n.tree_id, spec.get("title") or n.title,
                                 spec.get("description") or "", spec.get("properties") or {},
                                 n.child, n.id + "/", spec, used))

    if tree.root is not None:
        visit(tree.root)
    main = _tree_obj(tid, tree.title, tree.description, tree.properties, tree.root, "",
                     main_spec, used)
    if tree.display:
        main["display"] = tree.display
    # trees that only orphan blocks use are not built, but the blocks still name them: write
    # them as the file has them, so that what is written loads again
    pending = [main, *sub]
    while pending:
        t = pending.pop()
        for n in t["nodes"].values():
            name = n.get("name") if isinstance(n, dict) else None
            if isinstance(name, str) and name in specs and name not in done:
                done.add(name)
                raw = {k: v for k, v in specs[name].items() if k != "custom_nodes"}
                raw = {"version": VERSION, "scope": "tree", **raw}
                sub.insert(0, raw)
                pending.append(raw)
    custom = [declared_entry(declared[n]) if n in declared else custom_node_entry(n, c)
              for n, c in used.items() if n not in EDITOR_BUILTINS]
    custom += [declared_entry(d) for n, d in declared.items()  # orphan-only declarations too
               if n not in used and n not in EDITOR_BUILTINS]
    if not sub:
        main["custom_nodes"] = custom
        return main
    return {"version": VERSION, "scope": "project", "selectedTree": tid, "trees": [*sub, main],
            "custom_nodes": custom}
