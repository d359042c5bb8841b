"""b3py: Behavior3 behavior trees for Python, with Q-learning nodes.

Load trees made in the Behavior3 editor and tick them exactly as behavior3js does (minus its
defects, unless ``compat="behavior3js"``).
"""

from __future__ import annotations


def _source_cli() -> None:
    """In a source checkout or an editable install the command line lives in ``cli/`` beside the
    package (a wheel installs it inside, as ``b3py/cli``): expose it as ``b3py.cli`` all the same,
    without making a top-level ``cli`` module importable."""
    import importlib.util
    import os
    import sys

    here = os.path.dirname(os.path.abspath(__file__))
    src = os.path.join(os.path.dirname(here), "cli")
    if os.path.isdir(os.path.join(here, "cli")) or not os.path.isfile(os.path.join(src, "main.py")):
        return
    spec = importlib.util.spec_from_file_location(
        __name__ + ".cli", os.path.join(src, "__init__.py"), submodule_search_locations=[src])
    if spec is None or spec.loader is None:
        return
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)


_source_cli()

from . import learning, qtable, scenarios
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
