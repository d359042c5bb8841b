"""Scenario registry: simulated worlds that trees are run in by ``b3py trials``.

Scenarios are registered by name (``fire-1``, ``fire-2``); ``module:Class`` names a user's own.
Unknown names get "did you mean" suggestions.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

from b3py.base.errors import ConfigError, ScenarioError
from b3py.runs.scenarios.base import Scenario
from b3py.runs.trees import tree_path

_REGISTRY: dict[str, Any] = {}


def register(name: str, factory: Any) -> None:
    """Register a scenario factory (a Scenario subclass or a callable returning one)."""
    _REGISTRY[name] = factory


def names() -> list[str]:
    _builtin()
    return sorted(_REGISTRY)


ENTRY_POINT_GROUP = "b3py.scenarios"


def make(name: str, allow_import: bool = True) -> Scenario:
    """The scenario called ``name``: a registered one (built-in, or published by an installed
    package under the ``b3py.scenarios`` entry-point group), or ``module:Class`` for a user's own
    Scenario subclass. ``allow_import=False`` (names read from data files) refuses
    ``module:Class``: a file may not make b3py import and call arbitrary code."""
    _builtin()
    if name in _REGISTRY:
        return _REGISTRY[name]()
    if name.startswith("gym:"):  # a Gymnasium environment (b3py[gym]), docs/gym.md
        from b3py.runs.gym.scenario import GymScenario
        return GymScenario(name[4:], from_file=not allow_import)
    plugin = _entry_point(name)
    if plugin is not None:
        return _instance(plugin, name)
    if ":" in name:
        if not allow_import:
            raise ScenarioError(f"scenario {name!r}: a data file may name only registered "
                                f"scenarios ({', '.join(sorted(_REGISTRY))}, or one an installed "
                                f"package publishes under the {ENTRY_POINT_GROUP!r} entry points); "
                                "give module:Class on the command line (--scenario) instead")
        mod, _, attr = name.partition(":")
        from b3py.classic.registry import import_user_module
        try:
            m = import_user_module(mod)
            cls = getattr(m, attr)
        except Exception as e:
            raise ScenarioError(f"cannot load scenario {name!r}: {type(e).__name__}: {e}") from None
        return _instance(cls, name)
    hint = difflib.get_close_matches(name, list(_REGISTRY), n=3, cutoff=0.5)
    msg = f"unknown scenario {name!r}"
    msg += f"; did you mean {' or '.join(map(repr, hint))}?" if hint else ""
    msg += f" (known: {', '.join(sorted(_REGISTRY))}; or give module:Class)"
    raise ScenarioError(msg)


def _instance(cls: Any, name: str) -> Scenario:
    """Only a Scenario subclass is ever called."""
    if not (isinstance(cls, type) and issubclass(cls, Scenario)):
        raise ScenarioError(f"{name!r} is not a b3py.scenarios.Scenario subclass "
                            f"(got {type(cls).__name__})")
    try:
        return cls()
    except Exception as e:  # the user's constructor
        raise ScenarioError(f"scenario {name!r} failed to start: {type(e).__name__}: {e}") \
            from None


def _entry_point(name: str) -> Any:
    from importlib.metadata import entry_points
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            try:
                return ep.load()
            except Exception as e:
                raise ScenarioError(f"scenario entry point {name!r} ({ep.value}) failed to load: "
                                    f"{type(e).__name__}: {e}") from None
    return None


def _builtin() -> None:
    if not _REGISTRY:
        from b3py.runs.scenarios import fire
        register("fire-1", lambda: fire.FireScenario(1))
        register("fire-2", lambda: fire.FireScenario(2))


__all__ = ["Scenario", "register", "names", "make"]


def resolve_tree(tree: str | None, base: Path, scenario: str) -> str:
    """An experiment's tree: relative to the file's folder, else a tree shipped with b3py; none
    given: the scenario's shipped tree."""
    if tree is None:
        p = make(scenario).tree_path()
        if p is None:
            raise ConfigError(f"scenario {scenario!r} ships no tree: give one")
        return str(p)
    p = Path(tree)
    if not p.is_absolute() and not p.exists() and (base / p).exists():
        p = base / p
    if not p.exists() and tree_path(tree).exists():
        p = tree_path(tree)
    return str(p)
