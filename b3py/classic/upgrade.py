"""``b3py upgrade``: an editor 0.1.x tree rewritten as the editor 0.3.0 export of the same tree.

What editor 0.3.0 itself does when it imports a 0.1.x file and exports it again
(behavior3-samples/README.md): ``version``/``scope``/``id`` added, every node in the 0.3.0 key
order, custom nodes with ``version``, ``scope`` and ``properties``, positions on the 12-px grid.
One thing more than the editor: each node's 0.1.x ``parameters`` move into its ``properties``
(a property already set wins), so a bounded ``maxLoop`` stays bounded under behavior3js 0.2+,
which reads only properties. The id is derived from the file's content, so upgrading twice gives
the same file.
"""

from __future__ import annotations

import json
import uuid
from typing import Any

from b3py.base.errors import LoadError, Problem
from b3py.classic.loader import read_document

VERSION = "0.3.0"
NODE_KEYS = ("id", "name", "title", "description", "properties", "display", "children", "child")


def _snap(v: Any) -> Any:
    return int(round(v / 12.0)) * 12 if isinstance(v, (int, float)) and not isinstance(v, bool) \
        else v


def upgrade(source: Any) -> tuple[dict, list[str]]:
    """(the 0.3.0 document, what changed) for a 0.1.x tree file."""
    doc = read_document(source)
    if doc.format != "editor-0.1 tree":
        raise LoadError([Problem(doc.file, "", f"this is {'an' if doc.format[0] in 'aeiou' else 'a'}"
                                 f" {doc.format} file, not an editor 0.1.x tree: nothing to upgrade")])
    data = doc.data
    notes: list[str] = []
    moved = 0
    nodes: dict[str, dict] = {}
    for key, n in (data.get("nodes") or {}).items():
        props = dict(n.get("parameters") or {})
        for k in props:
            if k in (n.get("properties") or {}):
                notes.append(f"/nodes/{key}/parameters/{k}: kept the property's value "
                             f"{json.dumps(n['properties'][k])} over the parameter's "
                             f"{json.dumps(props[k])}")
        moved += sum(1 for k in props if k not in (n.get("properties") or {}))
        props.update(n.get("properties") or {})
        out = {"id": n.get("id", key), "name": n.get("name"), "title": n.get("title", n.get("name")),
               "description": n.get("description", ""), "properties": props}
        d = n.get("display")
        if isinstance(d, dict):
            out["display"] = {k: _snap(v) for k, v in d.items()}
        else:
            out["display"] = {"x": 0, "y": 0}
        if "children" in n:
            out["children"] = list(n["children"])
        if n.get("child"):
            out["child"] = n["child"]
        out.update({k: v for k, v in n.items() if k not in (*NODE_KEYS, "parameters")})
        nodes[key] = out
    custom = []
    for c in data.get("custom_nodes") or []:
        entry = {"version": VERSION, "scope": "node", "name": c.get("name"),
                 "category": c.get("category"), "title": c.get("title")}
        if "description" in c:
            entry["description"] = c["description"]
        entry["properties"] = {**(c.get("parameters") or {}), **(c.get("properties") or {})}
        custom.append(entry)
    blob = json.dumps(data, sort_keys=True, ensure_ascii=False).encode()
    tid = data.get("id") or str(uuid.uuid5(uuid.NAMESPACE_URL, "b3py-upgrade:" + blob.hex()[:4096]
                                           + str(len(blob))))
    out_doc = {"version": VERSION, "scope": "tree", "id": tid, "title": data.get("title", ""),
               "description": data.get("description", ""), "root": data.get("root"),
               "properties": dict(data.get("properties") or {}), "nodes": nodes,
               "display": data.get("display") or {"camera_x": 0, "camera_y": 0, "camera_z": 1,
                                                  "x": 0, "y": 0},
               "custom_nodes": custom}
    notes.insert(0, f"moved {moved} parameter(s) into properties; {len(nodes)} node(s), "
                 f"{len(custom)} custom node declaration(s)")
    return out_doc, notes
