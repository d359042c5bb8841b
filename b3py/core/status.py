"""Node statuses and categories: the four values every Behavior3 runtime agrees on."""

from __future__ import annotations

from enum import IntEnum


class Status(IntEnum):
    """What a node's ``tick`` returns. The values are behavior3js's, so files and traces agree."""

    SUCCESS = 1
    """The node reached its goal."""
    FAILURE = 2
    """The node could not reach its goal; a Priority tries its next child."""
    RUNNING = 3
    """The node needs more ticks; it stays open until it returns something else."""
    ERROR = 4
    """Something is wrong (e.g. a decorator without a child); stops Sequence and Priority alike."""


SUCCESS = Status.SUCCESS
FAILURE = Status.FAILURE
RUNNING = Status.RUNNING
ERROR = Status.ERROR

COMPOSITE = "composite"
DECORATOR = "decorator"
ACTION = "action"
CONDITION = "condition"
TREE = "tree"
"""The editor's category for subtree-reference blocks (project files only)."""

CATEGORIES = (COMPOSITE, DECORATOR, ACTION, CONDITION)


def status_name(value: object) -> str:
    """Name of a status for traces; anything a node returned that is not a status is shown as is."""
    try:
        return Status(value).name  # type: ignore[arg-type]
    except (ValueError, TypeError):
        return repr(value)
