"""Behavior3 v2 node palettes (``node-config.b3-setting``) and workspaces (``*.b3-workspace``).

A palette is the editors' list of ``NodeDef``: each node's type, child count, typed arguments,
blackboard input/output slots and groups. It is what a v2 tree is checked against, the way a
registry of classes is for a classic tree. Found beside the tree's workspace as the editors find
it (the folder of the ``.b3-workspace`` file, else the nearest folder up from the tree that holds
a ``node-config.b3-setting``), or given explicitly.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from b3py.base.errors import LoadError, Problem, short_json

PALETTE_NAME = "node-config.b3-setting"
ARG_TYPE = re.compile(r"^(bool|boolean|int|float|string|json|expr|code|enum)(\[\])?(\?)?$")
ALIASES = {"boolean": "bool", "code": "expr", "enum": "string"}
NODE_TYPES = ("Action", "Decorator", "Condition", "Composite")
NO_DEFAULT = object()

# names a variable may not take (the editors' keyWords: JavaScript's reserved words)
KEYWORDS = frozenset(
    "break case catch class const continue debugger default delete do else enum export extends "
    "false finally for function if import in instanceof new null return super switch this throw "
    "true try typeof var void while with yield let static implements interface package private "
    "protected public await undefined".split())


def valid_variable_name(name: str) -> bool:
    return bool(re.fullmatch(r"[a-zA-Z_$][a-zA-Z_$0-9]*", name)) and name not in KEYWORDS


@dataclass
class ArgDef:
    """A typed argument: ``type`` is the base type (aliases resolved), ``array``/``optional``
    from the ``[]``/``?`` suffixes."""

    name: str
    type: str
    array: bool = False
    optional: bool = False
    default: Any = NO_DEFAULT
    oneof: str | None = None
    options: list = field(default_factory=list)  # [{match?, source: [{name, value}]}]
    desc: str = ""
    spelled: str = ""  # the type as the palette wrote it

    def allowed(self, args: dict) -> list | None:
        """The option values allowed given the node's other args (None: no options)."""
        if not self.options:
            return None
        values: list = []
        for opt in self.options:
            match = opt.get("match") or {}
            if all(args.get(k) in (v if isinstance(v, list) else [v]) for k, v in match.items()):
                values += [s.get("value") for s in opt.get("source") or []]
        return values


@dataclass
class NodeDef:
    name: str
    type: str
    children: int | None = None  # -1 any; None: the palette does not say
    status: list = field(default_factory=list)
    input: list = field(default_factory=list)
    output: list = field(default_factory=list)
    args: list = field(default_factory=list)
    group: list = field(default_factory=list)
    desc: str = ""
    raw: dict = field(default_factory=dict)

    def slot_name(self, s: Any) -> str:
        return s.get("name", "") if isinstance(s, dict) else str(s)

    def slot_optional(self, slots: list, i: int) -> bool:
        return "?" in self.slot_name(slots[i])

    def variadic(self, slots: list) -> bool:
        return bool(slots) and self.slot_name(slots[-1]).endswith("...")


@dataclass
class Palette:
    file: str
    defs: dict[str, NodeDef]
    warnings: list = field(default_factory=list)

    @property
    def groups(self) -> list[str]:
        return sorted({g for d in self.defs.values() for g in d.group})


def _arg(raw: Any, file: str, where: str, probs: list) -> ArgDef | None:
    if not isinstance(raw, dict) or not isinstance(raw.get("name"), str):
        probs.append(Problem(file, where, f"expected an argument {{name, type, ...}}, got "
                             f"{short_json(raw)}"))
        return None
    spelled = raw.get("type")
    m = ARG_TYPE.match(spelled) if isinstance(spelled, str) else None
    if not m:
        probs.append(Problem(file, where + "/type", "expected bool, int, float, string, json or "
                             "expr (aliases boolean, code, enum), with [] for an array and ? for "
                             f"optional, got {short_json(spelled)}"))
        return None
    options = raw.get("options") or []
    if options and isinstance(options, list) and all(isinstance(o, dict) and "source" not in o
                                                     for o in options):
        options = [{"source": options}]  # the legacy flat list [{name, value}]
    return ArgDef(raw["name"], ALIASES.get(m.group(1), m.group(1)), bool(m.group(2)),
                  bool(m.group(3)), raw.get("default", NO_DEFAULT), raw.get("oneof"),
                  options if isinstance(options, list) else [], raw.get("desc", ""), spelled)


def parse_palette(data: Any, file: str) -> Palette:
    """A palette from parsed JSON (an array of NodeDef or ``{nodes: [...]}``); LoadError with
    every problem."""
    base = ""
    if isinstance(data, dict) and isinstance(data.get("nodes"), list):
        data, base = data["nodes"], "/nodes"
    if not isinstance(data, list):
        raise LoadError([Problem(file, "", "expected a node palette: an array of node "
                                 f"definitions (or {{nodes: [...]}}), got {short_json(data)}")])
    from b3py.base import schemas
    probs = [Problem(p.file, base + p.pointer, p.message)
             for p in schemas.check(data, "behavior3-v2-palette.schema.json", file)]
    defs: dict[str, NodeDef] = {}
    warnings: list = []
    for i, raw in enumerate(data):
        where = f"{base}/{i}"
        if not isinstance(raw, dict) or not isinstance(raw.get("name"), str):
            continue  # the schema said so
        parsed = [_arg(x, file, f"{where}/args/{j}", probs)
                  for j, x in enumerate(raw.get("args") or [])] \
            if isinstance(raw.get("args"), list) else []
        args = [a for a in parsed if a is not None]
        d = NodeDef(raw["name"], raw.get("type", "Action"), raw.get("children"),
                    list(raw.get("status") or []), list(raw.get("input") or []),
                    list(raw.get("output") or []), args, list(raw.get("group") or []),
                    raw.get("desc", ""), raw)
        if d.name in defs:
            warnings.append(Problem(file, where + "/name", f"{d.name!r} is defined twice; the "
                                    "later definition is used", "warning"))
        defs[d.name] = d
    if probs:
        raise LoadError(probs)
    return Palette(file, defs, warnings)


def read_palette(path: str | Path) -> Palette:
    from b3py.base.jsonfile import read_source
    data, name = read_source(str(path))
    return parse_palette(data, name)


@dataclass
class Workspace:
    file: str
    files: list
    settings: dict


def read_workspace(path: str | Path) -> Workspace:
    from b3py.base import schemas
    from b3py.base.jsonfile import read_source
    data, name = read_source(str(path))
    probs = list(schemas.check(data, "behavior3-v2-workspace.schema.json", name))
    if probs:
        raise LoadError(probs)
    return Workspace(name, list(data.get("files") or []), dict(data.get("settings") or {}))


def find_workdir(tree_file: str | Path) -> tuple[Path, Path | None, Path | None]:
    """(work folder, palette, workspace) for a tree file, as the editors find them: the nearest
    folder up from the tree holding a ``*.b3-workspace`` (the palette beside it), else one holding
    a ``node-config.b3-setting``; else the tree's own folder, with no palette."""
    start = Path(tree_file).resolve().parent
    for d in (start, *start.parents):
        ws = sorted(d.glob("*.b3-workspace"))
        pal = d / PALETTE_NAME
        if ws or pal.is_file():
            if not pal.is_file():
                legacy = sorted(d.glob("*.b3-setting"))
                pal = legacy[0] if legacy else None
            return d, pal, (ws[0] if ws else None)
    return start, None, None


def builtin_palette() -> Palette:
    """The definitions of npm behavior3 1.3.0's 41 built-in nodes (from the runtime's own
    example palette, zhongfq/behavior3-ts, MIT) and of b3py's v2 learning nodes: what a tree is
    checked against when it has no palette of its own, and what ``b3py nodes --format v2``
    writes."""
    import json
    here = Path(__file__).resolve().parent
    data = json.loads((here / "builtins.b3-setting").read_text(encoding="utf-8"))
    return parse_palette(data + [e for f in EXTRA_ENTRIES for e in f()],
                         "<b3py built-in palette>")


#: Functions giving more entries of the built-in palette: ``b3py.v2.learning`` adds the learning
#: nodes' (``b3py.v2`` imports it, so the palette always has them).
EXTRA_ENTRIES: list = []
