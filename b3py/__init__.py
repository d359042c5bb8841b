"""b3py: Behavior3 behavior trees for Python, with Q-learning nodes.

Load trees made in the Behavior3 editor and tick them exactly as behavior3js does (minus its
defects, unless ``compat="behavior3js"``).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from . import _source_cli  # noqa: F401  (exposes cli/ as b3py.cli in a source checkout)
from ._version import __version__

# The public names load on first use (PEP 562): ``import b3py`` stays cheap, so the command line
# starts at once and a Ctrl-C during start-up ends quietly. ``from b3py import X`` and
# ``b3py.X`` work as with eager imports.
_EXPORTS: dict[str, str | None] = {
    "batch": None, "gym": None, "learning": None, "qtable": None, "scenarios": None,  # (modules)
    "Error": "core.actions", "Failer": "core.actions", "Runner": "core.actions",
    "Succeeder": "core.actions", "Wait": "core.actions",
    "Blackboard": "core.blackboard",
    "MemPriority": "core.composites", "MemSequence": "core.composites", "Parallel": "core.composites",
    "Priority": "core.composites", "Sequence": "core.composites",
    "Inverter": "core.decorators", "Limiter": "core.decorators", "MaxTime": "core.decorators",
    "Repeater": "core.decorators", "RepeatUntilFailure": "core.decorators",
    "RepeatUntilSuccess": "core.decorators",
    "B3Error": "base.errors", "ConfigError": "base.errors", "LoadError": "base.errors",
    "Problem": "base.errors", "QTableError": "base.errors", "RegistryError": "base.errors",
    "ScenarioError": "base.errors", "TreeError": "base.errors",
    "LearningAction": "learning", "LearningComposite": "learning",
    "LoadWarning": "classic.loader", "load": "classic.loader", "read_node_list": "classic.loader",
    "validate": "classic.loader",
    "Action": "core.node", "BaseNode": "core.node", "Composite": "core.node", "Condition": "core.node",
    "Decorator": "core.node", "SubTree": "core.node",
    "Boolean": "core.properties", "Choice": "core.properties", "Int": "core.properties",
    "Json": "core.properties", "Names": "core.properties", "Number": "core.properties",
    "Prop": "core.properties", "String": "core.properties",
    "Registry": "classic.registry", "default_registry": "classic.registry",
    "ACTION": "core.status", "COMPOSITE": "core.status", "CONDITION": "core.status",
    "DECORATOR": "core.status", "ERROR": "core.status", "FAILURE": "core.status",
    "RUNNING": "core.status", "SUCCESS": "core.status", "Status": "core.status",
    "Tick": "core.tick",
    "Tracer": "traces.trace", "record": "traces.trace",
    "BehaviorTree": "core.tree",
    "save": "classic.writer",
}


#: The modules that moved into the layer packages (docs/architecture.md), by their old names:
#: ``import b3py.loader``, ``from b3py.trees import tree_path``, pickles and monkeypatches of
#: them go on working, on the very same module objects.
MOVED = {
    "b3py.errors": "b3py.base.errors", "b3py.atomic": "b3py.base.atomic",
    "b3py.schemas": "b3py.base.schemas", "b3py.validity": "b3py.base.validity",
    **{f"b3py.{m}": f"b3py.core.{m}" for m in (
        "status", "properties", "blackboard", "node", "tick", "tree", "compiled", "composites",
        "decorators", "actions", "analysis")},
    "b3py.qtable": "b3py.learning.qtable",
    **{f"b3py.{m}": f"b3py.classic.{m}" for m in ("loader", "writer", "upgrade", "registry",
                                                  "display")},
    "b3py.trace": "b3py.traces.trace", "b3py.viewer": "b3py.traces.viewer",
    "b3py.v2.tracing": "b3py.traces.v2",
    "b3py.gym": "b3py.runs.gym",  # (not moved: its public name)
    "b3py.scenarios": "b3py.runs.scenarios", "b3py.scenarios.base": "b3py.runs.scenarios.base",
    "b3py.scenarios.fire": "b3py.runs.scenarios.fire",
    **{f"b3py.{m}": f"b3py.runs.{m}" for m in ("trials", "report", "sweep", "sweep_report", "pool",
                                               "outdir", "experiment", "trees")},
}


class _Moved:
    """Finds a moved module under its old name: the same module object as under its new one."""

    def find_spec(self, name: str, path: object = None, target: object = None) -> object:
        if name not in MOVED:
            return None
        import importlib.util
        return importlib.util.spec_from_loader(name, self)  # type: ignore[arg-type]

    def create_module(self, spec: object) -> object:
        import importlib
        return importlib.import_module(MOVED[spec.name])  # type: ignore[attr-defined]

    def exec_module(self, module: object) -> None:
        import importlib.util
        # (importing it under the old name set its __spec__ to the alias's: put its own back)
        module.__spec__ = importlib.util.find_spec(module.__name__)  # type: ignore[attr-defined]


if not any(type(f).__name__ == "_Moved" for f in sys.meta_path):
    sys.meta_path.insert(0, _Moved())  # type: ignore[arg-type]


def __getattr__(name: str) -> object:
    import importlib
    if name not in _EXPORTS:
        if not name.startswith("_"):  # a submodule (b3py.loader, b3py.report, ...)
            try:
                value = importlib.import_module(f"{__name__}.{name}")
            except ModuleNotFoundError as e:
                if e.name != f"{__name__}.{name}":
                    raise
            else:
                globals()[name] = value
                return value
        raise AttributeError(f"module 'b3py' has no attribute {name!r}")
    mod = _EXPORTS[name]
    if mod is None:  # (a module: learning, qtable, scenarios)
        value: object = importlib.import_module(MOVED.get(f"{__name__}.{name}",
                                                          f"{__name__}.{name}"))
    else:
        value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


if TYPE_CHECKING:
    from . import learning
    from .base.errors import (
        B3Error,
        ConfigError,
        LoadError,
        Problem,
        QTableError,
        RegistryError,
        ScenarioError,
        TreeError,
    )
    from .classic.loader import LoadWarning, load, read_node_list, validate
    from .classic.registry import Registry, default_registry
    from .classic.writer import save
    from .core.actions import Error, Failer, Runner, Succeeder, Wait
    from .core.blackboard import Blackboard
    from .core.composites import MemPriority, MemSequence, Parallel, Priority, Sequence
    from .core.decorators import (
        Inverter,
        Limiter,
        MaxTime,
        Repeater,
        RepeatUntilFailure,
        RepeatUntilSuccess,
    )
    from .core.node import Action, BaseNode, Composite, Condition, Decorator, SubTree
    from .core.properties import Boolean, Choice, Int, Json, Names, Number, Prop, String
    from .core.status import (
        ACTION,
        COMPOSITE,
        CONDITION,
        DECORATOR,
        ERROR,
        FAILURE,
        RUNNING,
        SUCCESS,
        Status,
    )
    from .core.tick import Tick
    from .core.tree import BehaviorTree
    from .learning import LearningAction, LearningComposite, qtable
    from .runs import scenarios
    from .traces.trace import Tracer, record


__all__ = [
    "Action", "BaseNode", "BehaviorTree", "Blackboard", "Boolean", "B3Error", "Choice",
    "Composite", "Condition", "ConfigError", "Decorator", "Error", "Failer", "Int", "Inverter",
    "Json", "Limiter", "LoadError", "LoadWarning", "MaxTime", "MemPriority", "MemSequence", "Names", "Number",
    "Parallel", "Priority", "Problem", "Prop", "QTableError", "Registry", "RegistryError",
    "RepeatUntilFailure", "RepeatUntilSuccess", "Repeater", "Runner", "ScenarioError",
    "Sequence", "Status", "String", "SubTree", "Succeeder", "Tick", "Tracer", "TreeError",
    "Wait", "default_registry", "record", "LearningAction", "LearningComposite", "learning", "qtable",
    "scenarios", "load", "read_node_list", "save", "validate",
    "SUCCESS", "FAILURE", "RUNNING", "ERROR", "ACTION", "COMPOSITE", "CONDITION", "DECORATOR",
    "__version__",
]
