"""The trees shipped with b3py (``trees/`` in the source, ``b3py/trees`` when installed)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def tree_dir() -> Path:
    inside = resources.files("b3py") / "trees"
    if inside.is_dir():
        return Path(str(inside))
    return Path(__file__).resolve().parents[2] / "trees"  # (b3py/runs/ -> the checkout)


def tree_path(name: str) -> Path:
    return tree_dir() / name


def shipped() -> list[Path]:
    return sorted(tree_dir().glob("*.json"))
