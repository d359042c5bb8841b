"""The JSON Schemas in ``schemas/``: one per file format, used by the loader and the CLI."""

from __future__ import annotations

import json
from collections.abc import Iterator
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from b3py.base import validity
from b3py.base.errors import Problem, short_json

FORMAT_SCHEMAS = {
    "editor-0.1 tree": "editor-tree-0.1.schema.json",
    "editor-0.3 tree": "editor-tree-0.3.schema.json",
    "editor-0.3 project": "editor-project-0.3.schema.json",
    "editor .b3 file": "editor-b3-file.schema.json",
    "node list": "editor-node-list.schema.json",
    "behavior3js dump": "behavior3js-dump.schema.json",
    "qtable": "qtable.schema.json",
    "experiment": "experiment.schema.json",
    "report": "report.schema.json",
    "gym report": "gym-report.schema.json",
    "trace": "trace.schema.json",
    "sweep": "sweep.schema.json",
    "sweep result": "sweep-result.schema.json",
}


def schema_dir() -> Path:
    """Installed: ``b3py/schemas`` inside the package; in a source checkout: ``schemas/``."""
    inside = resources.files("b3py") / "schemas"
    if inside.is_dir():
        return Path(str(inside))
    return Path(__file__).resolve().parents[2] / "schemas"  # (b3py/base/ -> the checkout)


@cache
def _all() -> dict[str, dict]:
    out = {}
    for p in sorted(schema_dir().glob("*.schema.json")):
        out[p.name] = json.loads(p.read_text(encoding="utf-8"))
    return out


@cache
def _compiler() -> validity.Compiler:
    return validity.Compiler({s["$id"]: s for s in _all().values() if "$id" in s})


@cache
def _predicate(uri: str) -> validity.Pred | None:
    """The yes/no check of a schema (by ``$id``) or a part of one (``$id#/pointer``); None if
    it uses a keyword the fast path does not implement."""
    try:
        return _compiler().ref(uri)
    except validity.Unsupported:
        return None


def _uri(filename: str) -> str:
    return _all()[filename]["$id"]


def _problems(uri: str, doc: Any, file: str, base: str) -> list[Problem]:
    """``doc``'s violations of the schema at ``uri``: none when the fast check finds it valid,
    else jsonschema's errors (the fast check only decides when jsonschema must be asked)."""
    pred = _predicate(uri)
    if pred is not None and validity.answer(pred, doc):
        return []
    return _errors(_validator_at(uri), doc, file, base)


@cache
def _validator_at(uri: str) -> Any:
    for name, s in _all().items():
        if s.get("$id") == uri:
            return validator(name)
    return validator("common.schema.json").evolve(schema={"$ref": uri})


@cache
def validator(filename: str) -> Any:
    """The jsonschema validator of ``schemas/<filename>`` (imported when first needed)."""
    from jsonschema import Draft202012Validator
    from referencing import Registry, Resource

    schemas = _all()
    reg = Registry().with_resources(
        (s["$id"], Resource.from_contents(s)) for s in schemas.values() if "$id" in s)
    return Draft202012Validator(schemas[filename], registry=reg)


def schema(filename: str) -> dict:
    return _all()[filename]


def _message(err: Any) -> str:
    v = err.validator
    inst = err.instance
    if v == "type":
        want = err.validator_value
        want = " or ".join(want) if isinstance(want, list) else want
        return f"expected {want}, got {short_json(inst)}"
    if v == "required":
        missing = [k for k in err.validator_value if isinstance(inst, dict) and k not in inst]
        return (f"missing required key{'s' if len(missing) > 1 else ''} "
                f"{', '.join(repr(m) for m in missing)}")
    if v == "const":
        return f"expected {short_json(err.validator_value)}, got {short_json(inst)}"
    if v == "enum":
        opts = ", ".join(short_json(x) for x in err.validator_value)
        return f"expected one of {opts}, got {short_json(inst)}"
    if v == "additionalProperties":
        known = list((err.schema or {}).get("properties") or {})
        extra = sorted(k for k in inst if k not in known) if isinstance(inst, dict) else []
        if not extra or (err.schema or {}).get("patternProperties"):
            return f"unexpected key(s): {err.message.split('(')[-1].rstrip(')')}"
        import difflib
        parts = []
        for k in extra:
            close = difflib.get_close_matches(str(k), known, n=1, cutoff=0.6)
            parts.append(repr(k) + (f" (did you mean {close[0]!r}?)" if close else ""))
        return (f"unexpected key{'s' if len(extra) > 1 else ''} {', '.join(parts)}"
                + (f"; expected keys: {', '.join(known)}" if len(known) <= 24 else ""))
    if v in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"):
        op = {"minimum": "≥", "exclusiveMinimum": ">", "maximum": "≤", "exclusiveMaximum": "<"}[v]
        return f"must be {op} {err.validator_value}, got {short_json(inst)}"
    if v == "minLength":
        return f"must not be empty, got {short_json(inst)}"
    if v == "minItems":
        return f"needs at least {err.validator_value} item(s)"
    return err.message


def _errors(v: Any, doc: Any, file: str, base: str) -> list[Problem]:
    from b3py.base.errors import pointer
    errs = sorted(v.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path)))
    out, seen = [], set()
    for e in errs:  # (jsonschema reports each missing key of a "required" on its own, and
        where, msg = base + pointer(*e.absolute_path), _message(e)  # the message names them
        if (where, msg) not in seen:  # all: once)
            seen.add((where, msg))
            out.append(Problem(file, where, msg))
    return out


_TREE_FORMATS = {"editor-tree-0.1.schema.json", "editor-tree-0.3.schema.json",
                 "behavior3js-dump.schema.json"}
_OPAQUE = {"properties", "parameters"}  # the node schema never looks inside these


def _shape(v: Any, depth: int = 0, key: str = "") -> Any:
    """What the node schema can see of a value: types, key sets, empty strings; not values."""
    if isinstance(v, dict):
        if depth >= 2 or key in _OPAQUE:
            return "object"
        return tuple(sorted((k, _shape(x, depth + 1, k)) for k, x in v.items()))
    if isinstance(v, list):
        return "array" if depth >= 2 else ("a", frozenset(_shape(x, 2) for x in v))
    if isinstance(v, str):
        return ("s", v != "") if depth < 2 else "string"
    return type(v).__name__


_S_FULL, _S_EMPTY = ("s", True), ("s", False)
_LIST_OF_STR, _LIST_EMPTY = ("a", frozenset(("string",))), ("a", frozenset())
_SCALARS = frozenset((int, float, bool, str, type(None)))
_STR_ONLY = {str}


def _node_shape(n: Any) -> Any:
    """A key standing for ``_shape(n)`` of a node entry (two entries with the same key are
    equally valid), without a call per value for the common ones (strings, the opaque property
    bags, a display {x, y} of scalars, a list of child ids): a 100,001-node file computes it
    100,001 times. Keys are in the entry's own order: the same shape written in another key
    order is checked once more, not taken for another."""
    if type(n) is not dict:
        return _shape(n)
    parts = []
    for k, v in n.items():
        t = type(v)
        if t is str:
            parts.append((k, _S_FULL if v else _S_EMPTY))
        elif t is dict:
            if k in _OPAQUE:
                parts.append((k, "object"))
            else:
                types = tuple(map(type, v.values()))
                if _SCALARS.issuperset(types):  # the schema sees its keys and value types
                    parts.append((k, ("o", tuple(v), types)))
                else:
                    parts.append((k, _shape(v, 1, k)))
        elif t is list:
            if not v:
                parts.append((k, _LIST_EMPTY))
            elif set(map(type, v)) == _STR_ONLY:
                parts.append((k, _LIST_OF_STR))
            else:
                parts.append((k, _shape(v, 1, k)))
        else:
            parts.append((k, _shape(v, 1, k)))
    return tuple(parts)


class _NodeChecker:
    """Checks node entries one by one against the node schema, once per distinct shape.

    Large trees repeat a handful of node shapes; validating each shape once keeps a
    10,000-node file well under a second while the schema stays the only definition.
    """

    def __init__(self, ref: str = "urn:b3py:schema:common#/$defs/node") -> None:
        self.ref = ref
        self.ok: set = set()

    def check(self, node: Any, file: str, base: str, key_name: str | None = None
              ) -> list[Problem]:
        """``key_name``: the node's key under ``base`` (its pointer is made only when needed)."""
        try:
            key = _node_shape(node)
            if key in self.ok:
                return []
        except TypeError:  # (an unhashable shape: checked every time)
            key = None
        if key_name is not None:
            from b3py.base.errors import pointer
            base = base + pointer("nodes", key_name)
        probs = _problems(self.ref, node, file, base)
        if not probs and key is not None:
            self.ok.add(key)
        return probs


def _check_tree(doc: Any, filename: str, file: str, base: str, nodes_ck: _NodeChecker
                ) -> list[Problem]:
    if not isinstance(doc, dict) or not isinstance(doc.get("nodes"), dict):
        return _problems(_uri(filename), doc, file, base)
    shallow = dict(doc)
    nodes = shallow.pop("nodes")
    shallow["nodes"] = {}
    probs = _problems(_uri(filename), shallow, file, base)
    for k, n in nodes.items():
        probs += nodes_ck.check(n, file, base, k)
    return probs


def check(doc: Any, filename: str, file: str, base: str = "") -> Iterator[Problem]:
    """Every schema violation of ``doc``, each with its JSON pointer."""
    ck = _NodeChecker()
    if filename in _TREE_FORMATS:
        yield from _check_tree(doc, filename, file, base, ck)
        return
    if filename in ("editor-project-0.3.schema.json", "editor-b3-file.schema.json"):
        inner = doc.get("data") if filename == "editor-b3-file.schema.json" and \
            isinstance(doc, dict) else doc
        pre = base + ("/data" if inner is not doc else "")
        trees = inner.get("trees") if isinstance(inner, dict) else None
        if isinstance(trees, list):
            stripped = dict(inner)
            stripped["trees"] = [{**t, "nodes": {}} if isinstance(t, dict) and
                                 isinstance(t.get("nodes"), dict) else t for t in trees]
            outer = {**doc, "data": stripped} if inner is not doc else stripped
            yield from _problems(_uri(filename), outer, file, base)
            for i, t in enumerate(trees):
                if isinstance(t, dict) and isinstance(t.get("nodes"), dict):
                    from b3py.base.errors import pointer
                    for k, n in t["nodes"].items():
                        yield from ck.check(n, file, pre + pointer("trees", i, "nodes", k))
            return
    yield from _problems(_uri(filename), doc, file, base)
