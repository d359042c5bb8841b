"""Scenario registry: simulated worlds that trees are run in by ``b3py trials``.

Scenarios are registered by name (``fire-1``, ``fire-2``); ``module:Class`` names a user's own.
Unknown names get "did you mean" suggestions.
"""

from __future__ import annotations

import difflib
import importlib
from typing import Any

from ..errors import ScenarioError
from .base import Scenario

_REGISTRY: dict[str, Any] = {}


def register(name: str, factory: Any) -> None:
    """Register a scenario factory (a Scenario subclass or a callable returning one)."""
    _REGISTRY[name] = factory


def names() -> list[str]:
    _builtin()
    return sorted(_REGISTRY)


def make(name: str) -> Scenario:
    """The scenario called ``name``, or ``module:Class`` for a user's own Scenario subclass."""
    _builtin()
    if name in _REGISTRY:
        return _REGISTRY[name]()
    if ":" in name:
        mod, _, attr = name.partition(":")
        try:
            cls = getattr(importlib.import_module(mod), attr)
        except Exception as e:
            raise ScenarioError(f"cannot load scenario {name!r}: {type(e).__name__}: {e}") from None
        obj = cls()
        if not isinstance(obj, Scenario):
            raise ScenarioError(f"{name!r} is not a b3py.scenarios.Scenario subclass")
        return obj
    hint = difflib.get_close_matches(name, list(_REGISTRY), n=3, cutoff=0.5)
    msg = f"unknown scenario {name!r}"
    msg += f"; did you mean {' or '.join(map(repr, hint))}?" if hint else ""
    msg += f" (known: {', '.join(sorted(_REGISTRY))}; or give module:Class)"
    raise ScenarioError(msg)


def _builtin() -> None:
    if not _REGISTRY:
        from . import fire
        register("fire-1", lambda: fire.FireScenario(1))
        register("fire-2", lambda: fire.FireScenario(2))


__all__ = ["Scenario", "register", "names", "make"]
