"""Experiment files (``b3py trials experiment.yaml``): YAML read as data and nothing else.

``yaml.safe_load`` alone is not enough for files that travel: aliases can expand a 1 KB file
into billions of strings ("billion laughs"), a 10,000-deep document exhausts the stack, duplicate
keys silently keep the last value. This reader refuses aliases, bounds the nesting, reports
duplicate keys as warnings with their JSON pointers, and checks the text is UTF-8 (or UTF-16
with a byte-order mark) before YAML sees it. Then the schema (``experiment.schema.json``).
"""

from __future__ import annotations

import codecs
import os
from pathlib import Path
from typing import Any

import yaml

from b3py.base.errors import ConfigError, Problem, pointer

MAX_DEPTH = 50  # nesting levels an experiment file may use (it needs about 4)
MAX_BYTES = 1_000_000


class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses aliases while composing, before anything is expanded."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            ev = self.peek_event()
            m = ev.start_mark
            raise ConfigError(f"{self.name}: line {m.line + 1}, column {m.column + 1}: YAML "
                              f"aliases (*{ev.anchor}) are not allowed in experiment files: write "
                              "the value out")
        return super().compose_node(parent, index)


def decode(raw: bytes, name: str) -> str:
    """UTF-8 (a BOM allowed) or UTF-16/32 with a BOM; anything else is a clear error."""
    for bom, enc in ((codecs.BOM_UTF32_LE, "utf-32"), (codecs.BOM_UTF32_BE, "utf-32"),
                     (codecs.BOM_UTF8, "utf-8-sig"), (codecs.BOM_UTF16_LE, "utf-16"),
                     (codecs.BOM_UTF16_BE, "utf-16")):
        if raw.startswith(bom):
            try:
                return raw.decode(enc)
            except UnicodeDecodeError as e:
                raise ConfigError(f"{name}: not valid {enc.upper()} text at byte {e.start}") \
                    from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{name}: not UTF-8 text (byte 0x{raw[e.start]:02x} at offset "
                          f"{e.start}); save the file as UTF-8") from None


def _check_nodes(root: Any, name: str) -> list[Problem]:
    """Depth limit and duplicate keys, on the composed node graph (iteratively)."""
    warnings: list[Problem] = []
    stack = [(root, "", 1)]
    while stack:
        node, ptr, depth = stack.pop()
        if depth > MAX_DEPTH:
            m = node.start_mark
            raise ConfigError(f"{name}: line {m.line + 1}: the document nests deeper than "
                              f"{MAX_DEPTH} levels")
        if isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for k, v in node.value:
                key = k.value if isinstance(k, yaml.ScalarNode) else str(k.value)
                where = ptr + pointer(key)
                if key in seen:
                    warnings.append(Problem(name, where, f"duplicate key {key!r} (line "
                                            f"{k.start_mark.line + 1}; also line {seen[key]}): "
                                            "the last value is used", "warning"))
                seen[key] = k.start_mark.line + 1
                stack.append((v, where, depth + 1))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((v, ptr + pointer(i), depth + 1) for i, v in enumerate(node.value))
    return warnings


def read(path: str | Path) -> tuple[Any, list[Problem]]:
    """The parsed document and its warnings; ConfigError (exit 2) for anything unreadable."""
    p = Path(path)
    name = str(path)
    if p.is_dir():
        raise ConfigError(f"{name}: is a directory, expected an experiment file (YAML)")
    try:
        if p.stat().st_size > MAX_BYTES:
            raise ConfigError(f"{name}: {p.stat().st_size:,} bytes; an experiment file is at "
                              f"most {MAX_BYTES:,}")
        if not p.is_file():
            raise ConfigError(f"{name}: not a regular file")
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{name}: no such file") from None
    except OSError as e:
        raise ConfigError(f"{name}: cannot read: {e.strerror or e}") from None
    text = decode(raw, name)
    loader = _Loader(text)
    loader.name = name
    try:
        node = loader.get_single_node()
        warnings = _check_nodes(node, name) if node is not None else []
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"{name}: invalid YAML{where}: {getattr(e, 'problem', None) or e}") \
            from None
    except RecursionError:
        raise ConfigError(f"{name}: the document nests too deeply") from None
    finally:
        loader.dispose()
    return data, warnings


def out_problem(file: str | Path, raw: Any, kind: str = "experiment") -> Problem | None:
    """The problem with an ``out:`` a data file names, or None: it must stay inside the file's
    folder (a file someone sends cannot make b3py write elsewhere; ``--out`` on the command
    line is free)."""
    if raw is None:
        return None
    base = Path(file).resolve().parent
    out = (base / str(raw)).resolve()
    if os.path.isabs(str(raw)) or (out != base and base not in out.parents):
        return Problem(str(file), "/out", f"out: {str(raw)!r} leads outside the {kind} file's "
                       f"folder {base}: a path a data file names stays inside its folder (to "
                       "write elsewhere, leave out: out of the file and give --out)")
    return None
