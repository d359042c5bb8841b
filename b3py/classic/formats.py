"""Reading classic Behavior3 files and telling their formats apart: editor 0.1.x and 0.2/0.3
tree exports, project exports with subtrees, the desktop editor's ``.b3`` files, behavior3js
``dump()`` output and node lists (``detect``, ``read_document``); a Behavior3 v2 tree is
recognised and handed on (``V2TreeFile``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from b3py.base import schemas
from b3py.base.errors import (
    LoadError,
    Problem,
    short_json,
)
from b3py.base.jsonfile import (
    read_source,
    surrogate_problems,
)


@dataclass
class Document:
    """A parsed file: its data, its detected format and where it came from."""

    data: Any
    format: str
    file: str
    base: str = ""  # pointer prefix of the part that holds the project or tree
    problems: list = field(default_factory=list)  # schema problems (lenient reads)
    warnings: list = field(default_factory=list)  # parse warnings (duplicate keys)

    @property
    def project(self) -> Any:
        return self.data if self.format != "editor .b3 file" else self.data.get("data")


def detect(data: Any) -> str | None:
    """The format of parsed data, from its content (the editor never reads version/scope)."""
    if isinstance(data, list):
        return "node list"
    if not isinstance(data, dict):
        return None
    if isinstance(data.get("root"), dict) and "nodes" not in data:
        return "behavior3 v2 tree"
    if isinstance(data.get("data"), dict) and ("trees" in data["data"] or
                                                data["data"].get("scope") == "project"):
        return "editor .b3 file"
    if data.get("scope") == "project" or "trees" in data:
        return "editor-0.3 project"
    if "nodes" in data or "root" in data:
        if "version" in data or data.get("scope") == "tree":
            return "editor-0.3 tree"
        nodes = data.get("nodes")
        entries = [n for n in nodes.values() if isinstance(n, dict)] if isinstance(nodes, dict) else []
        has_display = any("display" in n for n in entries) or "display" in data
        if not has_display:
            return "behavior3js dump"
        if any("parameters" in n for n in entries) or "id" not in data:
            return "editor-0.1 tree"
        return "editor-0.3 tree"
    return None


class V2TreeFile(LoadError):
    """Raised by the classic reader for a Behavior3 v2 tree; carries the parse, so the v2 reader
    (``b3py.v2``) goes on from it instead of reading the file again."""

    def __init__(self, problems: list[Problem], data: Any, parse_warnings: list[Problem]):
        super().__init__(problems)
        self.data = data
        self.parse_warnings = parse_warnings


def read_document(source: Any, lenient: bool = False, file: str | None = None,
                  _checked: bool = False) -> Document:
    """Parse and schema-check a file. Schema problems raise, unless ``lenient``: then they are
    kept in ``doc.problems`` so the structure checks can report theirs in the same pass.
    ``file`` names parsed data in messages."""
    parse_warnings: list[Problem] = []
    data, name = read_source(source, parse_warnings)
    if file is not None and name.startswith("<"):
        name = file
    if isinstance(source, (dict, list)) and not _checked:  # check what parse_json checks
        bad = surrogate_problems(data, name)
        if bad:
            raise LoadError(bad)
    fmt = detect(data)
    if fmt is None:
        raise LoadError([Problem(name, "", "not a Behavior3 file: expected an editor tree "
                                 "({root, nodes}), a project ({trees}), a .b3 file ({data}) or "
                                 f"a node list ([...]), got {short_json(data)}")])
    doc = Document(data, fmt, name, "/data" if fmt == "editor .b3 file" else "")
    if fmt == "behavior3 v2 tree":
        from b3py.v2 import NOT_RUNNABLE
        version = data.get("version")
        raise V2TreeFile([Problem(name, "", f"this is a Behavior3 v2 tree (the living editor's "
                                  f"format{', version ' + version if isinstance(version, str) else ''}"
                                  f"): {NOT_RUNNABLE}")], data, parse_warnings)
    probs = [] if _checked else list(schemas.check(data, schemas.FORMAT_SCHEMAS[fmt], name))
    if probs and not lenient:
        raise LoadError(probs)
    doc.problems = probs
    doc.warnings = parse_warnings
    return doc


def _clean_tree(t: Any, valid: bool = False) -> dict:
    """A tree object with only what the structure checks can read: entries that failed the
    schema are dropped or neutralised (their problems are already reported). ``valid``: the
    file passed its schema, so a node entry holding no null is already clean and is used as
    it is (no copy: a 100,001-node file has 100,001 of them)."""
    if not isinstance(t, dict):
        return {}
    nodes = t.get("nodes") if isinstance(t.get("nodes"), dict) else {}
    clean: dict[str, dict] = {}
    for k, n in nodes.items():
        if valid and None not in n.values():
            clean[k] = n
            continue
        if not isinstance(n, dict) or not isinstance(n.get("name"), str) or not n["name"]:
            # keep a placeholder so references to it are not reported a second time
            clean[k] = {"name": "", "_bad": True, "children": [],
                        **({"id": n["id"]} if isinstance(n, dict) and isinstance(n.get("id"), str)
                           else {})}
            continue
        c = dict(n)
        for key in ("title", "description"):
            if not isinstance(c.get(key), str):
                c.pop(key, None)
        if not isinstance(c.get("id"), str):
            c.pop("id", None)
        if not isinstance(c.get("properties"), dict):
            c["properties"] = {}
        if not isinstance(c.get("parameters"), dict):
            c.pop("parameters", None)
        if not isinstance(c.get("display"), dict):
            c.pop("display", None)
        ch = c.get("children")
        c["children"] = [x for x in ch if isinstance(x, str)] if isinstance(ch, list) else []
        if not isinstance(c.get("child"), str):
            c.pop("child", None)
        clean[k] = c
    out = {k: v for k, v in t.items() if k not in ("nodes", "root", "custom_nodes")}
    out["nodes"] = clean
    out["root"] = t.get("root") if isinstance(t.get("root"), str) else None
    cn = t.get("custom_nodes")
    out["custom_nodes"] = [d for d in cn if isinstance(d, dict) and isinstance(d.get("name"), str)
                           ] if isinstance(cn, list) else []
    for key in ("id", "title", "description"):
        if not isinstance(out.get(key), str):
            out.pop(key, None)
    if not isinstance(out.get("properties"), dict):
        out["properties"] = {}
    return out
