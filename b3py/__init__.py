"""b3py: Behavior3 behavior trees for Python, with Q-learning nodes.

Load trees made in the Behavior3 editor and tick them exactly as behavior3js does (minus its
defects, unless ``compat="behavior3js"``).
"""

from __future__ import annotations

from . import (
    _source_cli,  # noqa: F401  (exposes cli/ as b3py.cli in a source checkout)
    learning,
    qtable,
    scenarios,
)
from .actions import Error, Failer, Runner, Succeeder, Wait
from .blackboard import Blackboard
from .composites import MemPriority, MemSequence, Parallel, Priority, Sequence
from .decorators import Inverter, Limiter, MaxTime, Repeater, RepeatUntilFailure, RepeatUntilSuccess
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
from .status import ACTION, COMPOSITE, CONDITION, DECORATOR, ERROR, FAILURE, RUNNING, SUCCESS, Status
from .tick import Tick
from .trace import Tracer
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
    "Wait", "default_registry", "LearningAction", "LearningComposite", "learning", "qtable",
    "scenarios", "load", "read_node_list", "save", "validate",
    "SUCCESS", "FAILURE", "RUNNING", "ERROR", "ACTION", "COMPOSITE", "CONDITION", "DECORATOR",
    "__version__",
]
