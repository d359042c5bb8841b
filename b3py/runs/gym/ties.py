"""Breaking a frozen tree's ties every way: what its exact score is the expectation over.

A frozen learning node breaks a tie between equal Q-values at random; the exact score of a
greedy tree is the expectation over every way its ties can be broken, each weighted by its
chance. ``every_tie_break`` runs something once per way (an odometer over the ties met);
``merged_episode`` searches a deterministic environment's episode tick by tick, merging the
ways that meet again (docs/gym.md, "Ties").
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import contextmanager
from typing import Any

from b3py.core.blackboard import Blackboard
from b3py.runs.gym.world import GymWorld

#: ticks in a row without an environment step before a frozen tree being scored counts as stuck
#: there (greedy and learning nothing, it loops for ever; only tie-breaking draws could get it
#: out, at 2^-100 odds or less)
FROZEN_IDLE = 100


class _TooManyWays(Exception):
    pass


class _TieScript:
    """The tie-breaks of one run of frozen learning nodes: the i-th tie takes choice
    ``script[i]`` (the first past the script's end); ``seen`` records each tie's size.
    ``cap``: the run stops (``_TooManyWays``) as soon as its ties make more ways than that."""

    __slots__ = ("script", "seen", "cap", "ways")

    def __init__(self) -> None:
        self.script: list[int] = []
        self.seen: list[int] = []
        self.cap: int | None = None
        self.ways = 1

    def pick(self, node: Any, k: int) -> int:
        i = len(self.seen)
        self.seen.append(k)
        if self.cap is not None:
            self.ways += k - 1  # (each other choice at each tie is another way at least)
            if self.ways > self.cap:
                raise _TooManyWays
        return self.script[i] if i < len(self.script) else 0


class _TieCount:
    """Ties broken as usual (the node's generator), and counted."""

    __slots__ = ("n",)

    def __init__(self) -> None:
        self.n = 0

    def pick(self, node: Any, k: int) -> int:
        self.n += 1
        return node._draws.integers(k)  # (node.rng's draw, read ahead)


#: the most runs ``every_tie_break`` makes of one state probed, and of one episode from a start
#: state (an episode's ties multiply: a partly trained tree breaks thousands of ways)
TIE_RUNS = 512
TIE_EPISODES = 32


@contextmanager
def _ties_broken_by(nodes: list, breaker: Any):
    """The nodes' ties broken by ``breaker.pick`` meanwhile (whatever broke them before, after:
    a search may run inside another's run)."""
    before = [n._ties for n in nodes]
    for n in nodes:
        n._ties = breaker
    try:
        yield
    finally:
        for n, b in zip(nodes, before):
            n._ties = b


def every_tie_break(nodes: list, run: Callable[[], Any], limit: int | None = TIE_RUNS
                    ) -> list[tuple[float, Any]] | None:
    """``run()`` once for every way the frozen ``nodes`` can break the ties they meet (each
    tie uniform among its choices, as the generator would break it), with that way's
    probability: [(probability, result)], the probabilities summing to 1. None when that
    takes more than ``limit`` runs (known after the first run where its ties alone make more
    ways: each other choice at each of them starts another). ``run`` must start from the same
    state each time (the world and a fresh agent): the ties met then depend only on the
    choices before them."""
    rec = _TieScript()
    out: list[tuple[float, Any]] = []
    script: list[int] = []
    rec.cap = limit  # (the first run stops at the tie past the limit: no need to end it)
    while True:
        rec.script, rec.seen = script, []
        try:
            with _ties_broken_by(nodes, rec):
                v = run()
        except _TooManyWays:
            return None
        rec.cap = None
        seen = rec.seen
        p = 1.0
        for k in seen:
            p /= k
        out.append((p, v))
        nxt = [script[i] if i < len(script) else 0 for i in range(len(seen))]
        if limit is not None and \
                len(out) + sum(k - 1 - c for k, c in zip(seen, nxt)) > limit:
            return None  # (each choice not yet taken at each tie of this run: one more way)
        while nxt and nxt[-1] + 1 >= seen[len(nxt) - 1]:  # (an odometer over the ties)
            nxt.pop()
        if not nxt:
            return out
        if limit is not None and len(out) >= limit:
            return None
        nxt[-1] += 1
        script = nxt


#: the most tick-start states ``merged_episode`` visits for one start state
TIE_STATES = 20_000
#: and for all the starts of one exact score (a tree that has learnt little wanders: without
#: it an undertrained Taxi tree's score searched 20,000 states for each of 100 starts, minutes)
SCORE_STATES = 50_000


class _TooMany(Exception):
    pass


def _freeze(v: Any) -> Any:
    """A hashable stand-in for an agent's memory value (TypeError where there is none)."""
    t = type(v)
    if t in (int, float, str, bool) or v is None:
        return v
    if t is tuple or t is list:
        return (t is list, *map(_freeze, v))
    if t is dict:
        return ("d", *sorted((k, _freeze(x)) for k, x in v.items()))
    if t in (bytes, bytearray):
        return bytes(v)
    idx = getattr(v, "_idx", None)  # a node (the open-node stack holds them)
    if isinstance(idx, int) and getattr(v, "_tree", None) is not None:
        return ("node", idx)
    raise TypeError(t.__name__)


_ATOMS = frozenset((int, float, str, bool, type(None), bytes, complex, frozenset))


def _copied(v: Any, memo: dict) -> Any:
    """``copy.deepcopy(v, memo)`` for an agent's memory, its common values (dicts, lists and
    tuples of plain values) copied here, five times faster; ``memo`` maps the ids of what is
    shared (the tree's nodes) and of what was copied already (a list met twice is one copy)."""
    t = type(v)
    if t in _ATOMS:
        return v
    got = memo.get(id(v))
    if got is not None:
        return got
    if t is dict:
        out: Any = {}
        memo[id(v)] = out
        for k, x in v.items():
            out[k] = x if type(x) in _ATOMS else _copied(x, memo)
        return out
    if t is list:
        out = []
        memo[id(v)] = out
        out.extend(x if type(x) in _ATOMS else _copied(x, memo) for x in v)
        return out
    if t is tuple:
        for x in v:
            if type(x) not in _ATOMS:
                break
        else:
            return v  # (a tuple of plain values, as deepcopy gives it)
        items = [x if type(x) in _ATOMS else _copied(x, memo) for x in v]
        return v if all(a is b for a, b in zip(items, v)) else tuple(items)
    import copy
    return copy.deepcopy(v, memo)


def _copy_board(bb: Blackboard, keep: dict) -> Blackboard:
    """An agent's blackboard copied, its nodes and the tree's own tables shared (``keep``)."""
    out = Blackboard()
    out._base = _copied(bb._base, dict(keep))
    for tid, m in bb._trees.items():
        out._trees[tid] = m.snapshot(lambda v: _copied(v, dict(keep)))
    return out


#: a learning node's memory of its last choice, dead once the choice ended (the next decision
#: sets it again): left out of the state, so that ways which met again are merged
_DEAD = frozenset(("R", "k", "s", "sk"))


def _board_key(bb: Blackboard, learners: frozenset) -> Any:
    def node_mem(nid: str, m: dict) -> Any:
        if nid in learners and m.get("choice", 0) is None:
            m = {k: v for k, v in m.items() if k not in _DEAD}
        return _freeze(m)
    return (_freeze(bb._base), *((tid, _freeze(m.values),
                                  tuple(sorted((nid, node_mem(nid, nm))
                                               for nid, nm in m.nodes.items())),
                                  bytes(m.flags), tuple(n._idx for n in m.open_nodes))
                                 for tid, m in sorted(bb._trees.items())))


_WORLD_KEY = ("observation", "steps", "terminated", "truncated")


def merged_episode(tree: Any, world: GymWorld, model: Any, nodes: list, start: int,
                   budget: int = TIE_STATES, step_check: Any = None, spent: list | None = None
                   ) -> float | None:
    """The frozen tree's expected return from ``start`` in a deterministic environment, every
    tie broken every way, each weighted by its chance: ``every_tie_break`` made tick by tick,
    the ways that reach the same state (the environment's, the agent's memory, the step count)
    merged, so that two shortest ways round a block cost two ticks, not two episodes. None when
    that visits more than ``budget`` states. ``step_check(s, t, a)``: called for each action
    ``a`` the tree takes in state ``s`` at step ``t`` (``a`` None: it is stuck there), and may
    raise to end the search. ``spent``: a one-item list the states visited are added to."""
    keep = {id(n): n for n in tree.nodes()}
    learners = frozenset(n.id for n in nodes)
    memo: dict = {}
    visited = [0]

    def world_state() -> tuple:
        d = dict(world.__dict__)
        return d, dict(world._chan), world._box[0]

    def restore(ws: tuple) -> None:
        d, chan, box = ws
        for k, v in d.items():
            if k not in ("_chan", "_box"):
                world.__dict__[k] = v
        for k in [k for k in world.__dict__ if k not in d]:  # a reward channel made since:
            del world.__dict__[k]  # made again on its first read, as it was then
        world._chan.clear()  # (in place: a reward_<name> reader holds these very objects)
        world._chan.update(chan)
        world._box[0] = box

    def key_of(bb: Blackboard, ws: tuple, ms: tuple, idle: int) -> Any:
        try:
            key: Any = (ms, idle, tuple(ws[0].get(k) for k in _WORLD_KEY),
                        _freeze(ws[1]), ws[2], _board_key(bb, learners))
            hash(key)
        except TypeError:
            return None  # (visited again each time it is met)
        return key

    def expand(bb: Blackboard, ws: tuple, ms: tuple, idle: int) -> list:
        """The state's ways, each run one tick: [(probability, (reward, next state or
        None))]."""
        visited[0] += 1
        if visited[0] > budget:
            raise _TooMany

        def tick() -> tuple:
            b = _copy_board(bb, keep)
            restore(ws)
            model.s, model.t = ms
            r0 = world.episode_return
            world.begin_tick()
            tree.tick(world, b)
            nxt_idle = idle + 1 if world.chosen is None else 0
            if step_check is not None and (world.chosen is not None or
                                           nxt_idle >= FROZEN_IDLE):
                step_check(ms[0], ms[1], world.chosen)
            nxt = None if world.done or nxt_idle >= FROZEN_IDLE else \
                (b, world_state(), (model.s, model.t), nxt_idle)
            return world.episode_return - r0, nxt
        ways = every_tie_break(nodes, tick, None)
        assert ways is not None
        return ways

    try:
        return _depth_first(expand, key_of, memo, world_state, model, world, start)
    except _TooMany:
        return None
    finally:
        if spent is not None:
            spent[0] += min(visited[0], budget)


def _depth_first(expand: Any, key_of: Any, memo: dict, world_state: Any, model: Any,
                 world: GymWorld, start: int) -> float:
    """``merged_episode``'s search, depth first on a stack of its own (an episode is up to
    max_steps × FROZEN_IDLE ticks deep, more than the interpreter's recursion takes): a frame
    is [the state's key, its ways, the next way to add, the sum so far]; a state's value is
    kept once its ways are summed."""
    model.start(start)
    world.reset(None)
    bb = Blackboard()
    stack = [[None, expand(bb, world_state(), (model.s, model.t), 0), 0, 0.0]]
    while True:
        fr = stack[-1]
        key, ways, i, total = fr
        while i < len(ways):
            p, (v, nxt) = ways[i]
            if nxt is None:
                total += p * v
            else:
                k = key_of(*nxt)
                got = memo.get(k) if k is not None else None
                if got is None:
                    break  # (its value first)
                total += p * (v + got)
            i += 1
        fr[2], fr[3] = i, total
        if i < len(ways):
            stack.append([k, expand(*ways[i][1][1]), 0, 0.0])
            continue
        stack.pop()
        if key is not None:
            memo[key] = total
        if not stack:
            return total
        up = stack[-1]
        p, (v, _) = up[1][up[2]]
        up[3] += p * (v + total)
        up[2] += 1
