"""The blackboard: one per agent, with behavior3js's three scopes (global, tree, node-in-tree).

A tree keeps no per-agent state of its own: everything an agent's tick changes lives here, so one
loaded tree can serve thousands of agents. Per tree, the node flags live in a ``bytearray`` (one
byte a node) and node memory is created only for nodes that use it. A Mem composite's flag also
holds its running child (``runningChild`` reads it, see ``TreeMemory.running_child``).
"""

from __future__ import annotations

from typing import Any

#: a Mem composite's open flag holds 1 + its running child below this index; from it on, the flag
#: holds WIDE + 1 and the index is in the node's memory (``runningChild``)
WIDE = 254


class TreeMemory:
    """Everything one tree remembers for one agent."""

    __slots__ = ("values", "nodes", "flags", "open_nodes", "index", "coded", "tick")

    def __init__(self) -> None:
        self.values: dict[str, Any] = {}
        self.nodes: dict[str, dict[str, Any]] = {}
        self.flags: bytearray = bytearray()
        self.open_nodes: list = []
        self.index: dict[str, int] | None = None  # the tree's node ids -> flag positions
        #: the Mem composites, whose open flag is 1 + their running child (composites._Mem)
        self.coded: dict[str, int] = {}
        #: the Tick this agent's ticks of the tree reuse (``BehaviorTree.tick`` renews it)
        self.tick: Any = None

    def __copy__(self) -> TreeMemory:
        new = TreeMemory.__new__(TreeMemory)
        for k in self.__slots__:
            setattr(new, k, getattr(self, k))
        new.tick = None  # (a Tick made for this memory: the copy makes its own)
        return new

    def __deepcopy__(self, memo: dict) -> TreeMemory:
        """The agent's memory copied (``copy.deepcopy(blackboard)``: a snapshot of the agent).
        The tree's nodes it names (open nodes) and the tree's index stay the tree's; a copy
        of the tree maps them to its own by id when it first ticks this agent
        (``BehaviorTree.memory``), whichever of the two was copied first."""
        import copy
        return self.snapshot(lambda v: copy.deepcopy(v, memo))

    def snapshot(self, copied: Any) -> TreeMemory:
        """A copy of this memory whose values and node memory are ``copied(...)`` of this
        one's, its flags and open-node list its own, the tree's nodes and index shared
        (``__deepcopy__``; a search that copies agents by the thousand, with its own
        copier)."""
        new = self.__copy__()
        new.values = copied(self.values)
        new.nodes = copied(self.nodes)
        new.flags = bytearray(self.flags)
        new.open_nodes = list(self.open_nodes)
        return new

    def running_child(self, node_id: str) -> int | None:
        """A Mem composite's running child while it is open (kept in its flag), else what its
        node memory says (``None``: nothing)."""
        f = self.flags[self.coded[node_id]]
        if 0 < f <= WIDE:
            return f - 1
        d = self.nodes.get(node_id)
        return None if d is None else d.get("runningChild")

    def remember_child(self, idx: int, node_id: str, i: int) -> None:
        """Keep ``i`` as the running child of the open Mem composite at flag ``idx``."""
        if i < WIDE:
            self.flags[idx] = i + 1
        else:
            self.flags[idx] = WIDE + 1
            self.node(node_id)["runningChild"] = i

    def node(self, node_id: str) -> dict[str, Any]:
        m = self.nodes.get(node_id)
        if m is None:
            m = self.nodes[node_id] = {}
        return m


class Blackboard:
    """Key/value memory of one agent. Scopes are tested for truthiness, as in behavior3js."""

    __slots__ = ("_base", "_trees", "__weakref__")

    def __init__(self) -> None:
        self._base: dict[str, Any] = {}
        self._trees: dict[str, TreeMemory] = {}

    def _tree(self, tree_scope: str) -> TreeMemory:
        m = self._trees.get(tree_scope)
        if m is None:
            m = self._trees[tree_scope] = TreeMemory()
        return m

    def get(self, key: str, tree_scope: str | None = None, node_scope: str | None = None) -> Any:
        """The value of ``key`` in the given scope, or ``None`` when it is not set."""
        if not tree_scope:
            return self._base.get(key)
        mem = self._tree(tree_scope)
        if node_scope:
            if key == "isOpen" and mem.index is not None and node_scope in mem.index:
                i = mem.index[node_scope]
                return bool(mem.flags[i]) if i < len(mem.flags) else False
            if key == "runningChild" and node_scope in mem.coded:
                return mem.running_child(node_scope)
            d = mem.nodes.get(node_scope)
            return None if d is None else d.get(key)
        if key == "openNodes":
            return list(mem.open_nodes)
        if key == "nodeMemory":
            return mem.nodes
        return mem.values.get(key)

    def set(self, key: str, value: Any, tree_scope: str | None = None,
            node_scope: str | None = None) -> None:
        """Set ``key`` in the given scope."""
        if not tree_scope:
            self._base[key] = value
            return
        mem = self._tree(tree_scope)
        if node_scope:
            if key == "isOpen" and mem.index is not None and node_scope in mem.index:
                i = mem.index[node_scope]
                if not value:
                    mem.flags[i] = 0
                elif not mem.flags[i]:  # (an open Mem composite keeps its running child)
                    mem.flags[i] = 1
                return
            if (key == "runningChild" and node_scope in mem.coded and type(value) is int
                    and value >= 0 and mem.flags[mem.coded[node_scope]]):  # open: resumes there
                mem.remember_child(mem.coded[node_scope], node_scope, value)
                return
            mem.node(node_scope)[key] = value
            return
        if key == "openNodes":
            mem.open_nodes = list(value)
            return
        mem.values[key] = value

    def __contains__(self, key: str) -> bool:
        return key in self._base

    def __repr__(self) -> str:
        return f"Blackboard(keys={sorted(self._base)!r}, trees={len(self._trees)})"
