"""The JSON Schemas in ``schemas/``: one per file format, used by the loader and the CLI."""

from __future__ import annotations

import json
from collections.abc import Iterator
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import Problem, short_json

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
    "trace": "trace.schema.json",
}


def schema_dir() -> Path:
    """Installed: ``b3py/schemas`` inside the package; in a source checkout: ``schemas/``."""
    inside = resources.files("b3py") / "schemas"
    if inside.is_dir():
        return Path(str(inside))
    return Path(__file__).resolve().parent.parent / "schemas"


@cache
def _all() -> dict[str, dict]:
    out = {}
    for p in sorted(schema_dir().glob("*.schema.json")):
        out[p.name] = json.loads(p.read_text(encoding="utf-8"))
    return out


@cache
def validator(filename: str) -> Any:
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
        return f"missing required key {', '.join(repr(m) for m in missing)}"
    if v == "const":
        return f"expected {short_json(err.validator_value)}, got {short_json(inst)}"
    if v == "enum":
        opts = ", ".join(short_json(x) for x in err.validator_value)
        return f"expected one of {opts}, got {short_json(inst)}"
    if v == "additionalProperties":
        return f"unexpected key(s): {err.message.split('(')[-1].rstrip(')')}"
    if v in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"):
        op = {"minimum": "≥", "exclusiveMinimum": ">", "maximum": "≤", "exclusiveMaximum": "<"}[v]
        return f"must be {op} {err.validator_value}, got {short_json(inst)}"
    if v == "minLength":
        return f"must not be empty, got {short_json(inst)}"
    if v == "minItems":
        return f"needs at least {err.validator_value} item(s)"
    return err.message


def check(doc: Any, filename: str, file: str, base: str = "") -> Iterator[Problem]:
    """Every schema violation of ``doc``, each with its JSON pointer."""
    from .errors import pointer
    for err in sorted(validator(filename).iter_errors(doc), key=lambda e: list(map(str, e.absolute_path))):
        yield Problem(file, base + pointer(*err.absolute_path), _message(err))
