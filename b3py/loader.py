"""Reading Behavior3 files: detect the format, check it in one pass, build the tree.

Every defect found is collected with the file, a JSON pointer and what was expected, and raised
together as one ``LoadError``. Nothing else escapes: user node constructors that raise are
reported as problems too.
"""

from __future__ import annotations

import json
import os
import re
import stat
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import schemas
from .analysis import loop_problems
from .errors import (
    B3Error,
    LoadError,
    Problem,
    _Collector,
    hint,
    non_finite,
    pointer,
    short_json,
    walk,
)
from .node import BaseNode, SubTree
from .registry import Registry
from .status import CATEGORIES, COMPOSITE, DECORATOR
from .tree import BehaviorTree

#: Deepest tree b3py loads (subtrees expanded). A tree raises the interpreter's recursion limit
#: to what its depth needs when it is built (``tree.room_for``); 2,000 levels is 6,000 frames,
#: well inside the C stack of CPython 3.10 (3.11+ does not use the C stack for them).
MAX_DEPTH = 2000


def max_depth() -> int:
    """Deepest tree the runtime ticks: each level costs up to three Python frames."""
    return MAX_DEPTH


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


#: Largest JSON file b3py reads (a 1 M-node tree is about 250 MB).
MAX_FILE_BYTES = 1 << 30


def read_source(source: Any, warnings: list | None = None) -> tuple[Any, str]:
    """Parse ``source`` (a path, a JSON string or parsed data); return (data, display name).
    Parse warnings (duplicate keys) go to ``warnings``."""
    if isinstance(source, (dict, list)):
        return source, "<data>"
    if isinstance(source, os.PathLike) or (isinstance(source, str) and
                                           not source.lstrip().startswith(("{", "["))):
        path = Path(source)
        name = str(source)
        try:
            st = os.stat(path)
            if not stat.S_ISREG(st.st_mode) and not stat.S_ISDIR(st.st_mode):
                raise LoadError([Problem(name, "", "not a regular file (a device, pipe or "
                                         "socket): refused, it could block or never end")])
            if st.st_size > MAX_FILE_BYTES:
                raise LoadError([Problem(name, "", f"{st.st_size:,} bytes: over the limit of "
                                         f"{MAX_FILE_BYTES:,} for a JSON file")])
            text = path.read_text(encoding="utf-8-sig")
        except FileNotFoundError:
            raise LoadError([Problem(name, "", "no such file")]) from None
        except IsADirectoryError:
            raise LoadError([Problem(name, "", "is a directory, expected a JSON file")]) from None
        except (OSError, UnicodeDecodeError) as e:
            raise LoadError([Problem(name, "", f"cannot read: {e}")]) from None
        return parse_json(text, name, warnings), name
    if isinstance(source, (str, bytes)):
        text = source.decode("utf-8", "replace") if isinstance(source, bytes) else source
        return parse_json(text, "<string>", warnings), "<string>"
    raise LoadError([Problem("<data>", "", f"expected a path, a JSON string or parsed JSON, got "
                             f"{type(source).__name__}")])


class _OutOfRange(float):
    """A JSON number too large for a float (``1e999``), kept to report where it is."""

    text = ""


_SURROGATE = re.compile(r"\\u[dD][89a-fA-F][0-9a-fA-F]{2}")
# a float literal that may exceed a float's range: a 3-digit exponent or 300 digits in a row
_HUGE = re.compile(r"[eE]\+?\d{3}|\d{300}")


def _lone_surrogate(s: Any) -> bool:
    if not isinstance(s, str):
        return False
    try:
        s.encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


def _printable_ptr(ptr: str) -> str:
    return ptr.encode("utf-8", "backslashreplace").decode("utf-8")


def surrogate_problems(data: Any, name: str) -> list[Problem]:
    """Strings (and keys) holding a lone UTF-16 surrogate: no output can carry them."""
    probs = []
    for ptr, is_key, v in walk(data):
        if _lone_surrogate(v):
            what = "a key" if is_key else "the string"
            probs.append(Problem(name, _printable_ptr(ptr), f"{what} holds a lone UTF-16 "
                                 "surrogate (\\ud800-\\udfff): not text any output can carry"))
    return probs


def parse_json(text: str, name: str, warnings: list | None = None) -> Any:
    """Parse JSON strictly: no NaN/Infinity, no numbers beyond a float's range, no lone
    surrogates (``"\\ud800"``: no output could carry them), each with its pointer. Duplicate keys
    (the last one wins, as everywhere) are warnings with their pointer when ``warnings`` is
    given."""
    def no_constants(c: str) -> Any:
        raise ValueError(f"{c} is not JSON")
    big: list[_OutOfRange] = []
    dups: list[tuple[dict, list[str]]] = []

    def number(s: str) -> float:
        v = float(s)
        if v != v or v in (float("inf"), float("-inf")):
            m = _OutOfRange(v)
            m.text = s
            big.append(m)
            return m
        return v

    def pairs(kv: list[tuple[str, Any]]) -> dict:
        d = dict(kv)
        if len(d) != len(kv):
            seen: set[str] = set()
            again = []
            for k, _ in kv:
                if k in seen:
                    again.append(k)
                seen.add(k)
            dups.append((d, again))
        return d
    # the hooks are Python calls per number and per object: used only where they can matter
    # (a number that may not fit a float; duplicate keys someone will be told about)
    hooks: dict[str, Any] = {}
    if _HUGE.search(text):
        hooks["parse_float"] = number
    if warnings is not None:
        hooks["object_pairs_hook"] = pairs
    try:
        data = json.loads(text, parse_constant=no_constants, **hooks)
    except json.JSONDecodeError as e:
        raise LoadError([Problem(name, "", f"invalid JSON at line {e.lineno}, column {e.colno}: "
                                 f"{e.msg}")]) from None
    except (ValueError, RecursionError) as e:
        raise LoadError([Problem(name, "", f"invalid JSON: {e}")]) from None
    probs: list[Problem] = []
    if big:
        probs += [Problem(name, p, f"number {getattr(v, 'text', v)} is out of range: JSON numbers "
                          "here must fit a 64-bit float (at most about 1.8e308)")
                  for p, v in non_finite(data)]
    if _SURROGATE.search(text):
        probs += surrogate_problems(data, name)
    if probs:
        raise LoadError(sorted(set(probs), key=lambda p: p.pointer))
    if dups and warnings is not None:
        where = {id(d): ks for d, ks in dups}
        found = [(ptr, where[id(v)]) for ptr, is_key, v in walk(data)
                 if not is_key and isinstance(v, dict) and id(v) in where]
        for ptr, ks in sorted(found):
            for k in ks:
                warnings.append(Problem(name, (ptr if ptr != "/" else "") + pointer(k),
                                        f"duplicate key {k!r}: only its last value is used",
                                        "warning", "duplicate key", k))
    return data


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
        from .v2 import NOT_RUNNABLE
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


def _a(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word


# ---- checking one tree ------------------------------------------------------------------
@dataclass
class TreeInfo:
    """What checking a tree found: resolved classes, structure and problems."""

    spec: dict
    ptr: str  # pointer of the tree object
    classes: dict[str, Any] = field(default_factory=dict)  # key -> class or ("tree", id)
    kids: dict[str, list[str]] = field(default_factory=dict)
    reachable: list[str] = field(default_factory=list)
    ok: bool = True
    deepest: int = 0  # levels of the tree as reached from its root (subtrees not expanded)
    refs: list[tuple[str, int]] = field(default_factory=list)  # (subtree id, level) of its blocks


class _Checker:
    def __init__(self, doc: Document, registry: Registry, compat: bool, declared: bool,
                 draw: bool = False):
        self.doc = doc
        self.draw = draw  # unknown names become stand-ins shaped as the file says (show)
        self.col = _Collector(doc.file)
        self.col.warnings.extend(doc.warnings)
        self.registry = registry
        self.compat = compat
        proj = doc.project if isinstance(doc.project, dict) else {}
        if doc.format.endswith(("project", "file")):
            raw = proj.get("trees") if isinstance(proj.get("trees"), list) else []
            self.trees: list[dict] = [_clean_tree(t, not doc.problems) for t in raw]
        else:
            self.trees = [_clean_tree(proj, not doc.problems)]
        self.tree_ptrs = ([f"{doc.base}/trees/{i}" for i in range(len(self.trees))]
                          if doc.format.endswith(("project", "file")) else [""])
        self.tree_ids = {t.get("id"): i for i, t in enumerate(self.trees) if t.get("id")}
        custom = proj.get("custom_nodes") if isinstance(proj.get("custom_nodes"), list) else []
        entries = [(f"{doc.base}/custom_nodes/{j}", d) for j, d in enumerate(custom)]
        for t, tp in zip(self.trees, self.tree_ptrs):
            raw_cn = t.get("custom_nodes") or []
            entries += [(f"{tp}/custom_nodes/{j}", d) for j, d in enumerate(raw_cn)]
        self.declared = {}
        self.declared_ptr: dict[str, str] = {}
        for dp, d in entries:
            if isinstance(d, dict) and isinstance(d.get("name"), str):
                self.declared[d["name"]] = d
                self.declared_ptr.setdefault(d["name"], dp)
        self._shadowed_declarations()
        if declared or draw:
            self.registry = registry.copy()
            self.registry.add_stand_ins(self.declared.values())
        self.infos: dict[int, TreeInfo] = {}

    def _shadowed_declarations(self) -> None:
        """A custom_nodes declaration whose name is a b3py built-in: the built-in runs. Silent
        when the declaration is the built-in's own (same category, only its properties), as
        ``b3py nodes --format editor`` writes for the editor."""
        for name, d in self.declared.items():
            if not self.registry.is_builtin(name):
                continue
            cls = self.registry.get(name)
            dc = d.get("category") if isinstance(d.get("category"), str) else COMPOSITE
            dprops = d.get("properties") if isinstance(d.get("properties"), dict) else {}
            known = {p.key for p in cls.props}  # type: ignore[union-attr]
            extra = [k for k in dprops if k not in known]
            if dc == cls.category and not extra:  # type: ignore[union-attr]
                continue
            what = f"{_a(dc)}" + (f" with properties {', '.join(map(repr, extra))}" if extra else "")
            has = ", ".join(p.key for p in cls.props) or "none"  # type: ignore[union-attr]
            self.col.warn(f"{self.declared_ptr[name]}/name",
                          f"custom_nodes declares {name!r} as {what}, but {name!r} is b3py's "
                          f"built-in {cls.category} and the built-in runs (its properties: "  # type: ignore[union-attr]
                          f"{has}); rename the custom node, or register your class for it "
                          + hint("(names={" + repr(name) + ": YourClass})",
                                 "(--nodes module:attr)"),
                          "shadowed declaration", name)

    def _node_class(self, key: str, ns: dict, name: str, at: Callable[[str], str]
                    ) -> tuple[Any, Any]:
        """The class (or ("tree", id)) and category of one node entry, each problem reported
        at the entry; (None, None) when there is no class for it."""
        cls: Any = self.registry.get(name)
        if cls is None and name in self.tree_ids:
            cls = ("tree", name)
        if cls is None and self.draw and name:
            from .registry import stand_in
            shape = (COMPOSITE if ns.get("children") else
                     DECORATOR if ns.get("child") else "action")
            cls = stand_in(name, shape)
            self.registry._custom[name] = cls
            self.col.warn(f"{at(key)}/name", f"unknown node name {name!r} (neither registered "
                          f"nor declared in custom_nodes): drawn as {_a(shape)}, as the file "
                          "connects it", "unknown node name", name)
        if cls is None:
            hint_names = self.registry.suggest(name, [*self.declared, *self.tree_ids])
            msg = f"unknown node name {name!r}"
            if name in self.declared:
                d = self.declared[name]
                dc = d.get("category")
                dc = dc if isinstance(dc, str) and dc in CATEGORIES else COMPOSITE
                msg += (f": it is declared in custom_nodes as {_a(dc)} but no class is "
                        "registered for it; " + hint(
                            "pass names={" + repr(name) + ": YourClass}, or declared=True "
                            "for stand-ins", "register it with --nodes module:attr (or "
                            "--nodes ./file.py:attr), or use --declared stand-ins"))
            elif hint_names:
                msg += "; did you mean " + " or ".join(repr(h) for h in hint_names) + "?"
            else:
                msg += "; register a class for it " + hint(
                    "(names={" + repr(name) + ": YourClass})", "(--nodes module:attr)")
            self.col.error(f"{at(key)}/name", msg, "unknown node name", name)
        category = None if cls is None else ("tree" if isinstance(cls, tuple) else cls.category)
        d = self.declared.get(name)
        if d is not None and cls is not None and not isinstance(cls, tuple) and not cls.builtin:
            dc = d.get("category") or COMPOSITE
            if isinstance(dc, str) and dc in CATEGORIES and dc != category:
                self.col.error(f"{at(key)}/name", f"{name!r} is declared in custom_nodes as "
                               f"{_a(dc)}, but the registered class {cls.__name__} is "
                               f"{_a(category)}")
        return cls, category

    def _lost_parameters(self, key: str, ns: dict, name: str, params: dict,
                         at: Callable[[str], str]) -> None:
        lost = [k for k in params if k not in (ns.get("properties") or {})]
        if lost:
            self.col.warn(f"{at(key)}/parameters", "compat='behavior3js' ignores 0.1.x parameters "
                          f"as behavior3js 0.2.2 does: {', '.join(map(repr, lost))} not read "
                          "(the default mode reads them; `b3py upgrade` moves them to "
                          "properties)", "ignored 0.1.x parameter", name)

    def check_tree(self, i: int) -> TreeInfo:
        if i in self.infos:
            return self.infos[i]
        spec = self.trees[i]
        ptr = self.tree_ptrs[i]
        info = TreeInfo(spec, ptr)
        self.infos[i] = info
        err, warn = self.col.error, self.col.warn
        n_before = len(self.col.errors)
        nodes: dict = spec.get("nodes") or {}
        parents: dict[str, tuple[str, int]] = {}
        def at(key: str) -> str:  # a node's pointer, made only for a message
            return ptr + pointer("nodes", key)

        def ref_at(ref: tuple[str, int]) -> str:  # (parent key, child index or -1 for child)
            return f"{at(ref[0])}/child" if ref[1] < 0 else f"{at(ref[0])}/children/{ref[1]}"

        known: dict[str, tuple[Any, Any]] = {}  # name -> (class, category), found cleanly
        col = self.col
        for key, ns in nodes.items():
            name = ns["name"]
            hit = known.get(name)
            if hit is not None:
                cls, category = hit
                info.classes[key] = cls
            else:
                if ns.get("_bad"):  # its schema problem is reported; keep it for reachability
                    info.kids[key] = ()
                    continue
                said = len(col.errors) + len(col.warnings)
                cls, category = self._node_class(key, ns, name, at)
                if cls is not None:
                    info.classes[key] = cls
                    if len(col.errors) + len(col.warnings) == said:
                        known[name] = (cls, category)
            if "id" in ns and ns["id"] != key:
                err(f"{at(key)}/id", f"id {ns['id']!r} differs from its key {key!r} in /nodes; "
                    "children and root refer to nodes by key")
            children = ns.get("children") or ()
            child = ns.get("child") or None  # behavior3js treats "" as no child
            if not children and child is None:  # a leaf (most entries)
                info.kids[key] = ()
                params = ns.get("parameters")
                if params and self.compat:
                    self._lost_parameters(key, ns, name, params, at)
                continue
            if children and category not in (COMPOSITE, None):
                err(f"{at(key)}/children", f"{name!r} is {_a(category)}: only composites have children"
                    + ("; use child" if category == DECORATOR else ""))
                children = []
            if child is not None and category not in (DECORATOR, None):
                err(f"{at(key)}/child", f"{name!r} is {_a(category)}: only decorators have a child"
                    + ("; use children" if category == COMPOSITE else ""))
                child = None
            kid_keys = []
            for j, c in enumerate(children if child is None else (*children, child)):
                if child is not None and j == len(children):
                    j = -1
                if c not in nodes:
                    err(ref_at((key, j)), f"no node with id {c!r} in {ptr}/nodes")
                    continue
                if c in parents:
                    err(ref_at((key, j)), f"node {c!r} has two parents: {ref_at(parents[c])} and "
                        f"{ref_at((key, j))}; a node has one parent (give the second use its own "
                        "node)")
                    continue
                parents[c] = (key, j)
                kid_keys.append(c)
            info.kids[key] = kid_keys
            params = ns.get("parameters")
            if params and self.compat:
                self._lost_parameters(key, ns, name, params, at)
        root = spec.get("root") or None
        if root is None:
            if nodes:
                warn(f"{ptr}/root", "the tree has no root (nothing is connected to the editor's "
                     "Root block): ticking it returns ERROR")
        elif root not in nodes:
            err(f"{ptr}/root", f"no node with id {root!r} in {ptr}/nodes")
            root = None
        # reachability and cycles (iterative DFS keeps deep trees from exhausting the stack)
        seen: set[str] = set()
        order: list[str] = []
        classes, refs = info.classes, info.refs
        if root is not None:
            on_path: set[str] = set()
            stack: list[tuple[str, int]] = [(root, 0)]
            on_path.add(root)
            seen.add(root)
            order.append(root)
            deepest = 1
            cls = classes.get(root)
            if type(cls) is tuple:
                refs.append((cls[1], 1))
            while stack:
                k, j = stack[-1]
                kids = info.kids.get(k, [])
                if j >= len(kids):
                    stack.pop()
                    on_path.discard(k)
                    continue
                stack[-1] = (k, j + 1)
                c = kids[j]
                if c in on_path:
                    ring = [e for e, _ in stack]
                    ring = ring[ring.index(c):] + [c]
                    err(ref_at(parents[c]), f"cycle: node {c!r} is its own ancestor ("
                        + " → ".join(repr(e) for e in ring) + ")")
                    continue
                if c in seen:
                    continue
                seen.add(c)
                on_path.add(c)
                order.append(c)
                stack.append((c, 0))
                level = len(stack)
                if level > deepest:
                    deepest = level
                cls = classes.get(c)
                if type(cls) is tuple:
                    refs.append((cls[1], level))
            info.deepest = deepest
        info.reachable = order
        orphans = [k for k in nodes if k not in seen]
        for k in orphans:
            t = nodes[k].get("title")
            label = f"{nodes[k]['name']!r} node" + (f" {t!r}" if t and t != nodes[k]["name"] else "")
            warn(ptr + pointer("nodes", k), f"{label} is not reachable from the root (an "
                 "orphan): it is kept but never ticked", "orphan node", nodes[k]["name"])
        info.ok = len(self.col.errors) == n_before
        return info


# ---- expanded size ----------------------------------------------------------------------
#: Most nodes a tree may have once its subtrees are expanded (``max_nodes=``, ``--max-nodes``):
#: a 16 KB project whose trees each use the next one twice would otherwise expand to 2^30 nodes.
DEFAULT_MAX_NODES = 1_000_000


def _expansion(checker: _Checker) -> dict[int, tuple[int, int]]:
    """(nodes, levels) of every tree with its subtrees expanded, computed on the reference graph
    without building anything (iteratively: a 1,000-deep chain of subtrees is fine). A reference
    cycle counts as nothing here; the builder reports it."""
    local: dict[int, tuple[int, list[tuple[int, int]], int]] = {}
    for i in range(len(checker.trees)):
        info = checker.check_tree(i)  # (its walk from the root found the levels and blocks)
        refs = [(checker.tree_ids[t], d) for t, d in info.refs if t in checker.tree_ids]
        local[i] = (len(info.reachable), refs, info.deepest)
    out: dict[int, tuple[int, int]] = {}
    state: dict[int, int] = {}  # 1 on the path, 2 done
    checker.tree_order = []  # dependencies first
    checker.cycles = []  # (tree index, depth of the block, used tree index) closing a cycle
    for start in local:
        if start in state:
            continue
        state[start] = 1
        stack = [(start, iter(local[start][1]))]
        while stack:
            i, it = stack[-1]
            nxt = next(it, None)
            if nxt is not None:
                j = nxt[0]
                if state.get(j) is None:
                    state[j] = 1
                    stack.append((j, iter(local[j][1])))
                elif state[j] == 1:
                    checker.cycles.append((i, j))
                continue
            stack.pop()
            n, refs, deepest = local[i]
            for j, d in refs:
                if j in out:
                    n += out[j][0]
                    deepest = max(deepest, d + out[j][1])
            out[i] = (n, deepest)
            state[i] = 2
            checker.tree_order.append(i)
    return out


def _too_big(checker: _Checker, i: int, sizes: dict[int, tuple[int, int]], max_nodes: int
             ) -> bool:
    """Report (at the reference that crosses it) a tree over the node or depth limit."""
    n, levels = sizes.get(i, (0, 0))
    limit = max_depth()
    if n <= max_nodes and levels <= limit:
        return False
    info = checker.check_tree(i)
    total = 0
    for key in info.reachable:
        total += 1
        cls = info.classes.get(key)
        if isinstance(cls, tuple) and cls[1] in checker.tree_ids:
            j = checker.tree_ids[cls[1]]
            sub_n, sub_levels = sizes.get(j, (0, 0))
            total += sub_n
            ptr = info.ptr + pointer("nodes", key) + "/name"
            title = checker.trees[j].get("title") or cls[1]
            if total > max_nodes:
                checker.col.error(ptr, f"expanding subtree {title!r} here gives {n:,} nodes in "
                                  f"all (subtrees expanded), over the limit of {max_nodes:,}; "
                                  + hint("raise it with max_nodes=", "raise it with --max-nodes"))
                return True
            if sub_levels >= limit:
                checker.col.error(ptr, f"subtree {title!r} nests {sub_levels:,} levels deep "
                                  f"(subtrees expanded); b3py ticks at most {limit} levels")
                return True
    if levels > limit:
        checker.col.error(f"{info.ptr}/root", f"the tree is {levels:,} levels deep (subtrees "
                          f"expanded); b3py ticks at most {limit} levels")
        return True
    checker.col.error(f"{info.ptr}/root", f"the tree has {n:,} nodes, over the limit of "
                      f"{max_nodes:,}; " + hint("raise it with max_nodes=",
                                                "raise it with --max-nodes"))
    return True


# ---- building ---------------------------------------------------------------------------
class _Builder:
    def __init__(self, checker: _Checker, expand: bool = True):
        self.c = checker
        self.expand = expand  # False: subtree blocks get no child (validate checks each tree once)

    def build(self, i: int, prefix: str, active: tuple[int, ...], via: str) -> BaseNode | None:
        info = self.c.check_tree(i)
        if not info.reachable:
            return None
        # a tree with problems is built all the same (nodes with unknown names left out), so
        # that property problems of the other nodes are reported in the same pass
        nodes = info.spec["nodes"]
        made: dict[str, BaseNode] = {}

        def at(key: str) -> str:  # a node's pointer, made only for a message
            return info.ptr + pointer("nodes", key)

        keys_of: dict[type, frozenset] = {}  # a class's property keys
        compat, col, tree_ptr = self.c.compat, self.c.col, info.ptr
        for key in info.reachable:
            ns = nodes[key]
            cls = info.classes.get(key)
            if cls is None:  # unknown name or a bad entry: already reported
                continue
            nid = prefix + key  # (an "id" that differs from its key is an error already)
            title, description, display = ns.get("title"), ns.get("description"), \
                ns.get("display")
            if type(cls) is tuple:
                common = dict(id=nid, title=title or None, description=description or None,
                              display=display)
                j = self.c.tree_ids[cls[1]]
                if j in active and self.expand:
                    chain = " → ".join(repr(self.c.trees[a].get("title")) for a in (*active, j))
                    self.c.col.error(f"{at(key)}/name", f"subtree reference cycle: {chain}")
                    return None
                node: BaseNode = SubTree(tree_id=cls[1], **common)
                node.properties = dict(ns.get("properties") or {})
                node.child = self.build(j, nid + "/", (*active, j), at(key)) if self.expand else None
            else:
                props = ns.get("properties") or {}  # (the node copies what it is given)
                params = None if compat else ns.get("parameters")  # 0.1.x
                if params:
                    props = {**params, **props}
                declared = keys_of.get(cls)
                if declared is None:
                    declared = keys_of[cls] = frozenset(p.key for p in cls.props)
                for k in props:
                    if k not in declared:
                        where = "properties" if k in (ns.get("properties") or {}) else "parameters"
                        has = ", ".join(sorted(declared)) or "none"
                        self.c.col.warn(f"{at(key)}/{where}/{pointer(k)[1:]}",
                                        f"{ns['name']} has no property {k!r}: nothing reads it "
                                        f"(its properties: {has})", "undeclared property",
                                        f"{ns['name']}.{k}")
                try:
                    node = cls(properties=props, id=nid, title=title or None,
                               description=description or None, display=display)
                except B3Error:
                    raise
                except Exception as e:  # user constructors may fail in any way
                    self.c.col.error(at(key), f"constructing {cls.__name__} failed: "
                                     f"{type(e).__name__}: {e}")
                    continue
                for key2, msg in node._configure(compat):
                    col.error(f"{at(key)}/properties/{pointer(key2)[1:]}",
                              f"{ns['name']}.{key2}: {msg}")
            node._source_at = (tree_ptr, key) if tree_ptr else key  # (a tree file: its key)
            made[key] = node
        kids_of = info.kids
        for key in info.reachable:
            kk = kids_of.get(key)
            if not kk:
                continue  # a leaf: nothing to connect
            node = made.get(key)
            if node is None:
                continue
            kids = [made[k] for k in kk if k in made]
            if node.category == COMPOSITE:
                node.children = kids
            elif node.category == DECORATOR:
                node.child = kids[0] if kids else None
        return made.get(info.reachable[0])


def _pick_tree(checker: _Checker, tree: str | None) -> int:
    proj = checker.doc.project if isinstance(checker.doc.project, dict) else {}
    trees = checker.trees
    if tree is None:
        sel = proj.get("selectedTree") if len(trees) > 1 or "trees" in proj else None
        if isinstance(sel, str) and sel in checker.tree_ids:
            return checker.tree_ids[sel]
        return 0
    for i, t in enumerate(trees):
        if t.get("id") == tree:
            return i
    hits = [i for i, t in enumerate(trees) if t.get("title") == tree]
    if len(hits) == 1:
        return hits[0]
    names = [t.get("title") or t.get("id") for t in trees]
    why = "is ambiguous (several trees have that title)" if hits else "matches no tree"
    raise LoadError([Problem(checker.doc.file, checker.doc.base + "/trees",
                             f"tree {tree!r} {why}; the trees are: {', '.join(map(repr, names))}")])


def _registry(names: Any) -> Registry:
    if names is None:
        from .registry import default_registry
        return default_registry()
    if isinstance(names, Registry):
        return names
    if isinstance(names, Mapping):
        from .registry import default_registry
        r = default_registry()
        for n, c in names.items():
            r.register(c, name=n)
        return r
    raise LoadError([Problem("<names>", "", "names must be a dict name→class or a b3py.Registry")])


class LoadWarning(UserWarning):
    """A file loaded, but something in it may not mean what its author meant (an undeclared
    property, a declaration a built-in shadows, an orphan node...). ``tree.warnings`` has them
    all as Problems with pointers."""


def load(source: Any, names: Any = None, *, tree: str | None = None,
         compat: str | None = None, clock: Callable[[], float] | None = None,
         declared: bool = False, seed: Any = None, qtables: Any = None,
         file: str | None = None, warn: bool = True, draw: bool = False,
         max_nodes: int = DEFAULT_MAX_NODES, _checked: bool = False) -> BehaviorTree:
    """Load a Behavior3 file into a BehaviorTree.

    ``source``: a path, a JSON string or parsed data. ``names``: a dict name → class (as
    behavior3js's ``load(data, names)``) or a Registry. ``tree``: for a project, the tree's id
    or title (default: the project's selectedTree, else the first). ``declared``: accept the
    file's own custom_nodes declarations as stand-ins for unregistered classes. ``seed``: seeds
    every learning node (numpy SeedSequence keyed by node id). ``qtables``: a Q-table file to load
    into the learning nodes (a missing file is fine: learning starts from scratch); by default
    the tree's ``qtable`` property names it, and a learning node's own ``qtable`` property names
    a file for that node; ``qtables=False`` loads none.
    ``file``: the name messages give parsed data (default ``<data>``). ``warn``: also issue
    each warning as a Python ``LoadWarning``. ``draw``: accept unknown names as stand-ins shaped
    as the file connects them (for drawing a tree, never for running it). ``max_nodes``: the
    most nodes the tree may have with its subtrees expanded (checked before building).
    Raises LoadError with every problem found; warnings are in ``tree.warnings``.
    """
    if compat not in (None, "behavior3js"):
        raise LoadError([Problem("<load>", "", f"compat must be None or 'behavior3js', got "
                                 f"{compat!r}")])
    import gc
    paused = gc.isenabled()
    if paused:  # building makes many objects and no cycles to collect: the cyclic GC would
        gc.disable()  # run over them again and again (superlinear past ~10 k nodes)
    try:
        return _load_all(source, names, tree, compat, clock, declared, seed, qtables, file, warn,
                         draw, max_nodes, _checked)
    finally:
        if paused:
            gc.enable()


def _load_all(source: Any, names: Any, tree: str | None, compat: str | None, clock: Any,
              declared: bool, seed: Any, qtables: Any, file: str | None, warn: bool, draw: bool,
              max_nodes: int, _checked: bool) -> BehaviorTree:
    try:
        # _checked: the same data already passed every check (b3py trials loads it per trial)
        doc = read_document(source, lenient=True, file=file, _checked=_checked)
        if doc.format == "node list":
            if doc.problems:
                raise LoadError(doc.problems)
            raise LoadError([Problem(doc.file, "", "this is a node list (custom node "
                                     "declarations), not a tree: " + hint(
                                         "read it with b3py.read_node_list()",
                                         "give it to `b3py validate`, or use the tree file"))])
        bt = _load(doc, _registry(names), tree, compat, clock, declared, draw, max_nodes)
    except B3Error:
        raise
    except RecursionError:
        raise LoadError([Problem(str(source)[:80], "", "the file nests too deeply to read")]) from None
    if warn and bt.warnings:
        import warnings
        for p in bt.warnings:
            warnings.warn(str(p), LoadWarning, stacklevel=2)
    from .learning import seed_tree
    seed_tree(bt, seed)
    if qtables is not False:
        from . import qtable
        qtable.load_all(bt, qtables)
    return bt


def _load(doc: Document, registry: Registry, tree: str | None, compat: str | None,
          clock: Any, declared: bool, draw: bool = False,
          max_nodes: int = DEFAULT_MAX_NODES) -> BehaviorTree:
    checker = _Checker(doc, registry, compat == "behavior3js", declared, draw)
    checker.col.errors.extend(doc.problems)
    for i in range(len(checker.trees)):
        checker.check_tree(i)
    sel = _pick_tree(checker, tree)
    if not checker.trees:
        checker.col.error(doc.base + "/trees", "the project has no trees")
        checker.col.raise_if_errors()
    sizes = _expansion(checker)
    if _too_big(checker, sel, sizes, max_nodes):
        checker.col.raise_if_errors()
    from .tree import room_for
    room_for(2 * sizes.get(sel, (0, 0))[1])  # building a subtree level takes a few frames too
    root = _Builder(checker).build(sel, "", (sel,), "")
    checker.col.raise_if_errors()
    spec = checker.trees[sel]
    ptr = checker.tree_ptrs[sel]
    if root is not None:
        _structure_checks(checker, root, ptr)
    checker.col.raise_if_errors()
    try:
        bt = BehaviorTree(root, title=spec.get("title") or "The behavior tree",
                          description=spec.get("description") or "",
                          properties=spec.get("properties") or {}, compat=compat, clock=clock,
                          id=spec.get("id"))
    except B3Error as e:
        raise LoadError([Problem(doc.file, ptr, str(e))]) from None
    bt.display = spec.get("display")
    bt.source = _slim_source(doc, checker, sel, root)
    checker.col.dedupe()
    bt.warnings = checker.col.warnings  # type: ignore[attr-defined]
    bt.selected_index = sel  # type: ignore[attr-defined]
    bt.declared = checker.declared  # type: ignore[attr-defined]
    return bt


def _slim_source(doc: Document, checker: _Checker, sel: int, root: BaseNode | None) -> Document:
    """What ``tree.dump()`` needs of the file, not the whole parse: the trees that were built
    keep their own keys and only the node entries the tree does not rebuild (orphans); the
    other trees are kept whole. A loaded tree then does not hold its file's node entries twice
    (about 0.6 KiB per node)."""
    proj = doc.project
    if not isinstance(proj, dict):
        return doc
    built = {sel}
    stack = [root] if root is not None and len(checker.trees) > 1 else []  # (subtrees)
    while stack:
        n = stack.pop()
        if isinstance(n, SubTree) and n.tree_id in checker.tree_ids:
            built.add(checker.tree_ids[n.tree_id])
        stack.extend(n.children or ([n.child] if n.child is not None else []))

    def slim(i: int, t: Any) -> Any:
        info = checker.infos.get(i)
        if i not in built or info is None or not isinstance(t, dict) or \
                not isinstance(t.get("nodes"), dict):
            return t
        if len(info.reachable) == len(t["nodes"]):  # every entry was built: no orphans kept
            return {**t, "nodes": {}}
        rebuilt = set(info.reachable)
        return {**t, "nodes": {k: v for k, v in t["nodes"].items() if k not in rebuilt}}

    if doc.format.endswith(("project", "file")):
        raw = proj.get("trees")
        if not isinstance(raw, list):
            return doc
        new: Any = {**proj, "trees": [slim(i, t) for i, t in enumerate(raw)]}
    else:
        new = slim(0, proj)
    data = {**doc.data, "data": new} if doc.format == "editor .b3 file" else new
    return Document(data, doc.format, doc.file, doc.base, [], doc.warnings)


def _structure_checks(checker: _Checker, root: BaseNode, ptr: str,
                      subtrees: dict[str, frozenset] | None = None) -> None:
    # (the depth was checked before building: ``_too_big`` on the expanded reference graph)
    for node, key, msg in loop_problems(root, checker.compat, subtrees):
        p = getattr(node, "_source_ptr", "") or ptr
        checker.col.error(f"{p}/properties/{key}", msg)


def validate(source: Any, names: Any = None, *, compat: str | None = None,
             declared: bool = False, file: str | None = None,
             max_nodes: int = DEFAULT_MAX_NODES, palette: Any = None
             ) -> tuple[list[Problem], list[Problem], str | None]:
    """Check a file without keeping the tree: (errors, warnings, format). Every tree of a
    project is checked and built. A Behavior3 v2 tree file is checked against its palette
    (``b3py.v2.open_tree``)."""
    try:
        doc = read_document(source, lenient=True, file=file)
    except V2TreeFile as e:
        if not isinstance(source, (str, os.PathLike)):  # a v2 tree needs its work folder
            return e.problems, [], "behavior3 v2 tree"
        from . import v2
        try:
            classes = _registry(names).v2_classes()  # (a class given is a palette entry)
            proj = v2.open_tree(source, palette, data=e.data, parse_warnings=e.parse_warnings,
                                max_nodes=max_nodes, nodes=classes or None)
        except LoadError as e2:
            return e2.problems, [], v2.FORMAT
        return proj.errors, proj.warnings, f"{v2.FORMAT} ({proj.tree.main.generation})"
    except LoadError as e:
        return e.problems, e.warnings, None
    if doc.format == "node list":
        return doc.problems, [], doc.format
    registry = _registry(names)
    checker = _Checker(doc, registry, compat == "behavior3js", declared)
    checker.col.errors.extend(doc.problems)
    if not checker.trees:
        checker.col.error(doc.base + "/trees", "the project has no trees")
    for i in range(len(checker.trees)):
        checker.check_tree(i)
    sizes = _expansion(checker)
    from .tree import room_for
    room_for(2 * max((lv for _, lv in sizes.values()), default=0))
    for i, j in checker.cycles:
        info = checker.check_tree(i)
        tid = checker.trees[j].get("id")
        for key in info.reachable:
            cls = info.classes.get(key)
            if isinstance(cls, tuple) and cls[1] == tid:
                chain = " → ".join(repr(checker.trees[a].get("title")) for a in (i, j))
                checker.col.error(info.ptr + pointer("nodes", key) + "/name",
                                  f"subtree reference cycle: {chain} → …")
                break
    # each tree is built once, its subtree blocks unexpanded (the used trees are checked on
    # their own, dependencies first; their statuses feed the loop analysis): linear in the file
    # (only a tree some subtree block stands for needs its statuses: most are nobody's subtree)
    done: dict[str, frozenset] = {}
    used = {t for i in checker.tree_order for t, _ in checker.check_tree(i).refs}
    from .analysis import statuses
    for i in checker.tree_order:
        before = len(checker.col.errors)
        if _too_big(checker, i, sizes, max_nodes):
            continue
        root = _Builder(checker, expand=False).build(i, "", (i,), "")
        if root is not None and len(checker.col.errors) == before:
            _structure_checks(checker, root, checker.tree_ptrs[i], done)
        tid = checker.trees[i].get("id")
        if root is not None and tid in used:
            done[tid] = statuses(root, compat == "behavior3js", None, done)
    errors = list(dict.fromkeys(checker.col.errors))
    warnings = list(dict.fromkeys(checker.col.warnings))
    return errors, warnings, doc.format


def read_node_list(source: Any) -> list[dict]:
    """The custom-node declarations of a node-list file (or of a tree/project's custom_nodes)."""
    doc = read_document(source)
    if doc.format == "node list":
        return list(doc.data)
    proj = doc.project
    out = list(proj.get("custom_nodes") or [])
    for t in proj.get("trees", []):
        out += t.get("custom_nodes") or []
    return out
