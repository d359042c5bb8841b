"""Is a document valid against one of b3py's schemas: yes or no, without jsonschema.

Most files a user loads are valid, and for them jsonschema costs more than the rest of a
command's start-up (its import and the validator's set-up: ~0.1 s of CPU a process). This
module compiles a schema, the same file jsonschema reads, into nested Python predicates for
the keywords b3py's schemas use (draft 2020-12 semantics). Only the answer is taken from it:
when a document is not valid, jsonschema is asked why, so every message and pointer is
jsonschema's. The predicates are exact for what ``json.loads`` makes (dict, list, str, int,
float, bool, None); any other value, a keyword not implemented here, or a document too deep
for the recursion gives no answer (``None``), and the caller asks jsonschema.
``tests/test_validity.py`` holds it to jsonschema's answer on the shipped files and on
thousands of their mutations.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

Pred = Callable[[Any], bool]

_JSON_SET = frozenset((dict, list, str, int, float, bool, type(None)))
_NUMBERS = frozenset((int, float))
# keywords that assert nothing (annotations) and the containers of subschemas read by others
_NO_ASSERTION = frozenset(("$schema", "$id", "$defs", "$comment", "title", "description",
                           "default", "examples", "deprecated", "readOnly", "writeOnly"))


class NotJSON(Exception):
    """A value json.loads never makes (or a schema part that failed to compile): the
    predicates have no exact answer for it."""


class Unsupported(Exception):
    """A keyword (or form of one) this module does not implement."""


def _kind(v: Any) -> type:
    """``type(v)`` for the values json.loads makes; NotJSON for any other (a subclass of one
    included: jsonschema's answer for those may differ)."""
    t = type(v)
    if t in _JSON_SET:
        return t
    raise NotJSON


def _type_pred(name: str) -> Pred:
    if name == "object":
        return lambda v: _kind(v) is dict
    if name == "array":
        return lambda v: _kind(v) is list
    if name == "string":
        return lambda v: _kind(v) is str
    if name == "boolean":
        return lambda v: _kind(v) is bool
    if name == "null":
        return lambda v: _kind(v) is type(None)
    if name == "number":
        return lambda v: _kind(v) in _NUMBERS
    if name == "integer":  # 2020-12: 1.0 is an integer
        return lambda v: _kind(v) is int or (type(v) is float and v.is_integer())
    raise Unsupported(f"type {name!r}")


def equal(a: Any, b: Any) -> bool:
    """JSON equality as jsonschema has it: true is not 1, 1 is 1.0, containers compare deep."""
    if a is b:
        return True
    ta, tb = _kind(a), _kind(b)
    if ta is bool or tb is bool:
        return ta is tb and a == b
    if ta is list or tb is list:
        return ta is tb and len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b))
    if ta is dict or tb is dict:
        return ta is tb and a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)
    return a == b


def _unique(items: list) -> bool:
    kinds = set(map(type, items))
    if kinds == {str} or kinds == {int}:  # exactly these types: a set compares as JSON does
        return len(set(items)) == len(items)
    if not items:
        return True
    raise NotJSON  # mixed items: jsonschema's own (sort-based) rule decides


class Compiler:
    """Compiles the schemas of one registry (``$id`` → schema), resolving ``$ref`` lazily, so a
    recursive schema compiles once."""

    def __init__(self, schemas: dict[str, dict]) -> None:
        self.schemas = schemas
        self._refs: dict[str, Pred] = {}

    def ref(self, uri: str) -> Pred:
        """The predicate of ``urn:...#/json/pointer`` (or of a whole schema by its ``$id``)."""
        got = self._refs.get(uri)
        if got is not None:
            return got
        holder: list[Pred] = []

        def lazy(v: Any) -> bool:  # a circular ref: its target is being compiled
            if not holder:
                raise NotJSON  # (it failed to compile: no answer)
            return holder[0](v)
        self._refs[uri] = lazy
        try:
            base, _, frag = uri.partition("#")
            if base not in self.schemas:
                raise Unsupported(f"$ref to {uri!r}")
            node: Any = self.schemas[base]
            for part in [p for p in frag.split("/") if p]:
                part = part.replace("~1", "/").replace("~0", "~")
                if not isinstance(node, dict) or part not in node:
                    raise Unsupported(f"$ref to {uri!r}")
                node = node[part]
            holder.append(self.compile(node, base))
        except Unsupported:
            del self._refs[uri]
            raise
        self._refs[uri] = holder[0]
        return holder[0]

    def compile(self, s: Any, base: str) -> Pred:
        if s is True:
            return lambda v: True
        if s is False:
            return lambda v: False
        if type(s) is not dict:
            raise Unsupported(f"schema {s!r}")
        base = s.get("$id", base)
        checks: list[Pred] = []
        unknown = set(s) - _NO_ASSERTION - _KEYWORDS
        if unknown:
            raise Unsupported(f"keyword(s) {sorted(unknown)}")
        if "$ref" in s:
            r = s["$ref"]
            checks.append(self.ref(base + r if r.startswith("#") else r))
        if "type" in s:
            names = s["type"] if isinstance(s["type"], list) else [s["type"]]
            preds = [_type_pred(n) for n in names]
            if len(preds) == 1:
                checks.append(preds[0])
            else:
                checks.append(lambda v, ps=tuple(preds): any(p(v) for p in ps))
        if "const" in s:
            c = s["const"]
            checks.append(lambda v: equal(v, c))
        if "enum" in s:
            opts = tuple(s["enum"])
            if all(type(o) is str for o in opts):
                strs = frozenset(opts)
                checks.append(lambda v: (v in strs) if type(v) is str else  # exactly str
                              any(equal(v, o) for o in opts))
            else:
                checks.append(lambda v: any(equal(v, o) for o in opts))
        checks += self._numbers(s)
        if "minLength" in s:
            n = s["minLength"]
            checks.append(lambda v: _kind(v) is not str or len(v) >= n)
        if "pattern" in s:
            rx = re.compile(s["pattern"])
            checks.append(lambda v: _kind(v) is not str or rx.search(v) is not None)
        checks += self._arrays(s, base)
        checks += self._objects(s, base)
        for kw, want in (("oneOf", 1), ("anyOf", 0)):
            if kw in s:
                subs = tuple(self.compile(x, base) for x in s[kw])
                if want:
                    checks.append(lambda v, subs=subs: sum(1 for p in subs if p(v)) == 1)
                else:
                    checks.append(lambda v, subs=subs: any(p(v) for p in subs))
        if "allOf" in s:
            checks += [self.compile(x, base) for x in s["allOf"]]
        if "if" in s:
            cond = self.compile(s["if"], base)
            then = self.compile(s.get("then", {}), base)
            other = self.compile(s.get("else", {}), base)
            checks.append(lambda v: then(v) if cond(v) else other(v))
        return _all(checks)

    def _numbers(self, s: dict) -> list[Pred]:
        out: list[Pred] = []
        # the comparisons jsonschema makes (so NaN passes them as it does there)
        if "minimum" in s:
            m = s["minimum"]
            out.append(lambda v: _kind(v) not in _NUMBERS or not v < m)
        if "maximum" in s:
            m2 = s["maximum"]
            out.append(lambda v: _kind(v) not in _NUMBERS or not v > m2)
        if "exclusiveMinimum" in s:
            m3 = s["exclusiveMinimum"]
            out.append(lambda v: _kind(v) not in _NUMBERS or not v <= m3)
        if "exclusiveMaximum" in s:
            m4 = s["exclusiveMaximum"]
            out.append(lambda v: _kind(v) not in _NUMBERS or not v >= m4)
        return out

    def _arrays(self, s: dict, base: str) -> list[Pred]:
        out: list[Pred] = []
        prefix = tuple(self.compile(x, base) for x in s.get("prefixItems", ()))
        if prefix:
            out.append(lambda v: _kind(v) is not list or
                       all(p(x) for p, x in zip(prefix, v)))
        if "items" in s:
            item = self.compile(s["items"], base)
            start = len(prefix)
            if start:
                out.append(lambda v: _kind(v) is not list or all(map(item, v[start:])))
            else:
                out.append(lambda v: _kind(v) is not list or all(map(item, v)))
        if "minItems" in s:
            n = s["minItems"]
            out.append(lambda v: _kind(v) is not list or len(v) >= n)
        if "maxItems" in s:
            n2 = s["maxItems"]
            out.append(lambda v: _kind(v) is not list or len(v) <= n2)
        if s.get("uniqueItems") is True:
            out.append(lambda v: _kind(v) is not list or _unique(v))
        return out

    def _objects(self, s: dict, base: str) -> list[Pred]:
        out: list[Pred] = []
        if "required" in s:
            req = tuple(s["required"])
            out.append(lambda v: _kind(v) is not dict or all(k in v for k in req))
        if "minProperties" in s:
            n = s["minProperties"]
            out.append(lambda v: _kind(v) is not dict or len(v) >= n)
        props = {k: self.compile(x, base) for k, x in s.get("properties", {}).items()}
        pats = tuple((re.compile(p), self.compile(x, base))
                     for p, x in s.get("patternProperties", {}).items())
        extra = self.compile(s["additionalProperties"], base) \
            if "additionalProperties" in s else None
        if not (props or pats or extra):
            return out

        def members(v: Any) -> bool:
            if _kind(v) is not dict:
                return True
            for k, x in v.items():
                if type(k) is not str:
                    raise NotJSON
                p = props.get(k)
                hit = p is not None
                if hit and not p(x):
                    return False
                for rx, pp in pats:
                    if rx.search(k) is not None:
                        hit = True
                        if not pp(x):
                            return False
                if not hit and extra is not None and not extra(x):
                    return False
            return True
        out.append(members)
        return out


_KEYWORDS = frozenset(("$ref", "type", "const", "enum", "minimum", "maximum", "exclusiveMinimum",
                       "exclusiveMaximum", "minLength", "pattern", "prefixItems", "items",
                       "minItems", "maxItems", "uniqueItems", "required", "minProperties",
                       "properties", "patternProperties", "additionalProperties", "oneOf",
                       "anyOf", "allOf", "if", "then", "else"))


def _all(checks: list[Pred]) -> Pred:
    if not checks:
        return lambda v: True
    if len(checks) == 1:
        return checks[0]
    ts = tuple(checks)
    return lambda v: all(p(v) for p in ts)


def answer(pred: Pred, doc: Any) -> bool | None:
    """``pred(doc)``, or None where it has no exact answer (a non-JSON value; too deep)."""
    try:
        return pred(doc)
    except (NotJSON, RecursionError):
        return None
