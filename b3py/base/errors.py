"""b3py's error hierarchy. Each error knows its exit code and how to show itself (the click model).

Nothing but these escapes ``b3py.load``; the command line prints ``show()`` and exits with
``exit_code`` instead of a traceback.
"""

from __future__ import annotations

import contextvars
import json
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

#: Who reads the messages: "python" (arguments such as ``names=``) or "cli" (options such as
#: ``--nodes``). The command line sets it; hints are worded for whoever will act on them.
AUDIENCE: contextvars.ContextVar[str] = contextvars.ContextVar("b3py_audience", default="python")


def hint(python: str, cli: str) -> str:
    """The hint for the current audience."""
    return cli if AUDIENCE.get() == "cli" else python


def pointer(*parts: object) -> str:
    """A JSON pointer (RFC 6901) from path parts: ``pointer('nodes', 'a/b')`` -> ``/nodes/a~1b``."""
    out = []
    for p in parts:
        s = p if type(p) is str else str(p)
        if "~" in s or "/" in s:
            s = s.replace("~", "~0").replace("/", "~1")
        out.append("/" + s)
    return "".join(out)


def walk(data: Any) -> Iterator[tuple[str, bool, Any]]:
    """(pointer, is_key, value) for every value and every key of a JSON-like document,
    iteratively (tuples count as arrays): the one walk the checks that report pointers share."""
    stack: list[tuple[str, Any]] = [("", data)]
    while stack:
        ptr, v = stack.pop()
        if isinstance(v, dict):
            for k, x in v.items():
                yield ptr + pointer(k), True, k
                stack.append((ptr + pointer(k), x))
        elif isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                stack.append((ptr + pointer(i), x))
        yield ptr or "/", False, v


def non_finite(data: Any) -> list[tuple[str, float]]:
    """Where a JSON-bound value holds NaN or infinity (JSON has neither): (pointer, value)."""
    return sorted((ptr, v) for ptr, is_key, v in walk(data)
                  if not is_key and isinstance(v, float) and not math.isfinite(v))


@dataclass(frozen=True)
class Problem:
    """One defect found in a file: where it is and what was expected there."""

    file: str
    pointer: str | None  # None: the file itself (missing, unreadable), not a place in it
    message: str
    severity: str = "error"  # "error" or "warning"
    group: str = ""  # a kind of problem that may repeat (e.g. "unknown node name") ...
    subject: str = ""  # ... and what it is about (e.g. "Log"), for grouped reports

    def __str__(self) -> str:
        where = self.file if self.pointer is None else f"{self.file}:{self.pointer or '/'}"
        tag = "" if self.severity == "error" else "warning: "
        return f"{where}: {tag}{self.message}"

    def to_json(self) -> dict:
        return {"file": self.file, "pointer": self.pointer, "severity": self.severity,
                "message": self.message}


def summarize(problems: list[Problem], limit: int = 3) -> list[str]:
    """Problems as lines, with repeats grouped: when a kind of problem occurs in more than
    ``limit`` places, each subject is shown once (its first place) and one line counts them all
    ("67 unknown node names in 322 places: Log ×40, ...")."""
    groups: dict[str, list[Problem]] = {}
    for p in problems:
        if p.group:
            groups.setdefault(p.group, []).append(p)
    big = {g for g, ps in groups.items()
           if len(ps) > limit and len({q.subject for q in ps}) < len(ps)}
    lines: list[str] = []
    shown: set[tuple[str, str]] = set()
    for p in problems:
        if p.group in big:
            key = (p.group, p.subject)
            if key in shown:
                continue
            shown.add(key)
            n = sum(1 for q in groups[p.group] if q.subject == p.subject)
            lines.append(str(p) + (f" (and {n - 1} more place{'s' if n > 2 else ''})"
                                   if n > 1 else ""))
        else:
            lines.append(str(p))
    for g in groups:
        if g in big:
            ps = groups[g]
            counts: dict[str, int] = {}
            for q in ps:
                counts[q.subject] = counts.get(q.subject, 0) + 1
            top = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
            listed = ", ".join(f"{k} ×{v}" for k, v in top[:8]) + (", …" if len(top) > 8 else "")
            lines.append(f"{len(counts)} {g}s in {len(ps)} places: {listed}")
    return lines


def count_line(errors: int, warnings: int, files: int | None = None) -> str:
    """The closing line of a report: '2 errors, 1 warning in 3 files'."""
    def n(k: int, w: str) -> str:
        return f"{k} {w}{'s' if k != 1 else ''}"
    return f"{n(errors, 'error')}, {n(warnings, 'warning')}" + (
        f" in {n(files, 'file')}" if files is not None else "")


class B3Error(Exception):
    """Base of every error b3py raises on purpose."""

    exit_code = 1

    def show(self) -> str:
        return f"error: {self}"


class LoadError(B3Error):
    """A file could not be loaded. Carries every problem found in one pass."""

    exit_code = 2

    def __init__(self, problems: Iterable[Problem], warnings: Iterable[Problem] = ()):
        self.problems = list(problems)
        self.warnings = list(warnings)
        super().__init__(self._text())

    def _text(self) -> str:
        n = len(self.problems)
        head = f"{n} problem{'s' if n != 1 else ''}"
        return head + ":\n" + "\n".join(f"  {line}" for line in summarize(self.problems))

    def show(self) -> str:
        lines = summarize([*self.problems, *self.warnings])
        if len(self.problems) + len(self.warnings) > 1:
            lines.append(count_line(len(self.problems), len(self.warnings)))
        return "\n".join(lines)

    def to_json(self) -> list[dict]:
        return [p.to_json() for p in [*self.problems, *self.warnings]]


class TreeError(B3Error):
    """A tree was used in a way that cannot work (e.g. ticked without a blackboard)."""


class RegistryError(B3Error):
    """A node class cannot be registered (bad name, clashing name, bad property declaration), or
    a node module does not load."""

    exit_code = 2


class QTableError(B3Error):
    """A Q-table file is unreadable, invalid, or belongs to another tree. The file is untouched."""

    exit_code = 2


class ConfigError(B3Error):
    """An experiment configuration or a command-line setting is invalid."""

    exit_code = 2


class WriteError(B3Error, OSError):
    """A file b3py writes could not be written (a full disk, no permission, a quota): the
    message names the file and the reason; nothing was half-written (writes are atomic). An
    ``OSError`` too, for callers that catch those."""

    exit_code = 1

    def __init__(self, path: Any, err: OSError, stream: bool = False):
        OSError.__init__(self, err.errno, err.strerror or str(err), str(path))
        self.path = str(path)
        self.reason = err.strerror or str(err)
        self.stream = stream  # a file written as it goes (a trace): what was written stays

    def __str__(self) -> str:
        return (f"{self.path}: cannot write: {self.reason} " +
                ("(the lines written before it are kept)" if self.stream else
                 "(nothing was written; an earlier file of that name is as it was)"))


class ScenarioError(B3Error):
    """An unknown scenario name or a scenario that cannot run the given tree."""

    exit_code = 2


@dataclass
class _Collector:
    """Gathers problems while a file is checked, so all of them are reported at once."""

    file: str
    errors: list[Problem] = field(default_factory=list)
    warnings: list[Problem] = field(default_factory=list)

    def error(self, ptr: str, message: str, group: str = "", subject: str = "") -> None:
        self.errors.append(Problem(self.file, ptr, message, "error", group, subject))

    def warn(self, ptr: str, message: str, group: str = "", subject: str = "") -> None:
        self.warnings.append(Problem(self.file, ptr, message, "warning", group, subject))

    def raise_if_errors(self) -> None:
        if self.errors:
            self.dedupe()
            raise LoadError(self.errors, self.warnings)

    def dedupe(self) -> None:
        """A subtree used twice is checked twice: report each problem once."""
        self.errors = list(dict.fromkeys(self.errors))
        self.warnings = list(dict.fromkeys(self.warnings))


def short_json(value: object, limit: int = 40) -> str:
    """A value as it would look in the file, cut to ``limit`` characters, for messages."""
    try:
        s = json.dumps(value, ensure_ascii=False, allow_nan=True)
    except (TypeError, ValueError):
        s = repr(value)
    return s if len(s) <= limit else s[: limit - 1] + "…"
