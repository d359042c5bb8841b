"""BatchTree: one loaded tree ticked for N agents in one call, each agent exactly as
``BehaviorTree.tick`` would tick it with its own blackboard."""

from __future__ import annotations

from collections.abc import Sequence as Seq
from typing import Any

import numpy as np

from b3py.base.errors import TreeError
from b3py.batch import heap as _heap
from b3py.batch import nodes as _nodes
from b3py.batch.seeds import agent_generators
from b3py.core.blackboard import Blackboard
from b3py.core.node import BaseNode
from b3py.core.status import ERROR
from b3py.core.tick import Tick
from b3py.core.tree import BehaviorTree
from b3py.learning.draws import Draws


class BatchTick:
    """What a leaf's ``tick_batch(tick)`` (and its ``open_batch``... hooks) receives.

    ``tick.agents``: the index array (ascending) of the agents that reach the leaf in this
    tick; the leaf returns one status per entry. ``tick.target``: the object given to
    ``BatchTree.tick``. ``tick.tree``: the BatchTree (``tick.tree.agents`` is N).
    ``tick.now``: the tree clock, read once a tick. ``tick.memory(node)``: the node's own
    dict, shared by all agents (keep length-N arrays in it, indexed by ``tick.agents``).
    """

    __slots__ = ("tree", "target", "agents", "now")

    def __init__(self, tree: BatchTree) -> None:
        self.tree = tree
        self.target: Any = None
        self.agents: np.ndarray = np.arange(0)
        self.now: float = 0.0

    def memory(self, node: BaseNode) -> dict[str, Any]:
        return self.tree._memory.setdefault(node._idx, {})


class AgentTick(Tick):
    """The tick a leaf without ``tick_batch`` gets, agent by agent: a plain ``Tick`` for that
    agent's own Blackboard (``tick.blackboard``, ``tick.memory(node)`` as in a scalar tick),
    with ``tick.agent`` its index and ``tick.target`` its target (see ``BatchTree.tick``)."""

    __slots__ = ("agent",)


def _looped_learners(tree: BehaviorTree) -> dict[int, str]:
    """Why each learning node under a looping decorator is refused (by index). A learning node
    decides and updates agent by agent inside the batch: exact while each agent visits it at
    most once a tick. Under a loop the batch runs each iteration for all agents, where a loop
    over the agents runs one agent's iterations first: the node's draws and updates would come
    in another order."""
    from b3py.core.decorators import Repeater, RepeatUntilFailure, RepeatUntilSuccess
    out: dict[int, str] = {}
    for p in tree.nodes():
        if not isinstance(p, (Repeater, RepeatUntilFailure, RepeatUntilSuccess)):
            continue
        todo = [p.child] if p.child is not None else []
        while todo:
            n = todo.pop()
            if hasattr(type(n), "_init_learning") and n._idx not in out:
                out[n._idx] = (f"a learning node under a looping decorator ({type(p).name} "
                               f"{p.display_title()!r}): the batch would run its iterations for "
                               "all agents together, where a loop over the agents runs one "
                               "agent's first; tick this tree agent by agent, BehaviorTree.tick")
            todo.extend(n.children or ((n.child,) if n.child is not None else ()))
    return out


def _shared_learner(node: Any, learning: str | None) -> str | None:
    if not hasattr(type(node), "_init_learning"):
        return None
    if learning in ("vectorised", "shared"):
        from b3py.batch import shared
        from b3py.batch.learning import refusal
        why = refusal(node)
        if why is None and learning == "shared":
            why = shared.refusal(node)
        if why is None and node.listeners:
            why = ("its listeners (node.listeners) are not called on arrays: a batch's are "
                   "f(learner, agents, values, choices) in bt.learners[node._idx].listeners")
        return why
    if learning is not None:
        return None
    what = "composite" if node.children else "action"
    return (f"a learning {what}: batch it with learning='per-agent' (each agent its own "
            "Q-table and generator, exactly as that many trees of one agent each); one Q-table "
            "shared by agents that learn is not batched: in a loop over the agents, agent 2's "
            "decision sees what agent 1's tick updated, including agent 1's interrupted "
            "choices, closed at the end of its tick, after the node has run for every agent in "
            "a batch; "
            "learning='vectorised' runs per-agent tables on arrays, learning='shared' one "
            "table for all agents where a node does not learn (frozen: a trained policy)")


def _own_learners(tree: BehaviorTree, agents: int, seed: Any) -> dict[int, list[dict]]:
    """Each agent's learning state, started from the tree's (its loaded Q-tables), with agent
    ``a``'s generators those of the tree loaded with ``seed=SeedSequence(seed, spawn_key=(a,))``."""
    import copy
    out: dict[int, list[dict]] = {}
    for n in tree.nodes():
        if not hasattr(type(n), "_init_learning"):
            continue
        out[n._idx] = [{"q": copy.deepcopy(n.q), "n": copy.deepcopy(n.n),
                        "decisions": n.decisions, "_draws": Draws(g)}
                       for g in agent_generators(n, agents, seed)]
    return out


class BatchTree:
    """``agents`` agents of one tree; ``tick()`` ticks them all and returns their statuses.

    Every built-in node runs on arrays; a user's leaf runs through its ``tick_batch(tick)``
    (all its agents at once) or, without one, its ``tick`` agent by agent. The agents' node
    state (open flags, running children, counters, start times) is in arrays here, not in
    blackboards. ``all_flags``: keep every node's open flag, as the scalar tick does (by
    default only the nodes whose open or close does something keep one).

    ``learning``: how learning nodes run, each agent on its own Q-tables and generators
    (agent a's seeded as a tree loaded with ``seed[a]`` when ``seed`` is a list, else with
    ``SeedSequence(seed, spawn_key=(a,))``): ``"per-agent"``, agent by agent through the
    node's own hooks (any sources); ``"vectorised"``, on arrays, with the sources read as
    arrays from the target (``b3py.batch.learning``). Or ``"shared"``: every agent on the
    node's own table and generator (the tree seeded with ``seed``, if given), as one tree
    ticked for each agent in turn, on arrays, for frozen nodes and the random baseline
    (``b3py.batch.shared``).

    ``heap_pad``: bytes of freed memory the C heap keeps for the next tick's arrays (glibc,
    process-wide, ``b3py.batch.heap``); None: ``heap.pad_for(agents)`` (from 8,192 agents on:
    at 10^5 agents it ends some 490 page faults a tick), 0: the allocator is left alone.
    """

    def __init__(self, tree: BehaviorTree, agents: int, *, all_flags: bool = False,
                 learning: str | None = None, seed: Any = None,
                 heap_pad: int | None = None) -> None:
        try:
            self._setup(tree, agents, all_flags, learning, seed, heap_pad)
        except MemoryError:
            raise TreeError(f"agents={agents:,}: not enough memory for the batch's per-agent "
                            "arrays; tick fewer agents a batch") from None

    def _setup(self, tree: BehaviorTree, agents: int, all_flags: bool, learning: str | None,
               seed: Any, heap_pad: int | None) -> None:
        if tree.compat is not None:
            raise TreeError("b3py.batch ticks trees in the default mode only: compat="
                            f"{tree.compat!r} is not batched (tick that tree agent by agent)")
        if not isinstance(agents, (int, np.integer)) or isinstance(agents, bool) or agents < 1:
            raise TreeError(f"agents must be a whole number ≥ 1, got {agents!r}")
        if learning not in (None, "per-agent", "vectorised", "shared"):
            raise TreeError(f"learning={learning!r}: expected 'per-agent', 'vectorised', "
                            "'shared' (or None)")
        if isinstance(seed, (list, tuple)):
            if learning == "shared":
                raise TreeError("learning='shared' takes one seed (the tree's: its nodes' "
                                "generators are every agent's), not a list")
            if len(seed) != agents:
                raise TreeError(f"seed has {len(seed)} entries for {agents} agents")
        problems = []
        looped = _looped_learners(tree)
        for n in tree.nodes():
            why = _nodes.unbatchable(n) or looped.get(n._idx) or _shared_learner(n, learning)
            if why:
                where = n._source_ptr
                problems.append(f"{where + ': ' if where else ''}{n!r}: {why}")
        if problems:
            raise TreeError("this tree cannot be ticked as a batch:\n  " + "\n  ".join(problems))
        if heap_pad is not None and (not isinstance(heap_pad, (int, np.integer)) or
                                     isinstance(heap_pad, bool) or heap_pad < 0):
            raise TreeError(f"heap_pad must be a number of bytes ≥ 0 (or None), got "
                            f"{heap_pad!r}")
        self.tree = tree
        self.agents = int(agents)
        self.all_flags = all_flags
        pad = _heap.pad_for(self.agents) if heap_pad is None else int(heap_pad)
        if pad:
            _heap.reserve(pad)
        n = self.agents
        nodes = list(tree.nodes())
        size = [1] * len(nodes)
        for node in reversed(nodes):
            for c in node.children or ((node.child,) if node.child is not None else ()):
                size[node._idx] += size[c._idx]
        self._size = size
        self._loops = any(isinstance(x, _nodes._LOOPS) for x in nodes)
        self._flags: dict[int, np.ndarray] = {}
        self._stamps: dict[int, np.ndarray] = {}
        self._running: dict[int, np.ndarray] = {}
        self._arrays: dict[tuple[int, str], np.ndarray] = {}
        self._memory: dict[int, dict] = {}
        self._closers: dict[int, Any] = {}
        self._open: set[int] = set()  # the nodes some agent may have open
        self._tick_no = 0
        self._now: float = 0.0
        self._budget = np.zeros(n, np.int64)
        self._spent = np.full(n, -1, np.int64)  # the loop that used up the agent's budget
        self._any_spent = False
        self._all = np.arange(n)
        self._target: Any = None
        self._per_agent: Seq | None = None
        self._boards: list[Blackboard | None] = [None] * n
        self._tick = BatchTick(self)
        #: per learning node (by index): each agent's own {"q", "n", "decisions", "rng"}
        self._learners: dict[int, list[dict]] = {}
        if learning == "per-agent":
            self._learners = _own_learners(tree, n, seed)
        #: per learning node (by index) of a vectorised batch: its ArrayLearner
        self.learners: dict[int, Any] = {}
        self._seed = seed
        self._vectorised = learning in ("vectorised", "shared")
        self._shared = learning == "shared"
        if self._shared and seed is not None:  # (one tree loaded with this seed)
            from b3py.learning.nodes import seed_tree
            seed_tree(tree, seed)
        self.exhausted = np.arange(0)
        """The agents whose last tick used up its budget (``tree.tick_budget``, per agent)."""
        self._run = (_nodes.build(self, tree.root) if tree.root is not None
                     else lambda agents: np.full(len(agents), int(ERROR), np.int8))

    def _as_agent(self, node: Any, fn: Any) -> Any:
        """``fn(agent_tick, ...)`` with the agent's own Q-table, counts and generator in
        ``node`` while it runs (a learning node of a ``learning="per-agent"`` batch), else
        ``fn``."""
        own = self._learners.get(node._idx)
        if own is None:
            return fn

        def call(t: Any, *args: Any) -> Any:
            st = own[t.agent]
            # (the tree's own, put back; the agent's draws read ahead of its generator until
            # ``learner`` gives the generator out)
            base = node.q, node.n, node._draws, node.decisions
            node.q, node.n, node._draws, node.decisions = st["q"], st["n"], st["_draws"], \
                st["decisions"]
            try:
                return fn(t, *args)
            finally:
                st["decisions"] = node.decisions
                node.q, node.n, node._draws, node.decisions = base
        return call

    def learner(self, node_id: str, agent: int) -> dict:
        """One agent's own learning state of a learning node (``learning="per-agent"``):
        ``{"q", "n", "decisions", "rng"}``, its Q-values by state, visit counts, decisions
        made and generator (a vectorised batch's: made from its arrays, rows in the order the
        agent made them, the generator advanced to where the agent's draws left it)."""
        node = self.tree.find(node_id)
        arrays = self.learners.get(node._idx)
        if arrays is not None:
            return arrays.table(agent)
        own = self._learners.get(node._idx)
        if own is None:
            raise TreeError(f"{node!r} is not a learning node of a per-agent or vectorised "
                            "batch")
        st = own[agent]
        return {"q": st["q"], "n": st["n"], "decisions": st["decisions"],
                "rng": st["_draws"].generator()}

    # ---- state the executors keep ---------------------------------------------------------
    def _flags_row(self, idx: int) -> np.ndarray:
        row = self._flags.get(idx)
        if row is None:
            row = self._flags[idx] = np.zeros(self.agents, np.uint8)
            self._stamps[idx] = np.zeros(self.agents, np.int64)
            node = self.tree._nodes[idx]
            hooks = _nodes._hooks(node, self) if not _nodes._builtin_class(type(node)) else {}
            close = hooks.get("close")

            def closer(agents: np.ndarray) -> None:
                row[agents] = 0
                if close is not None:
                    _nodes._call(self, node, close, agents)
            self._closers[idx] = closer
        return row

    def _stamp_row(self, idx: int) -> np.ndarray:
        self._flags_row(idx)
        return self._stamps[idx]

    def _running_row(self, idx: int) -> np.ndarray:
        row = self._running.get(idx)
        if row is None:
            row = self._running[idx] = np.zeros(self.agents, np.int64)
        return row

    def _array(self, node: BaseNode, key: str, dtype: Any) -> np.ndarray:
        a = self._arrays.get((node._idx, key))
        if a is None:
            a = self._arrays[node._idx, key] = np.zeros(self.agents, dtype)
        return a

    def _tick_for(self, agents: np.ndarray) -> BatchTick:
        t = self._tick
        t.agents = agents
        return t

    def _agent_tick(self, a: int) -> AgentTick:
        bb = self._boards[a]
        if bb is None:
            bb = self._boards[a] = Blackboard()
        target = self._target if self._per_agent is None else self._per_agent[a]
        t = AgentTick(self.tree, bb, target, self.tree.memory(bb))
        t.agent = a
        return t

    def _exhaust(self, agents: np.ndarray, idx: int) -> None:
        spent = self._spent
        first = agents[spent[agents] < 0]
        spent[first] = idx
        self._any_spent = True

    def _close_above(self, first: int, last: int, agents: np.ndarray) -> None:
        """The scalar driver's close_above for ``agents``: the descendants (nodes ``first`` to
        ``last``) they ran in this tick and left open are closed, deepest first."""
        inside = [d for d in self._open if first <= d < last]
        if not inside:
            return
        now = self._tick_no
        for d in sorted(inside, reverse=True):
            m = (self._flags[d][agents] != 0) & (self._stamps[d][agents] == now)
            if np.count_nonzero(m):
                self._closers[d](agents[m])

    def _bad_statuses(self, node: BaseNode, s: Any, agents: np.ndarray) -> TreeError:
        shape = getattr(s, "shape", None)
        got = f"shape {shape}" if shape is not None else type(s).__name__
        return TreeError(f"{node!r}.tick_batch returned {got}: expected one status for each of "
                         f"the {len(agents)} agents in tick.agents")

    # ---- the public API ---------------------------------------------------------------------
    def tick(self, target: Any = None, per_agent: Seq | None = None) -> np.ndarray:
        """Tick every agent once; return their statuses (``int8``, ``b3py.SUCCESS``...).

        ``target`` is ``tick.target`` for every ``tick_batch``; a leaf ticked agent by agent
        gets ``per_agent[i]`` as its target when ``per_agent`` (one object per agent) is given,
        else ``target``.
        """
        if per_agent is not None and len(per_agent) != self.agents:
            raise TreeError(f"per_agent has {len(per_agent)} entries for {self.agents} agents")
        self._tick_no += 1
        self._now = self._tick.now = self.tree.clock()
        self._target = self._tick.target = target
        self._per_agent = per_agent
        if self._any_spent:
            self._spent.fill(-1)
            self._any_spent = False
        if self._loops:
            self._budget.fill(self.tree.tick_budget)
        status = self._run(self._all)
        if self._any_spent:
            self.exhausted = (self._spent >= 0).nonzero()[0]
            status[self.exhausted] = int(ERROR)
        elif len(self.exhausted):
            self.exhausted = np.arange(0)
        if self._open:  # what the agents left open last tick and did not reach: closed
            now = self._tick_no
            for d in sorted(self._open, reverse=True):
                row = self._flags[d]
                gone = ((row != 0) & (self._stamps[d] != now)).nonzero()[0]
                if len(gone):
                    self._closers[d](gone)
                if not np.count_nonzero(row):
                    self._open.discard(d)
        return status

    def close(self, target: Any = None, per_agent: Seq | None = None) -> None:
        """Close every node still open for every agent, deepest first (an episode's end)."""
        self._target = self._tick.target = target
        self._per_agent = per_agent
        for d in sorted(self._open, reverse=True):
            gone = self._flags[d].nonzero()[0]
            if len(gone):
                self._closers[d](gone)
        self._open.clear()

    def is_open(self, node: str | BaseNode) -> np.ndarray:
        """For each agent, is the node open? (Kept for the nodes whose open or close does
        something; ``all_flags=True`` keeps every node's.)"""
        n = self._node(node)
        row = self._flags.get(n._idx)
        if row is None:
            if self.all_flags or _nodes._tracked(n):
                return np.zeros(self.agents, bool)
            raise TreeError(f"{n!r}: its open flag is not kept (its open and close do nothing); "
                            "BatchTree(..., all_flags=True) keeps every node's")
        return row != 0

    def running_child(self, node: str | BaseNode) -> np.ndarray:
        """For each agent, the running child of a Mem composite (-1 where it is not open)."""
        n = self._node(node)
        if n._idx not in self._running:
            raise TreeError(f"{n!r} is not a MemSequence or MemPriority")
        return np.where(self.is_open(n), self._running[n._idx], -1)

    def exhausted_node(self, agent: int) -> BaseNode | None:
        """The loop that used up the agent's tick budget in the last tick (the first to find
        it spent, as the scalar tick's message names it), or None."""
        i = int(self._spent[agent])
        return self.tree._nodes[i] if i >= 0 else None

    def blackboard(self, agent: int) -> Blackboard:
        """The Blackboard of one agent: what its leaves ticked agent by agent keep."""
        bb = self._boards[agent]
        if bb is None:
            bb = self._boards[agent] = Blackboard()
        return bb

    def _node(self, node: str | BaseNode) -> BaseNode:
        if isinstance(node, BaseNode):
            if node._tree is not self.tree:
                raise TreeError(f"{node!r} is not a node of this tree")
            return node
        return self.tree.find(node)

    def __len__(self) -> int:
        return self.agents

    def __repr__(self) -> str:
        return f"<BatchTree {self.tree.title!r} nodes={len(self.tree)} agents={self.agents}>"
