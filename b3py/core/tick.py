"""The per-call tick object: what a node's hooks receive."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from b3py.core.blackboard import Blackboard, TreeMemory
    from b3py.core.tree import BehaviorTree


class Tick:
    """What a node's hooks get in one ``tree.tick()``: ``tick.tree``, ``tick.blackboard``,
    ``tick.target``. An agent's next tick reuses it when nothing else held it at the end of the
    tick (it then drops the blackboard and the target: no cycle through the blackboard); a
    node that keeps a tick keeps it as it was, and a tick inside a tick gets its own.

    ``_stack`` holds the nodes entered and not yet closed in this tick, in entry order;
    ``_flags`` and ``_mem`` are the agent's open flags and node memory for this tree.
    """

    __slots__ = ("tree", "blackboard", "target", "_stack", "_push", "_flags", "_mem", "tracer",
                 "budget", "exhausted")

    def __init__(self, tree: BehaviorTree, blackboard: Blackboard, target: Any,
                 mem: TreeMemory, tracer: Any = None):
        self.tree = tree
        self.blackboard = blackboard
        self.target = target
        self._stack: list = []
        self._push = self._stack.append  # bound once: the driver's hottest call
        self._flags = mem.flags
        self._mem = mem
        self.tracer = tracer
        # node executions the looping decorators may still spend in this tick (each iteration
        # is charged its child's subtree size); at 0 they end with ERROR and set ``exhausted``
        self.budget = tree.tick_budget if tracer is None else min(tree.tick_budget,
                                                                   tracer.max_budget)
        self.exhausted: Any = None

    def memory(self, node: Any) -> dict[str, Any]:
        """The calling node's own memory for this agent and tree (behavior3js's node scope)."""
        return self._mem.node(node.id)

    @property
    def open_nodes(self) -> list:
        """The nodes entered in this tick and not closed yet (a copy)."""
        return list(self._stack)
