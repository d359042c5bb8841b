"""BehaviorTree: a loaded tree, ticked for any number of agents (one Blackboard each)."""

from __future__ import annotations

import sys
import time
import uuid
from collections.abc import Callable, Iterator
from typing import Any

from b3py.base.errors import TreeError
from b3py.base.limits import FRAMES_PER_LEVEL, room_for  # noqa: F401  (their old place)
from b3py.core.blackboard import Blackboard, TreeMemory
from b3py.core.composites import _Mem
from b3py.core.node import BaseNode, Decorator, SubTree, wire
from b3py.core.status import ERROR, Status
from b3py.core.tick import Tick

COMPAT_MODES = (None, "behavior3js")
#: Node executions the looping decorators may spend in one tick before it ends with ERROR
#: (``tickBudget`` tree property, ``tick_budget=`` / ``--tick-budget``): far above any sane tree,
#: low enough that a ``Repeater maxLoop 1e308`` cannot hang the process.
DEFAULT_TICK_BUDGET = 5_000_000


#: the reference count of an object (CPython): a Tick is reused only when nothing else holds it
_refs = getattr(sys, "getrefcount", lambda obj: 0)


def monotonic_ms() -> int:
    """The default tree clock: integer milliseconds from a monotonic source."""
    return time.monotonic_ns() // 1_000_000


def _shared(last: list, curr: list) -> int:
    """A length p with ``last[:p] == curr[:p]`` (not always the longest): the running path
    changes at its deep end, so p is sought from the end, each try compared at C speed."""
    short = min(len(last), len(curr))
    p, step = short, 1
    while p and last[:p] != curr[:p]:
        p = max(0, short - step)
        step *= 2
    return p


_STATUS_VALUES = frozenset(Status)


def _is_status(v: Any) -> bool:
    """A status, or a plain number equal to one (``return 1``, as behavior3js code does)."""
    try:
        return v in _STATUS_VALUES
    except TypeError:  # (unhashable: a list, a dict)
        return False


class BehaviorTree:
    """A tree of node instances. It holds no per-agent state: that is in the Blackboard.

    ``compat="behavior3js"`` reproduces the reference runtime's quirks A–D; the default fixes
    them (``semantics.md``).
    """

    def __init__(self, root: BaseNode | None = None, *, title: str = "The behavior tree",
                 description: str = "", properties: dict | None = None,
                 compat: str | None = None, clock: Callable[[], float] | None = None,
                 id: str | None = None) -> None:
        if compat not in COMPAT_MODES:
            raise TreeError(f"compat must be None or 'behavior3js', got {compat!r}")
        self.id = str(uuid.uuid4())
        self.file_id = id
        self.title = title
        self.description = description
        self.properties = dict(properties or {})
        self.compat = compat
        self.clock: Callable[[], float] = clock or monotonic_ms
        self.root = root
        self.tracer: Any = None
        self.display: dict | None = None
        self.source: Any = None  # set by the loader: what the tree was read from
        budget = self.properties.get("tickBudget")
        self.tick_budget: int = (int(budget) if isinstance(budget, (int, float)) and
                                 not isinstance(budget, bool) and 0 < budget < 2 ** 62
                                 else DEFAULT_TICK_BUDGET)
        self.exhausted: str | None = None  # why the last tick ended with ERROR (budget)
        #: built-in Sequence/Priority run compiled (b3py.compiled); False: the generic drivers
        self.compiled = True
        self._traced = False  # wired with a tracer once: its nodes may hold closers of their own
        self._nodes: list[BaseNode] = []
        self._index: dict[str, int] = {}
        self._coded: dict[str, int] = {}
        self._build()

    # ---- structure ----------------------------------------------------------------------
    def _build(self) -> None:
        nodes: list[BaseNode] = []
        index: dict[str, int] = {}
        problems: list[str] = []
        if self.root is not None:
            stack = [self.root]
            while stack:
                n = stack.pop()
                if n._tree is not None and n._tree is not self:
                    raise TreeError(f"node {n!r} already belongs to another tree")
                if n.id in index:
                    raise TreeError(f"node id {n.id!r} appears twice in the tree (a node may have"
                                    " one parent only)")
                n._idx = len(nodes)
                index[n.id] = n._idx
                nodes.append(n)
                n._tree = self
                kids = n.children or ((n.child,) if n.child is not None else ())
                stack.extend(reversed(kids))
        compat = self.compat == "behavior3js"
        for n in nodes:
            if not n._configured or n._compat != compat:
                for key, msg in n._configure(compat):
                    problems.append(f"{n!r} property {key!r}: {msg}")
        if problems:
            raise TreeError("invalid node properties:\n  " + "\n  ".join(problems))
        self._nodes = nodes
        self._index = index
        # subtree sizes (children follow their parent in ``nodes``): a loop iteration's cost
        size = [1] * len(nodes)
        depth = [1] * len(nodes)
        # every node with several children leaves at most one of them open (its class itself,
        # not a subclass, says ``_one_open``: the built-in Sequence, Priority and Mem* stop at a
        # RUNNING child, a learning composite runs one): an agent's open nodes are then always
        # one path from the root, and tick() can close them by looking at its deep end
        one_path = True
        # Mem composites keep their running child in their open flag (what the blackboard's
        # runningChild key reads for them)
        coded = {}
        for n in reversed(nodes):
            kids = n.children or ((n.child,) if n.child is not None else ())
            if not kids:
                continue  # a leaf (most nodes)
            i = n._idx
            for k in kids:
                size[i] += size[k._idx]
                if depth[k._idx] >= depth[i]:
                    depth[i] = depth[k._idx] + 1
            if n.child is not None and hasattr(type(n), "_cost"):
                n._cost = size[n.child._idx]  # type: ignore[attr-defined]
            if len(kids) > 1 and not type(n).__dict__.get("_one_open", False):
                one_path = False
            if isinstance(n, _Mem) and type(n).tick is _Mem.tick:
                coded[n.id] = i
        self.depth = depth[0] if nodes else 0
        self._one_path = one_path
        self._coded = coded
        room_for(self.depth)
        self._wire()

    def _wire(self) -> None:
        """Drivers for every node: top-down (a compiled parent marks the children it runs
        inline: their drivers are made on first use), then bottom-up (compiled parents get
        their function, every parent its children's drivers)."""
        compat = self.compat == "behavior3js"
        tracer = self.tracer
        compiled = tracer is None and self.compiled
        traced_before = self._traced
        if tracer is not None:
            self._traced = True
        from b3py.core.compiled import compilable, compile_node, inlined
        lazy: set[int] = set()  # run inline by a compiled parent: driver made on first use
        for n in self._nodes:  # parents before their children
            if compiled and n.children and compilable(n):
                lazy.update(c._idx for c in n.children if inlined(c))
            if n._idx in lazy:  # (del, not __dict__: reading that would make each node a dict)
                try:
                    del n._execute
                except AttributeError:
                    pass
                if traced_before:  # (a raised AttributeError per node costs ~1 µs)
                    try:
                        del n._closer  # a traced closer no longer: the class's method
                    except AttributeError:
                        pass
            else:
                wire(n, compat, tracer)
        for n in reversed(self._nodes):  # children before their parents
            if n.children:
                if compiled and compilable(n):
                    compile_node(n, compat)
                    try:
                        del n._execs  # made on first use (its own tick's)
                    except AttributeError:
                        pass
                else:
                    n._execs = tuple(c._execute for c in n.children)  # type: ignore[attr-defined]
            else:
                n._execs = ()
            if isinstance(n, (Decorator, SubTree)):  # (their _child_exec)
                n._child_exec = n.child._execute if n.child is not None else None  # type: ignore[attr-defined]

    def _budget_exhausted(self, tick: Tick) -> Status:
        budget = self.tick_budget
        traced = tick.tracer is not None and tick.tracer.max_budget < budget
        if traced:
            budget = tick.tracer.max_budget
        self.exhausted = self.budget_message(tick.exhausted, budget, traced)
        return ERROR

    @staticmethod
    def budget_message(n: Any, budget: int, traced: bool = False) -> str:
        """Why a tick ended with ERROR: the loop ``n`` found its budget used up."""
        where = getattr(n, "_source_ptr", "")
        loops = getattr(n, "maxLoop", None)
        loops = f"{loops:.3g}" if isinstance(loops, int) and loops > 10 ** 6 else str(loops)
        return (f"the tick used up its budget of {budget:,} node executions"
                + (" (traced ticks get at most Tracer.max_budget)" if traced else "")
                + f" in {type(n).name} {n.display_title()!r}"
                + (f" ({where})" if where else "")
                + f" with maxLoop {loops}: the tick ends with ERROR (raise the tree's "
                "tickBudget property, or --tick-budget, if the loop is meant to run "
                "that long)")

    def trace(self, tracer: Any) -> None:
        """Attach a Tracer (or None to detach). Re-wires the drivers; untraced costs nothing."""
        self.tracer = tracer
        for n in self._nodes:
            if hasattr(type(n), "_tracer"):  # learning nodes report their updates
                n._tracer = tracer  # type: ignore[attr-defined]
        self._wire()

    def nodes(self) -> Iterator[BaseNode]:
        """Every node reachable from the root, depth first, in child order."""
        return iter(self._nodes)

    def find(self, node_id: str) -> BaseNode:
        try:
            return self._nodes[self._index[node_id]]
        except KeyError:
            raise TreeError(f"no node with id {node_id!r} in tree {self.title!r}") from None

    def __len__(self) -> int:
        return len(self._nodes)

    # ---- ticking ------------------------------------------------------------------------
    def memory(self, blackboard: Blackboard) -> TreeMemory:
        mem = blackboard._trees.get(self.id)
        if mem is None or mem.index is not self._index:
            mem = blackboard._tree(self.id)
            if len(mem.flags) != len(self._nodes):
                mem.flags = bytearray(len(self._nodes))
            mem.index = self._index
            mem.coded = self._coded
            mem.tick = None
            if any(n._tree is not self for n in mem.open_nodes):  # another tree's nodes (the
                # agent's memory copied before this tree was copied from that one): this
                # tree's nodes of the same ids
                index = self._index
                mem.open_nodes = [self._nodes[index[n.id]] for n in mem.open_nodes
                                  if n.id in index]
        return mem

    def tick(self, target: Any = None, blackboard: Blackboard | None = None) -> Status:
        """Tick the tree once for the agent whose memory is ``blackboard``; return the status."""
        if blackboard is None:
            raise TreeError("tick needs a blackboard: tree.tick(target, b3py.Blackboard())")
        mem = blackboard._trees.get(self.id)
        if mem is None or mem.index is not self._index:
            mem = self.memory(blackboard)
        root = self.root
        if root is None:
            return ERROR
        tick = mem.tick
        if tick is not None and tick.blackboard is None and self.tracer is None:
            # the agent's Tick of its last tick, which nothing else held at its end (else the
            # slot is empty) and no tick of this agent is running (it has no blackboard between
            # ticks): renewed, cheaper than a new one
            stack = []
            tick._stack = stack
            tick._push = stack.append
            tick.blackboard = blackboard
            tick.target = target
            tick.budget = self.tick_budget
            tick.exhausted = None
        else:
            tick = Tick(self, blackboard, target, mem, self.tracer)
            if self.tracer is None:
                mem.tick = tick
        try:
            state = root._execute(tick)
            if tick.exhausted is not None:
                state = self._budget_exhausted(tick)
            elif self.exhausted is not None:
                self.exhausted = None
            if state.__class__ is not Status and self.compat is None and not _is_status(state):
                raise TreeError(f"the tree's tick returned {state!r}, not a status: a node's "
                                "tick returned it (a tick returns b3py.SUCCESS, FAILURE, RUNNING "
                                "or ERROR: did one forget its return?)")
            last = mem.open_nodes
            curr = tick._stack
            if self.compat is None:
                if not last:
                    pass
                elif self._one_path and not mem.flags[last[-1]._idx]:
                    # last tick's open nodes were one path and its deepest node was run or
                    # closed in this tick: so was every node above it, nothing is left to close
                    pass
                elif last != curr:  # same running path as last tick: nothing to close
                    # nodes on a shared prefix of both paths stay open; only the rest is seen
                    flags = mem.flags
                    p = len(last) - 1
                    if last[:p] == curr[:p]:  # the usual change: the deepest entry replaced
                        n = last[p]
                        if flags[n._idx] and n not in curr:
                            n._closer(tick)
                    else:
                        still = None  # the open set, made once: O(1) a membership test
                        for n in reversed(last[_shared(last, curr):]):  # deepest first
                            if flags[n._idx]:
                                if still is None:
                                    still = set(curr)
                                if n not in still:
                                    n._closer(tick)
                mem.open_nodes = curr
            else:
                curr = list(curr)
                start = len(last) - 1  # the usual change: the deepest entry replaced
                if start < 0:
                    start = 0
                elif last[:start] != curr[:start]:
                    start = _shared(last, curr)
                for i in range(start, min(len(last), len(curr))):
                    start = i + 1  # quirk A: set before the comparison
                    if last[i] is not curr[i]:
                        break
                for i in range(len(last) - 1, start - 1, -1):
                    last[i]._closer(tick)  # quirk B: closed even if already closed
                mem.open_nodes = curr
            return state
        finally:
            if _refs(tick) == 3:  # only the slot, this name and the call's argument hold it:
                # no cycle blackboard -> memory -> Tick -> blackboard, no world kept alive
                tick.blackboard = tick.target = None
            else:  # a node kept it (or this agent's tick runs around this one): as it was
                mem.tick = None

    def close(self, target: Any = None, blackboard: Blackboard | None = None) -> None:
        """Close every node still open for this agent, deepest first (e.g. at an episode's end).

        Learning nodes use this to update on their interrupted choices.
        """
        if blackboard is None:
            raise TreeError("close needs the agent's blackboard")
        mem = self.memory(blackboard)
        tick = Tick(self, blackboard, target, mem, self.tracer)
        flags = mem.flags
        for n in reversed(mem.open_nodes):
            if flags[n._idx]:
                n._closer(tick)
        mem.open_nodes = []

    # ---- writing ------------------------------------------------------------------------
    def dump(self) -> dict:
        """This tree as editor 0.3.0 JSON (a project when it uses subtrees)."""
        from b3py.core.dump import dump_tree
        return dump_tree(self)

    def __deepcopy__(self, memo: dict) -> BehaviorTree:
        """``copy.deepcopy(tree)``: a tree of its own (its own nodes, with what they hold: a
        learning node's Q-table, counts and generator, as they are now), untraced. Drivers
        and other code made for the original's nodes are made again for the copy's (a copied
        driver would tick the original's nodes)."""
        import copy
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        for k, v in self.__dict__.items():
            if k != "tracer":
                new.__dict__[k] = copy.deepcopy(v, memo)
        new.tracer = None  # (_wire drops the closers a traced original gave its nodes)
        for n in new._nodes:
            after = getattr(n, "_after_copy", None)
            if after is not None:
                after()
        new._wire()
        return new

    def __repr__(self) -> str:
        mode = f", compat={self.compat!r}" if self.compat else ""
        return f"<BehaviorTree {self.title!r} nodes={len(self._nodes)}{mode}>"


__all__ = ["BehaviorTree", "monotonic_ms"]
