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

from pathlib import Path
from typing import Any

from b3py.v2.document import Node, Resolved
from b3py.v2.expr import _js_numbers  # noqa: F401  (its old place)
from b3py.v2.palette import NO_DEFAULT, Palette

NODE_KEYS = ("id", "name", "desc", "args", "input", "output", "debug", "disabled", "path")
#: the file version each editor's build writes: the VS Code editor always its own; the Electron
#: editor the source's, or its own when the source has none
VSCODE_VERSION = "2.2.0"
ELECTRON_VERSION = "1.9.0"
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
        # the VS Code editor's build model (createBuildDataWithContext, treeDataForPersistence):
        # its version, a trimmed desc or none, export only when the file has a boolean there
        tf = res.main
        variables = data.get("variables") if isinstance(data.get("variables"), dict) else {}
        out: dict[str, Any] = {
            "version": VSCODE_VERSION, "name": name,
            "prefix": prefix if isinstance(data.get("prefix"), str) else "",
            "group": list(data.get("group") or []),
            "variables": {"imports": list(tf.imports),
                          "locals": [dict(v) for v in variables.get("locals") or []
                                     if isinstance(v, dict)]},
            "custom": dict(data.get("custom") or {})}
        desc = data.get("desc").strip() if isinstance(data.get("desc"), str) else ""
        if desc:
            out["desc"] = desc
        if isinstance(data.get("export"), bool):
            out["export"] = data["export"]
    else:  # the Electron editor's (readTree, createBuildData): the file's own keys, defaults
        out = {k: v for k, v in data.items() if not k.startswith("$") and k not in DROPPED}
        out["name"] = name
        out["version"] = data.get("version") if data.get("version") is not None else \
            ELECTRON_VERSION
        if data.get("prefix") is None:
            out["prefix"] = ""
        for k, empty in (("group", []), ("import", []), ("vars", []), ("custom", {})):
            if not data.get(k):  # (JavaScript's `x || []`: a falsy value is replaced)
                out[k] = empty
    out["root"] = node_data(res.root, palette, [1], prefix)
    return out


def dumps(tree: dict) -> str:
    """The bytes both editors' builds write (their ``stringifyJson(tree, {indent: 2})``): keys
    sorted at every level (numeric keys first, by value, then the rest as JavaScript's
    ``localeCompare`` orders them), an empty object or array on two lines, strings escaped only
    where JSON needs it, integers as integers and other numbers with ``toFixed(10)`` less its
    trailing zeros, no newline at the end."""
    out: list[str] = []
    _write(tree, out, 0)
    return "".join(out)


def _write(v: Any, out: list[str], level: int) -> None:
    if v is True:
        out.append("true")
    elif v is False:
        out.append("false")
    elif v is None:
        out.append("null")
    elif isinstance(v, (int, float)):
        out.append(_number(v))
    elif isinstance(v, str):
        out.append('"' + _escape(v) + '"')
    elif isinstance(v, dict):
        pad = "  " * (level + 1)
        keys = _keys(v)
        out.append("{\n")
        for i, k in enumerate(keys):
            out.append(f'{pad}"{k}": ')
            _write(v[k], out, level + 1)
            out.append(",\n" if i < len(keys) - 1 else "\n")
        out.append("  " * level + "}")
    elif isinstance(v, (list, tuple)):
        pad = "  " * (level + 1)
        out.append("[\n")
        for i, x in enumerate(v):
            out.append(pad)
            _write(x, out, level + 1)
            out.append(",\n" if i < len(v) - 1 else "\n")
        out.append("  " * level + "]")
    else:
        out.append('"' + _escape(str(v)) + '"')


def _number(v: float) -> str:
    """``value === (value | 0) ? value.toFixed(0) : value.toFixed(10)`` less trailing zeros."""
    import math
    if isinstance(v, bool):
        v = int(v)
    if isinstance(v, float) and not math.isfinite(v):
        return "NaN" if v != v else ("Infinity" if v > 0 else "-Infinity")
    if float(v).is_integer() and -2 ** 31 <= v < 2 ** 31:
        return str(int(v))
    if abs(v) >= 1e21:
        from b3py.v2.expr import _js_float
        return _js_float(float(v))
    text = f"{float(v):.10f}"
    return text.rstrip("0").rstrip(".") if "." in text else text


def _escape(s: str) -> str:
    """The editors' escape: CRLF to LF, then backslash, quote, \\n \\t \\r \\b \\f; nothing else."""
    return (s.replace("\r\n", "\n").replace("\\", "\\\\").replace('"', '\\"')
            .replace("\n", "\\n").replace("\t", "\\t").replace("\r", "\\r")
            .replace("\b", "\\b").replace("\f", "\\f"))


def _keys(d: dict) -> list[str]:
    """The editors' key order: keys that are finite numbers first (by value), then the others
    by ``localeCompare`` (ICU's root collation, which ``_collation_key`` follows for the keys
    trees have); keys whose value is undefined (None is JSON null: kept) all written."""
    import math
    nums, strs = [], []
    for k in d:
        try:
            f = float(k.strip()) if k.strip() and not k.strip().lower().lstrip("+-").startswith(
                ("inf", "nan")) else None
        except ValueError:
            f = None
        (nums if f is not None and math.isfinite(f) else strs).append(k)
    nums.sort(key=lambda k: (float(k), _collation_key(k)))
    strs.sort(key=_collation_key)
    return nums + strs


# ICU root collation, primary order of the ASCII characters that are not letters or digits
_PUNCT = "_-,;:!?.'\"()[]{}@*/\\&#%`^+<=>|~$"


def _collation_key(s: str) -> tuple:
    """A sort key ordering strings as JavaScript's ``localeCompare`` does with ICU's root
    collation: spaces and punctuation, then digits, then letters regardless of case; then,
    letters equal, lower case before upper case."""
    primary, tertiary = [], []
    for c in s:
        if c.isspace():
            primary.append((0, 0))
        elif c in _PUNCT:
            primary.append((1, _PUNCT.index(c)))
        elif c.isdigit():
            primary.append((2, int(c) if c.isascii() else ord(c)))
        elif c.isascii() and c.isalpha():
            primary.append((3, ord(c.lower())))
        else:
            primary.append((4, ord(c)))
        tertiary.append(1 if c.isupper() else 0)
    return tuple(primary), tuple(tertiary)


def tree_files(workdir: Path) -> list[Path]:
    """The tree files of a work folder: every ``*.json`` under it (as both editors' builds
    walk it; files that are not v2 trees are passed over by the caller), sorted."""
    return sorted(p for p in workdir.rglob("*.json")
                  if not any(part.startswith(".") or part == "node_modules"
                             for part in p.relative_to(workdir).parts))
