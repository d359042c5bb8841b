"""The batch executors: one function per node that runs the node for an index array of agents
and returns their statuses (an ``int8`` array, ``b3py.SUCCESS``... values, in the agents' order).

Each function does what the scalar driver (``b3py.core.node``) does for every one of its agents,
with the agents' state in arrays of the ``BatchTree``: open flags (kept for the nodes whose open
or close does something: hooks, memory; every node with ``all_flags=True``), a Mem composite's
running child, counters and start times. Agents that reach a node in one tick are run together;
each agent sees exactly the calls and values the scalar tick gives it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from b3py.core.actions import Error, Failer, Runner, Succeeder, Wait
from b3py.core.composites import MemPriority, MemSequence, Parallel, Priority, Sequence
from b3py.core.decorators import (
    Inverter,
    Limiter,
    MaxTime,
    Repeater,
    RepeatUntilFailure,
    RepeatUntilSuccess,
)
from b3py.core.node import BaseNode, Composite, Decorator, SubTree, _overrides
from b3py.core.status import ERROR, FAILURE, RUNNING, SUCCESS

if TYPE_CHECKING:
    from b3py.batch.tree import BatchTree

Run = Callable[[np.ndarray], np.ndarray]
S, F, R, E = int(SUCCESS), int(FAILURE), int(RUNNING), int(ERROR)
I8 = np.int8

#: built-ins whose open does something the batch must keep (a start time, a counter reset, the
#: running child); the other built-ins' open flags are never read
_STATEFUL = (Wait, MaxTime, Repeater, RepeatUntilFailure, RepeatUntilSuccess, MemSequence,
             MemPriority)
#: built-ins that may finish while a descendant they ran this tick is still RUNNING (the scalar
#: driver's close_above then closes it)
_LEAVE_OPEN = (Parallel, MaxTime)
_LOOPS = (Repeater, RepeatUntilFailure, RepeatUntilSuccess)  # charged to the tick budget
_CONSTANT = {Succeeder: S, Failer: F, Runner: R, Error: E}
_HOOKS = ("enter", "open", "close", "exit")
#: the classes b3py.batch runs with array code (exactly these: a subclass may change anything)
_BUILTINS = frozenset({Succeeder, Failer, Runner, Error, Wait, Sequence, Priority, MemSequence,
                       MemPriority, Parallel, Inverter, Limiter, MaxTime, Repeater,
                       RepeatUntilFailure, RepeatUntilSuccess, SubTree})


def status(mask: Any, yes: int = S, no: int = F) -> np.ndarray:
    """``yes`` where ``mask`` is true, else ``no``, as an int8 status array: what a condition's
    ``tick_batch`` returns (arithmetic, not ``np.where``: ~100× faster on 10^5 random flags)."""
    m = np.asarray(mask, dtype=bool).view(I8)
    if yes == S and no == F:
        return F - m
    return (no + (yes - no) * m).astype(I8)


def _hooks(node: BaseNode, bt: BatchTree | None = None) -> dict[str, Any]:
    """The hooks of a user's leaf: its ``<hook>_batch`` method, else ("agent", its scalar hook)
    when the class overrides it (called agent by agent), else nothing. (A built-in's hook is
    ("array", a function of the agents' index array).) A learning action's hooks run with the
    agent's own Q-table and generator (``bt``'s ``learning="per-agent"``); a learning node of
    a ``learning="vectorised"`` batch has its close on its arrays."""
    out: dict[str, Any] = {}
    arrays = bt.learners.get(node._idx) if bt is not None else None
    if arrays is not None:  # (a vectorised batch's learning node: its close on its arrays)
        return {"close": ("array", arrays.close)}
    for h in _HOOKS:
        batched = getattr(node, h + "_batch", None)
        if batched is not None:
            out[h] = batched
        elif _overrides(node, h):
            fn = getattr(node, h)
            out[h] = ("agent", fn if bt is None else bt._as_agent(node, fn))
    return out


def _builtin_class(t: type) -> bool:
    return t in _BUILTINS


def _tracked(node: BaseNode) -> bool:
    """Does the batch keep the node's open flag even without ``all_flags``? (Its open or close
    does something.)"""
    if _builtin_class(type(node)):
        return isinstance(node, _STATEFUL)
    hooks = _hooks(node)
    return "open" in hooks or "close" in hooks


def unbatchable(node: BaseNode) -> str | None:
    """Why ``node`` cannot run in a batch, or None."""
    t = type(node)
    if hasattr(t, "_init_learning"):
        return None  # (batched with learning="per-agent": BatchTree says why not otherwise)
    if not _builtin_class(t) and (isinstance(node, (Composite, Decorator, SubTree)) or
                                  node.children or node.child is not None):
        return (f"a {t.__name__}, a composite or decorator of the user's own: b3py.batch runs "
                "the built-in composites and decorators, and any leaf")
    return None


def build(bt: BatchTree, node: BaseNode) -> Run:
    """The executor of ``node`` and its subtree (children first)."""
    t = type(node)
    kids = [build(bt, c) for c in node.children]
    if node.child is not None:
        kids = [build(bt, node.child)]
    if hasattr(t, "_init_learning") and bt._vectorised:
        from b3py.batch import learning
        from b3py.batch.seeds import agent_generators
        if bt._shared:
            from b3py.batch.shared import SharedLearner
            lr = bt.learners[node._idx] = SharedLearner(bt, node)
        else:
            lr = bt.learners[node._idx] = learning.ArrayLearner(
                bt, node, agent_generators(node, bt.agents, bt._seed))
        body = (learning.composite(bt, node, lr, kids) if isinstance(node, Composite)
                else learning.action(bt, node, lr))
        # its close does nothing for the agents whose tick of it just finished (that tick
        # ended their choice), so the driver has no close to call; an agent that leaves it
        # open and does not come back is closed by the tree's closer (``BatchTree._flags_row``,
        # through ``_hooks``)
        hooks = {}
        tracked = True
    elif hasattr(t, "_init_learning") and isinstance(node, Composite):
        body = _learning_composite(bt, node, kids)
        hooks = _hooks(node, bt)
        tracked = bt.all_flags or _tracked(node)
    elif _builtin_class(t):
        body = _builtin(bt, node, kids)
        hooks: dict[str, Any] = {}
        tracked = bt.all_flags or _tracked(node)
        if isinstance(node, _STATEFUL):
            hooks["open"] = ("array", _opener(bt, node))
    else:
        body = _leaf(bt, node)
        hooks = _hooks(node, bt)
        tracked = bt.all_flags or _tracked(node)
    return _driver(bt, node, body, hooks, tracked, isinstance(node, _LEAVE_OPEN))


def _call(bt: BatchTree, node: BaseNode, hook: Any, agents: np.ndarray) -> None:
    if type(hook) is tuple:
        how, fn = hook
        if how == "array":  # a built-in's, on its arrays
            fn(agents)
            return
        for a in agents.tolist():  # a scalar hook, agent by agent
            fn(bt._agent_tick(a))
    else:
        hook(bt._tick_for(agents))


def _driver(bt: BatchTree, node: BaseNode, body: Run, hooks: dict, tracked: bool,
            leaves_open: bool) -> Run:
    """The scalar driver's bookkeeping around ``body``: enter; open the agents not open; the
    body; close (after the descendants this tick left open, ``close_above``) the agents whose
    status is not RUNNING; exit."""
    idx = node._idx
    enter, open_, close, exit_ = (hooks.get(h) for h in _HOOKS)
    if not (tracked or enter or exit_ or leaves_open or open_ or close):
        return body
    flags = bt._flags_row(idx) if tracked else None
    stamp = bt._stamp_row(idx) if tracked else None
    first = idx + 1
    last = idx + bt._size[idx]

    def run(agents: np.ndarray) -> np.ndarray:
        if enter is not None:
            _call(bt, node, enter, agents)
        if flags is not None:
            stamp[agents] = bt._tick_no
            fresh = np.compress(flags.take(agents) == 0, agents)
            if len(fresh):
                flags[fresh] = 1
                bt._open.add(idx)
                if open_ is not None:
                    _call(bt, node, open_, fresh)
        s = body(agents)
        if flags is not None or leaves_open:
            done = s != R
            if np.count_nonzero(done):
                gone = np.compress(done, agents)
                if leaves_open:
                    bt._close_above(first, last, gone)
                if flags is not None:
                    flags[gone] = 0
                    if close is not None:
                        _call(bt, node, close, gone)
        if exit_ is not None:
            _call(bt, node, exit_, agents)
        return s

    return run


def _opener(bt: BatchTree, node: BaseNode) -> Callable[[np.ndarray], None]:
    """The open hook of a stateful built-in, on its arrays."""
    if isinstance(node, (Wait, MaxTime)):
        start = bt._array(node, "startTime", np.float64)

        def open_time(agents: np.ndarray) -> None:
            start[agents] = bt._now
        return open_time
    if isinstance(node, (MemSequence, MemPriority)):  # a fresh activation starts at child 0
        running = bt._running_row(node._idx)

        def open_mem(agents: np.ndarray) -> None:
            running[agents] = 0
        return open_mem
    count = bt._array(node, "i", np.int64)

    def open_count(agents: np.ndarray) -> None:
        count[agents] = 0
    return open_count


def _leaf(bt: BatchTree, node: BaseNode) -> Run:
    """A user's leaf: its ``tick_batch`` for all its agents at once, else its ``tick`` agent by
    agent."""
    batched = getattr(node, "tick_batch", None)
    if batched is not None:
        def run_batch(agents: np.ndarray) -> np.ndarray:
            s = batched(bt._tick_for(agents))
            out = np.asarray(s, dtype=I8)
            if out.shape != agents.shape:
                raise bt._bad_statuses(node, s, agents)
            return out
        return run_batch
    fn = bt._as_agent(node, node.tick)

    def run_each(agents: np.ndarray) -> np.ndarray:
        tick_of = bt._agent_tick
        return np.fromiter((fn(tick_of(a)) for a in agents.tolist()), dtype=I8,
                           count=len(agents))
    return run_each


def _learning_composite(bt: BatchTree, node: BaseNode, kids: list[Run]) -> Run:
    """A learning composite (``learning="per-agent"``): each agent without a running choice
    decides on its own table (``_begin``), the agents of each choice run that child together,
    then each credits its reward and updates (``_after_tick``), agent by agent: what the node's
    own ``tick`` does for one agent, through the same hooks."""
    nid = node.id

    def begin(t: Any) -> int:
        mem = t._mem.node(nid)
        a = mem.get("choice")
        return node._begin(t, mem) if a is None else a  # type: ignore[attr-defined]

    def after(t: Any, status: int) -> None:
        node._after_tick(t, t._mem.node(nid), status)  # type: ignore[attr-defined]
    begin_as, after_as = bt._as_agent(node, begin), bt._as_agent(node, after)
    if not kids:
        return lambda agents: np.full(len(agents), E, I8)

    def run(agents: np.ndarray) -> np.ndarray:
        ticks = [bt._agent_tick(a) for a in agents.tolist()]
        choice = np.fromiter((begin_as(t) for t in ticks), np.int64, len(ticks))
        out = np.empty(len(agents), I8)
        for k in np.unique(choice).tolist():
            m = choice == k
            out[m] = kids[k](agents[m])
        for t, s in zip(ticks, out.tolist()):
            after_as(t, s)
        return out
    return run


def _builtin(bt: BatchTree, node: BaseNode, kids: list[Run]) -> Run:
    t = type(node)
    if t in _CONSTANT:
        value = _CONSTANT[t]
        return lambda agents: np.full(len(agents), value, I8)
    if t in (Sequence, Priority):
        return _chain(bt, kids, S if t is Sequence else F)
    if t in (MemSequence, MemPriority):
        return _mem_chain(bt, node, kids, S if t is MemSequence else F)
    if t is Parallel:
        return _parallel(node, kids)
    if t is Wait:
        return _wait(bt, node)
    if t is SubTree or isinstance(node, (Inverter, Limiter, MaxTime, Repeater,
                                         RepeatUntilFailure, RepeatUntilSuccess, SubTree)):
        if not kids:  # a decorator without a child
            return lambda agents: np.full(len(agents), E, I8)
        child = kids[0]
        if t is SubTree:
            return child
        if t is Inverter:
            return _inverter(child)
        if t is Limiter:
            return _limiter(bt, node, child)
        if t is MaxTime:
            return _max_time(bt, node, child)
        if t is Repeater:
            return _repeat(bt, node, child, None)
        return _repeat(bt, node, child, S if t is RepeatUntilFailure else F)
    raise AssertionError(t)  # (unbatchable() lets no other class through)


def _chain(bt: BatchTree, kids: list[Run], go_on: int) -> Run:
    """Sequence (go on after SUCCESS) and Priority (after FAILURE). (Index arrays, not boolean
    masks: ``nonzero`` and a take cost a third of a masked index on 10^5 agents; when the
    node runs for every agent, the positions of its agents are their indices: no take.)"""
    if not kids:
        return lambda agents: np.full(len(agents), go_on, I8)
    head, rest = kids[0], kids[1:]
    everyone = bt._all

    def run(agents: np.ndarray) -> np.ndarray:
        s = head(agents)
        if not rest:
            return s
        going = s == go_on
        k = 0  # the children after ``head`` run so far with every agent going on
        # (while every agent goes on, the next child's statuses are the agents' statuses)
        while k < len(rest) and np.count_nonzero(going) == len(going):
            s = rest[k](agents)
            going = s == go_on
            k += 1
        rest_ = rest[k:]
        pos = going.nonzero()[0]  # positions (in ``agents``) of the agents still going
        if not len(pos) or not rest_:
            return s
        out = s.copy()
        whole = agents is everyone
        for child in rest_:
            s = child(pos if whole else agents.take(pos))
            out[pos] = s
            going = s == go_on
            if np.count_nonzero(going) != len(going):
                pos = pos.take(going.nonzero()[0])
                if not len(pos):
                    break
        return out
    return run


def _mem_chain(bt: BatchTree, node: BaseNode, kids: list[Run], go_on: int) -> Run:
    """MemSequence and MemPriority: each agent resumes from its running child (0 when the node
    opens, ``_opener``)."""
    running = bt._running_row(node._idx)

    def run(agents: np.ndarray) -> np.ndarray:
        out = np.full(len(agents), go_on, I8)
        start = running[agents]
        alive = np.ones(len(agents), bool)
        for k, child in enumerate(kids):
            sel = (alive & (start <= k)).nonzero()[0]
            if not len(sel):
                if not np.count_nonzero(alive):
                    break
                continue
            s = child(agents[sel])
            stop = s != go_on
            if np.count_nonzero(stop):
                at = sel[stop]
                st = s[stop]
                out[at] = st
                alive[at] = False
                run_at = at[st == R]
                if len(run_at):
                    running[agents[run_at]] = k
        return out
    return run


def _parallel(node: Parallel, kids: list[Run]) -> Run:
    need = len(kids) if node.minSuccess < 0 else node.minSuccess
    min_failure = node.minFailure

    def run(agents: np.ndarray) -> np.ndarray:
        ns = np.zeros(len(agents), np.int32)
        nf = np.zeros(len(agents), np.int32)
        err = np.zeros(len(agents), bool)
        for child in kids:
            s = child(agents)
            ns += s == S
            nf += s == F
            err |= (s != S) & (s != F) & (s != R)
        return np.where(err, E, np.where(ns >= need, S, np.where(nf >= min_failure, F, R))
                        ).astype(I8)
    return run


def _wait(bt: BatchTree, node: Wait) -> Run:
    start = bt._array(node, "startTime", np.float64)
    ms = node.milliseconds

    def run(agents: np.ndarray) -> np.ndarray:
        return (R - 2 * (bt._now - start.take(agents) > ms)).astype(I8)
    return run


def _inverter(child: Run) -> Run:
    flip = np.array([0, F, S, R, E], I8)

    def run(agents: np.ndarray) -> np.ndarray:
        s = child(agents)
        return flip[s] if ((s > 0) & (s < 5)).all() else np.where(
            s == S, F, np.where(s == F, S, s)).astype(I8)
    return run


def _limiter(bt: BatchTree, node: Limiter, child: Run) -> Run:
    count = bt._array(node, "i", np.int64)
    most = node.maxLoop

    def run(agents: np.ndarray) -> np.ndarray:
        ok = count.take(agents) < most
        if np.count_nonzero(ok) == len(ok):
            s = child(agents)
            count[np.compress((s == S) | (s == F), agents)] += 1
            return s
        out = np.full(len(agents), F, I8)
        pos = ok.nonzero()[0]
        if len(pos):
            go = agents.take(pos)
            s = child(go)
            out[pos] = s
            count[np.compress((s == S) | (s == F), go)] += 1
        return out
    return run


def _max_time(bt: BatchTree, node: MaxTime, child: Run) -> Run:
    start = bt._array(node, "startTime", np.float64)
    most = node.maxTime

    def run(agents: np.ndarray) -> np.ndarray:
        now = bt._now
        s = child(agents)
        late = now - start.take(agents) > most
        if np.count_nonzero(late):
            s = s.copy()
            s[late] = F
        return s
    return run


def _repeat(bt: BatchTree, node: BaseNode, child: Run, again: int | None) -> Run:
    """Repeater (``again`` None: SUCCESS and FAILURE repeat), RepeatUntilFailure (SUCCESS
    repeats), RepeatUntilSuccess (FAILURE repeats): each agent's loop as the scalar one, its
    count in an array, each iteration charged to the agent's tick budget."""
    count = bt._array(node, "i", np.int64)
    most = node.maxLoop  # type: ignore[attr-defined]
    cost = node._cost  # type: ignore[attr-defined]
    idx = node._idx
    first = S if again is None else E  # the status when the loop does not run at all

    def run(agents: np.ndarray) -> np.ndarray:
        out = np.full(len(agents), first, I8)
        n = count[agents]
        pos = np.arange(len(agents)) if most < 0 else (n < most).nonzero()[0]
        budget = bt._budget
        while len(pos):
            s = child(agents[pos])
            out[pos] = s
            rep = ((s == S) | (s == F)) if again is None else (s == again)
            pos = pos[rep]
            if not len(pos):
                break
            n[pos] += 1
            who = agents[pos]
            b = budget[who] - cost
            budget[who] = b
            spent = b <= 0
            if np.count_nonzero(spent):
                at = pos[spent]
                out[at] = E
                bt._exhaust(agents[at], idx)
                pos = pos[~spent]
            if most >= 0:
                pos = pos[n[pos] < most]
        count[agents] = n
        return out
    return run
