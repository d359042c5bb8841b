"""The trees shipped with b3py (``trees/`` in the source, ``b3py/trees`` when installed)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import ConfigError


def tree_dir() -> Path:
    inside = resources.files("b3py") / "trees"
    if inside.is_dir():
        return Path(str(inside))
    return Path(__file__).resolve().parent.parent / "trees"


def tree_path(name: str) -> Path:
    return tree_dir() / name


def shipped() -> list[Path]:
    return sorted(tree_dir().glob("*.json"))


def resolve_tree(tree: str | None, base: Path, scenario: str) -> str:
    """An experiment's tree: relative to the file's folder, else a tree shipped with b3py; none
    given: the scenario's shipped tree."""
    from . import scenarios
    if tree is None:
        p = scenarios.make(scenario).tree_path()
        if p is None:
            raise ConfigError(f"scenario {scenario!r} ships no tree: give one")
        return str(p)
    p = Path(tree)
    if not p.is_absolute() and not p.exists() and (base / p).exists():
        p = base / p
    if not p.exists() and tree_path(tree).exists():
        p = tree_path(tree)
    return str(p)
