"""b3py's error hierarchy. Each error knows its exit code and how to show itself (the click model).

Nothing but these escapes ``b3py.load``; the command line prints ``show()`` and exits with
``exit_code`` instead of a traceback.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field


def pointer(*parts: object) -> str:
    """A JSON pointer (RFC 6901) from path parts: ``pointer('nodes', 'a/b')`` -> ``/nodes/a~1b``."""
    out = []
    for p in parts:
        s = str(p).replace("~", "~0").replace("/", "~1")
        out.append("/" + s)
    return "".join(out)


@dataclass(frozen=True)
class Problem:
    """One defect found in a file: where it is and what was expected there."""

    file: str
    pointer: str
    message: str
    severity: str = "error"  # "error" or "warning"

    def __str__(self) -> str:
        where = f"{self.file}:{self.pointer or '/'}"
        tag = "" if self.severity == "error" else "warning: "
        return f"{where}: {tag}{self.message}"

    def to_json(self) -> dict:
        return {"file": self.file, "pointer": self.pointer, "severity": self.severity,
                "message": self.message}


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
        return head + ":\n" + "\n".join(f"  {p}" for p in self.problems)

    def show(self) -> str:
        return "\n".join(str(p) for p in [*self.problems, *self.warnings])

    def to_json(self) -> list[dict]:
        return [p.to_json() for p in [*self.problems, *self.warnings]]


class TreeError(B3Error):
    """A tree was used in a way that cannot work (e.g. ticked without a blackboard)."""


class RegistryError(B3Error):
    """A node class cannot be registered (bad name, clashing name, bad property declaration)."""


class QTableError(B3Error):
    """A Q-table file is unreadable, invalid, or belongs to another tree. The file is untouched."""

    exit_code = 2


class ConfigError(B3Error):
    """An experiment configuration or a command-line setting is invalid."""

    exit_code = 2


class ScenarioError(B3Error):
    """An unknown scenario name or a scenario that cannot run the given tree."""

    exit_code = 2


@dataclass
class _Collector:
    """Gathers problems while a file is checked, so all of them are reported at once."""

    file: str
    errors: list[Problem] = field(default_factory=list)
    warnings: list[Problem] = field(default_factory=list)

    def error(self, ptr: str, message: str) -> None:
        self.errors.append(Problem(self.file, ptr, message, "error"))

    def warn(self, ptr: str, message: str) -> None:
        self.warnings.append(Problem(self.file, ptr, message, "warning"))

    def raise_if_errors(self) -> None:
        if self.errors:
            raise LoadError(self.errors, self.warnings)


def short_json(value: object, limit: int = 40) -> str:
    """A value as it would look in the file, cut to ``limit`` characters, for messages."""
    try:
        s = json.dumps(value, ensure_ascii=False, allow_nan=True)
    except (TypeError, ValueError):
        s = repr(value)
    return s if len(s) <= limit else s[: limit - 1] + "…"
