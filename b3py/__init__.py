"""b3py: Behavior3 behavior trees for Python, with Q-learning nodes.

Load trees made in the Behavior3 editor and tick them exactly as behavior3js does (minus its
defects, unless ``compat="behavior3js"``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import _source_cli  # noqa: F401  (exposes cli/ as b3py.cli in a source checkout)

# The public names load on first use (PEP 562): ``import b3py`` stays cheap, so the command line
# starts at once and a Ctrl-C during start-up ends quietly. ``from b3py import X`` and
# ``b3py.X`` work as with eager imports.
_EXPORTS = {
    "learning": None, "qtable": None, "scenarios": None,
    "Error": "actions", "Failer": "actions", "Runner": "actions", "Succeeder": "actions",
    "Wait": "actions", "Blackboard": "blackboard",
    "MemPriority": "composites", "MemSequence": "composites", "Parallel": "composites",
    "Priority": "composites", "Sequence": "composites",
    "Inverter": "decorators", "Limiter": "decorators", "MaxTime": "decorators",
    "Repeater": "decorators", "RepeatUntilFailure": "decorators",
    "RepeatUntilSuccess": "decorators",
    "B3Error": "errors", "ConfigError": "errors", "LoadError": "errors", "Problem": "errors",
    "QTableError": "errors", "RegistryError": "errors", "ScenarioError": "errors",
    "TreeError": "errors",
    "LearningAction": "learning", "LearningComposite": "learning",
    "LoadWarning": "loader", "load": "loader", "read_node_list": "loader", "validate": "loader",
    "Action": "node", "BaseNode": "node", "Composite": "node", "Condition": "node",
    "Decorator": "node", "SubTree": "node",
    "Boolean": "properties", "Choice": "properties", "Int": "properties", "Json": "properties",
    "Names": "properties", "Number": "properties", "Prop": "properties", "String": "properties",
    "Registry": "registry", "default_registry": "registry",
    "ACTION": "status", "COMPOSITE": "status", "CONDITION": "status", "DECORATOR": "status",
    "ERROR": "status", "FAILURE": "status", "RUNNING": "status", "SUCCESS": "status",
    "Status": "status", "Tick": "tick", "Tracer": "trace", "record": "trace",
    "BehaviorTree": "tree",
    "save": "writer",
}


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
    if mod is None:
        value: object = importlib.import_module(f"{__name__}.{name}")
    else:
        value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


if TYPE_CHECKING:
    from . import learning, qtable, scenarios
    from .actions import Error, Failer, Runner, Succeeder, Wait
    from .blackboard import Blackboard
    from .composites import MemPriority, MemSequence, Parallel, Priority, Sequence
    from .decorators import (
        Inverter,
        Limiter,
        MaxTime,
        Repeater,
        RepeatUntilFailure,
        RepeatUntilSuccess,
    )
    from .errors import (
        B3Error,
        ConfigError,
        LoadError,
        Problem,
        QTableError,
        RegistryError,
        ScenarioError,
        TreeError,
    )
    from .learning import LearningAction, LearningComposite
    from .loader import LoadWarning, load, read_node_list, validate
    from .node import Action, BaseNode, Composite, Condition, Decorator, SubTree
    from .properties import Boolean, Choice, Int, Json, Names, Number, Prop, String
    from .registry import Registry, default_registry
    from .status import (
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
    from .tick import Tick
    from .trace import Tracer, record
    from .tree import BehaviorTree
    from .writer import save

__version__ = "0.1.0"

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
