"""Reading JSON files as b3py reads every file: strictly (no NaN or Infinity, no number beyond a
float's range, no lone UTF-16 surrogate, each reported with its pointer), never from a device
or a pipe, at most 1 GiB, duplicate keys a warning with their pointer."""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

from b3py.base.errors import LoadError, Problem, non_finite, pointer, walk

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
                raise LoadError([Problem(name, None, "not a regular file (a device, pipe or "
                                         "socket): refused, it could block or never end")])
            if st.st_size > MAX_FILE_BYTES:
                raise LoadError([Problem(name, None, f"{st.st_size:,} bytes: over the limit of "
                                         f"{MAX_FILE_BYTES:,} for a JSON file")])
            text = path.read_text(encoding="utf-8-sig")
        except FileNotFoundError:
            raise LoadError([Problem(name, None, "no such file")]) from None
        except IsADirectoryError:
            raise LoadError([Problem(name, None, "is a directory, expected a JSON file")]) from None
        except UnicodeDecodeError as e:
            raise LoadError([Problem(name, None, f"not UTF-8 text (byte 0x{e.object[e.start]:02x} "
                                     f"at offset {e.start}): expected a JSON file")]) from None
        except OSError as e:
            raise LoadError([Problem(name, None, f"cannot read: {e}")]) from None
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
_SPACED_COLON = re.compile(r'"[ \t\n\r]+:')  # a key with blanks before its colon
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
    entries = [0]
    if warnings is not None:
        # duplicate keys, cheaply: the objects' entries counted as they are made (a dict's
        # hook costs little; object_pairs_hook doubles the parse) against the keys written in
        # the text. Where no key has blanks before its colon, every key ends in '":', and a
        # '":' that is no key's end lies inside a string: so when the entries equal the '":'
        # there are no duplicates. Otherwise (or when unsure) the text is parsed again with
        # object_pairs_hook, which finds them.
        def counted(d: dict, entries: list = entries) -> dict:
            entries[0] += len(d)
            return d
        hooks["object_hook"] = counted
    try:
        data = json.loads(text, parse_constant=no_constants, **hooks)
        if warnings is not None and (entries[0] != text.count('":') or
                                     _SPACED_COLON.search(text)):
            del hooks["object_hook"]
            big.clear()
            data = json.loads(text, parse_constant=no_constants, object_pairs_hook=pairs,
                              **hooks)
    except json.JSONDecodeError as e:
        head = text.lstrip()[:1]
        what = "" if head in ("{", "[") or e.pos > len(text) - len(text.lstrip()) else (
            " (it does not start like JSON, with { or [: is it a JSON file?)")
        raise LoadError([Problem(name, "", f"invalid JSON at line {e.lineno}, column {e.colno}: "
                                 f"{e.msg}{what}")]) from None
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
