"""Learning nodes on arrays: each agent its own Q-table, visit counts and generator, in arrays.

A batch made with ``learning="vectorised"`` runs ``LearningAction`` and ``LearningComposite``
with array code: Q-values in an (agents × states × choices) array, each agent's running choice,
start state, return and tick count in arrays, ε-greedy draws through ``Streams`` (each agent's
own generator, draw for draw). Agent a gets what a tree of one agent, seeded as the batch says,
gets from its own loop: the same decisions, the same Q-values bit for bit (the same float
operations in the same order), its rows made in the same order. The node's sources are read
from the batch target as arrays: ``target.x`` is ``target.x[agents]`` for an array attribute
and ``target.x(agents)`` for a method; ``perform: target.m`` calls ``target.m(agents, actions)``
with the chosen action names (a numpy string array) and takes a status (or bool) per agent.

States are tuples of booleans and integers (what a discrete world gives); each node codes its
states as they appear. A source of another kind, a blackboard source, intra-option learning or
a subclass that changes the node's hooks is refused with the reason (``learning="per-agent"``
runs those, agent by agent).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from b3py.base.errors import TreeError
from b3py.batch.streams import Streams
from b3py.learning.nodes import LearningAction, visits_step
from b3py.learning.sources import FALSE, TRUE

if TYPE_CHECKING:
    from b3py.batch.tree import BatchTree

S, F, R, E = 1, 2, 3, 4
I8 = np.int8
_SPAN = 1 << 16  # a state value's room in a state's code, with several sources
_OFF = 1 << 15
_LUT_MAX = 1 << 22  # codes below this are looked up in a table
_NARROW = 16  # rows up to this wide are reduced column by column


def row_max(q: np.ndarray) -> np.ndarray:
    """Each row's largest value. numpy's ``max(axis=1)`` over a short last axis costs some
    10× what a few ``np.maximum`` of its columns cost (33 µs against 3 µs for 1,000 rows of 3);
    a maximum is exact either way."""
    w = q.shape[1]
    if w > _NARROW or w < 2:
        return q.max(axis=1)
    m = np.maximum(q[:, 0], q[:, 1])
    for j in range(2, w):
        np.maximum(m, q[:, j], out=m)
    return m


def _tie_counts(top: np.ndarray) -> np.ndarray:
    """How many True each row of ``top`` has (column by column, as ``row_max``)."""
    w = top.shape[1]
    if w > _NARROW or w < 2:
        return top.sum(axis=1)
    c = top[:, 0].astype(np.int64)
    for j in range(1, w):
        c += top[:, j]
    return c


def _nth_true(top: np.ndarray, pick: np.ndarray) -> np.ndarray:
    """The column of the (pick+1)-th True of each row of ``top``."""
    w = top.shape[1]
    if w > _NARROW:
        rank = top.cumsum(axis=1)
        return (top & (rank == (pick + 1)[:, None])).argmax(axis=1)
    out = np.zeros(len(pick), np.int64)
    seen = np.zeros(len(pick), np.int64)
    for j in range(w):
        col = top[:, j]
        out[col & (seen == pick)] = j
        seen += col
    return out


def refusal(node: Any) -> str | None:
    """Why a learning node cannot run on arrays, or None."""
    why = []
    if node.intraOption:
        why.append("intra-option learning")
    if node._by_hooks:
        why.append(f"its class {type(node).__name__} overrides the learning hooks")
    srcs = [("state", s) for s in node._state_src] + [("reward", node._reward_src)]
    if isinstance(node, LearningAction):
        srcs.append(("perform", node._perform_src))
        if node._ready_src is not None:
            srcs.append(("ready", node._ready_src))
        if node._allowed_src is not None:
            srcs.append(("allowed", node._allowed_src))
    for prop, (kind, name) in srcs:
        if kind != "target":
            why.append(f"its {prop} {kind}.{name} (only target sources are read as arrays)")
    if len(node._state_src) > 4:
        why.append("more than 4 state sources")
    if not why:
        return None
    return ("a learning node batched with learning='vectorised' reads its sources as arrays "
            "from the target: not " + "; ".join(why) + " (learning='per-agent' runs it agent by "
            "agent)")


_MAPPING: dict[type, bool] = {}


def _is_mapping(t: type) -> bool:
    m = _MAPPING.get(t)
    if m is None:
        m = _MAPPING[t] = issubclass(t, Mapping)
    return m


def _lookup(target: Any, name: str) -> Any:
    """``target.name``: a key of a mapping target, else an attribute; missing: an error."""
    try:
        return target[name] if _is_mapping(type(target)) else getattr(target, name)
    except (KeyError, AttributeError):
        raise TreeError(f"the batch target ({type(target).__name__}) has no {name!r} "
                        f"(read as target.{name})") from None


def read(target: Any, name: str, agents: np.ndarray) -> np.ndarray:
    """``target.name`` for ``agents``: an array attribute (or key) taken at them, or a method
    called with them."""
    v = _lookup(target, name)
    if callable(v):
        return np.asarray(v(agents))
    return np.asarray(v).take(agents)


def read_mask(node: Any, target: Any, name: str, agents: np.ndarray) -> np.ndarray:
    """A learning action's ``allowed`` (``target.name``) for ``agents``, as a boolean array of
    one row per agent and one column per action of the node. The target gives either a
    mapping of action names to boolean arrays (a name it does not give is not allowed; names
    that are not the node's actions are ignored, as the scalar node ignores them), or a 2-D
    boolean array with a column per action of the node, in its order: a method called with
    the agents gives their rows, an attribute holds every agent's."""
    v = _lookup(target, name)
    called = callable(v)
    if called:
        v = v(agents)
    n, acts = len(agents), node.actions
    if isinstance(v, Mapping):
        out = np.zeros((n, len(acts)), bool)
        for j, a in enumerate(acts):
            col = v.get(a)
            if col is not None:
                col = np.asarray(col, bool)
                out[:, j] = col if called else col.take(agents)
        return out
    m = np.asarray(v)
    if m.ndim == 2 and not called:
        m = m.take(agents, axis=0)
    if m.dtype != bool or m.shape != (n, len(acts)):
        raise TreeError(f"{node!r}: allowed (target.{name}) gave {m.dtype} of shape {m.shape}: "
                        f"on arrays expected a mapping of action names to boolean arrays, or a "
                        f"boolean array of one row per agent and one column per action "
                        f"({', '.join(acts)})")
    return m


def _masked(q: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """The rows with the choices a mask does not allow at -inf (a row with none allowed as
    it is: the scalar bootstrap takes the best of the whole row then)."""
    if mask is None:
        return q
    keep = mask | ~mask.any(axis=1)[:, None]
    return np.where(keep, q, -np.inf)


class Codes:
    """A node's states as small integers, in the order they first appear."""

    def __init__(self, owner: Any, names: list[str]) -> None:
        self.owner = owner
        self.names = names
        self.kinds: list[str] | None = None  # per source: "bool" or "int"
        self._codes = np.empty(0, np.int64)  # known codes, sorted
        self._index = np.empty(0, np.int64)  # the state of each sorted code
        self._seen: dict[int, int] = {}  # code -> state
        self._lut = np.full(0, -1, np.int64)  # code -> state (-1: not seen), for small codes
        self.keys: list[tuple] = []  # state -> its Q-table key

    def _code(self, values: list[np.ndarray]) -> np.ndarray:
        kinds = []
        for name, v in zip(self.names, values):
            if v.dtype == bool:
                kinds.append("bool")
            elif v.dtype.kind in "iu":
                kinds.append("int")
            else:
                raise TreeError(f"{self.owner!r}: target.{name} gave {v.dtype} values; a "
                                "vectorised batch's states are booleans and integers")
        if self.kinds is None:
            self.kinds = kinds
        elif kinds != self.kinds:
            raise TreeError(f"{self.owner!r}: the state sources changed type ({self.kinds} "
                            f"then {kinds})")
        if len(values) == 1:
            return values[0].astype(np.int64, copy=False)
        if len(kinds) <= 6 and "int" not in kinds:  # the bits of a small integer
            code = values[0].view(np.int8) << 1
            for v in values[1:-1]:
                code |= v.view(np.int8)
                code <<= 1
            code |= values[-1].view(np.int8)
            return code
        code = np.zeros(len(values[0]), np.int64)
        for name, k, v in zip(self.names, kinds, values):
            v = v.astype(np.int64, copy=False)
            if k == "bool":
                code = code * 2 + v
                continue
            if len(v) and (v.min() < -_OFF or v.max() >= _OFF):
                raise TreeError(f"{self.owner!r}: target.{name} gave a value outside "
                                f"[-{_OFF}, {_OFF}) (a state of several sources)")
            code = code * _SPAN + (v + _OFF)
        return code

    def _key(self, code: int) -> tuple:
        kinds = self.kinds or []
        if len(kinds) == 1:
            parts = [code]
        else:
            parts = []
            for k in reversed(kinds):
                if k == "bool":
                    parts.append(code % 2)
                    code //= 2
                else:
                    parts.append(code % _SPAN - _OFF)
                    code //= _SPAN
            parts.reverse()
        return tuple((TRUE if p else FALSE) if k == "bool" else int(p)
                     for k, p in zip(kinds, parts))

    def encode_key(self, key: tuple) -> int:
        """The state of a Q-table key (a loaded table's row), added if new."""
        vals = []
        for v in key:
            if type(v) is tuple and (v == TRUE or v == FALSE):
                vals.append(np.array([v[1] == 1]))
            elif type(v) is int:
                vals.append(np.array([v], np.int64))
            else:
                raise TreeError(f"{self.owner!r}: a loaded Q-table state {key!r} is not made of "
                                "booleans and integers (learning='per-agent' runs it)")
        return int(self.states(vals, 1)[0])

    def states(self, values: list[np.ndarray], n: int) -> np.ndarray:
        """The state of each of ``n`` agents, from their source values."""
        if not values:  # a node without state sources: one state
            if not self.keys:
                self.kinds = []
                self.keys.append(())
            return np.zeros(n, np.int64)
        code = self._code(values)
        kinds = self.kinds or []
        if "int" not in kinds:  # (a table of every code: 2^sources entries)
            fits = True
            top = 1 << len(kinds)
        elif len(code):
            low, top = int(code.min()), int(code.max()) + 1
            fits = low >= 0 and top <= _LUT_MAX
        else:
            fits, top = True, 0
        if fits:  # a look-up table, by code
            lut = self._lut
            if top > len(lut):
                grown = np.full(max(top, 2 * len(lut)), -1, np.int64)
                grown[:len(lut)] = lut
                self._lut = lut = grown
            idx = lut.take(code)
            if len(idx) and idx.min() < 0:
                self._add(code)
                for c, st in self._seen.items():
                    if 0 <= c < len(lut):
                        lut[c] = st
                idx = lut.take(code)
            return idx
        known = self._codes
        pos = np.minimum(np.searchsorted(known, code), max(len(known) - 1, 0))
        if not len(known) or not (known.take(pos) == code).all():
            self._add(code)
            known = self._codes
            pos = np.searchsorted(known, code)
        return self._index.take(pos)

    def _add(self, code: np.ndarray) -> None:
        """Number the codes not seen yet, in the order of their first agent."""
        seen = self._seen
        new, first = np.unique(code, return_index=True)
        for c in new[np.argsort(first, kind="stable")].tolist():
            if c not in seen:
                seen[c] = len(self.keys)
                self.keys.append(self._key(int(c)))
        self._codes = known = np.array(sorted(seen), np.int64)
        self._index = np.array([seen[c] for c in known.tolist()], np.int64)


class ArrayLearner:
    """One learning node's learning state for every agent of a batch, in arrays."""

    def __init__(self, bt: BatchTree, node: Any, generators: list[np.random.Generator]) -> None:
        self._init_running(bt, node)
        n, width = bt.agents, self.width
        self.cap = 8
        self.q = np.full((n, self.cap, width), float(node.q0))
        self.visits = np.zeros((n, self.cap, width), np.int64)
        self.made = np.zeros((n, self.cap), np.int64)  # the row's creation number (0: none)
        self._views()
        self.serial = np.zeros(n, np.int64)
        self.decisions = np.full(n, node.decisions, np.int64)
        self.streams = Streams(generators)
        self._steps = np.empty(0)  # the visits schedule's step size by count (_visits_steps)
        everyone = np.arange(n)
        for key, row in node.q.items():  # the loaded table: every agent starts from it
            s = self.codes.encode_key(key)
            self._grow(s + 1)
            self._rows(everyone, np.full(n, s, np.int64))
            self.q[:, s, :] = row
            self.visits[:, s, :] = node.n.get(key, [0] * width)

    def _init_running(self, bt: BatchTree, node: Any) -> None:
        """The node's choices and state coding, and each agent's running choice, its start
        state, return and tick count (a shared table's learner has these too)."""
        self.bt = bt
        self.node = node
        n = bt.agents
        self.choices = tuple(node.choices)
        self.width = max(1, len(self.choices))
        self.codes = Codes(node, [name for _, name in node._state_src])
        self.choice = np.full(n, -1, np.int64)
        self.start = np.zeros(n, np.int64)
        self.ret = np.zeros(n, np.float64)
        self.k = np.zeros(n, np.int64)
        self._gk = [1.0]  # gamma ** k, as Python computes it (the scalar node's numbers)
        self._gk_arr = np.ones(1)
        self._afters = 0  # calls of ``after``: no agent's k is above it
        self._longer(2)
        #: f(learner, agents, source values, choices) per decision
        self.listeners: list[Any] = []

    # ---- the arrays -------------------------------------------------------------------------
    def _grow(self, need: int) -> None:
        if need <= self.cap:
            return
        cap = max(need, 2 * self.cap)
        n, w = self.q.shape[0], self.width
        q = np.full((n, cap, w), float(self.node.q0))
        q[:, :self.cap] = self.q
        v = np.zeros((n, cap, w), np.int64)
        v[:, :self.cap] = self.visits
        m = np.zeros((n, cap), np.int64)
        m[:, :self.cap] = self.made
        self.q, self.visits, self.made, self.cap = q, v, m, cap
        self._views()

    def _views(self) -> None:
        """Flat views of the arrays: a row is ``agent·cap + state``, a cell ``row·width +
        choice`` (a take on one axis costs less than a pair of fancy indices)."""
        self._q_rows = self.q.reshape(-1, self.width)
        self._q_cells = self.q.reshape(-1)
        self._v_cells = self.visits.reshape(-1)
        self._made = self.made.reshape(-1)

    def gamma_k(self, k: np.ndarray) -> np.ndarray:
        """γ^k for each k (every k is at most the number of ``after`` calls so far: each
        adds one to an agent's k, so the table is made long enough there, not per call)."""
        return self._gk_arr.take(k)

    def _longer(self, top: int) -> None:
        if top >= len(self._gk):
            g = self.node.gamma
            self._gk += [g ** i for i in range(len(self._gk), 2 * top + 2)]
            self._gk_arr = np.array(self._gk)

    def state(self, agents: np.ndarray) -> np.ndarray:
        return self.observe(agents)[0]

    def observe(self, agents: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """The agents' states, and the source values they were made of."""
        t = self.bt._target
        values = [read(t, name, agents) for _, name in self.node._state_src]
        s = self.codes.states(values, len(agents))
        self._grow(len(self.codes.keys))
        return s, values

    def reward(self, agents: np.ndarray) -> np.ndarray:
        r = np.asarray(read(self.bt._target, self.node._reward_src[1], agents), np.float64)
        return r + 0.0  # (-0.0 reads as 0.0, as the scalar ``float(v) if v else 0.0``)

    def _rows(self, agents: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Make the rows not made yet (the scalar node's ``values(s)``), numbering them;
        returns the rows' places in the flat views."""
        rows = agents * self.cap + states
        new = self._made.take(rows) == 0
        if np.count_nonzero(new):
            a = agents[new]
            self.serial[a] += 1
            self._made[rows[new]] = self.serial[a]
        return rows

    # ---- the learning rules, for many agents at once ---------------------------------------
    def epsilon(self, agents: np.ndarray) -> np.ndarray | float:
        node = self.node
        if node.random_policy:
            return 1.0
        if node.frozen or node.epsilonSchedule == "constant":
            return node.current_epsilon()  # (the same for every agent: the node's own rule)
        e = node.epsilon
        d = self.decisions.take(agents).astype(np.float64)
        if node.epsilonSchedule == "linear":
            ee = e - node.epsilonDecay * d
        else:
            ee = np.array([e * (node.epsilonDecay ** int(x)) for x in d.tolist()])
        return np.where(ee > node.epsilonMin, ee, node.epsilonMin)

    def decide(self, agents: np.ndarray, states: np.ndarray, values: list[np.ndarray],
               mask: np.ndarray | None = None) -> np.ndarray:
        """ε-greedy, ties broken uniformly: each agent's draws on its own generator.
        ``values``: the state sources' values the states were made of (for the listeners);
        ``mask``: the choices each agent may take (every agent at least one), greedy and
        exploring."""
        q = self._q_rows.take(self._rows(agents, states), axis=0)
        st = self.streams
        eps = self.epsilon(agents)
        if np.ndim(eps) == 0:
            explored = (st.random(agents) < eps) if eps > 0 else np.zeros(len(agents), bool)
        else:
            explored = np.zeros(len(agents), bool)
            go = (eps > 0).nonzero()[0]
            if len(go):
                explored[go] = st.random(agents[go]) < eps[go]
        if mask is not None:
            q = _masked(q, mask)
        best = row_max(q)
        top = q == best[:, None]
        a = top.argmax(axis=1)
        count = _tie_counts(top)
        tie = ~explored & (count > 1)
        if np.count_nonzero(tie):
            pick = st.integers(agents[tie], count[tie])
            a[tie] = _nth_true(top[tie], pick)
        if np.count_nonzero(explored):
            if mask is None:
                a[explored] = st.integers(agents[explored], self.width)
            else:  # (the pick-th allowed choice: the scalar node's allowed[integers(len)])
                m = mask[explored]
                a[explored] = _nth_true(m, st.integers(agents[explored], _tie_counts(m)))
        self.decisions[agents] += 1
        for f in self.listeners:
            f(self, agents, values, a)
        return a

    def _visits_steps(self, cnt: np.ndarray) -> np.ndarray:
        """The visits schedule's step size for each count, as the scalar node computes it.
        ``1/n`` is exact in numpy too; ``n ** -power`` is not: numpy's vectorised ``power``
        (AVX-512 builds) differs from C's ``pow``, which Python uses, in the last bit for some
        5 % of counts, so the steps come from a table made by Python, grown as counts grow."""
        power = self.node.alphaPower
        if power == 1.0:
            return visits_step(cnt, power)
        top = int(cnt.max()) if len(cnt) else 0
        table = self._steps
        if top >= len(table):
            have = len(table)
            more = [visits_step(i, power) for i in range(max(have, 1), max(top + 1, 2 * have))]
            self._steps = table = np.concatenate([table if have else [1.0], more])
        return table.take(cnt)

    def update(self, agents: np.ndarray, s: np.ndarray, a: np.ndarray, ret: np.ndarray,
               k: np.ndarray, s_next: np.ndarray | None, mask: np.ndarray | None = None
               ) -> None:
        """``mask``: the choices allowed in the next state (the bootstrap's best is among
        them; a row with none allowed bootstraps from its best)."""
        node = self.node
        if node.frozen or node.random_policy or not len(agents):
            return
        if s_next is None:
            target = ret
        else:
            target = ret + self.gamma_k(k) * row_max(_masked(self._q_rows.take(
                self._rows(agents, s_next), axis=0), mask))
        cell = (agents * self.cap + s) * self.width + a
        cnt = self._v_cells.take(cell) + 1
        self._v_cells[cell] = cnt
        if node.alphaSchedule == "visits":
            alpha = np.maximum(node.alphaMin, self._visits_steps(cnt))
        else:
            alpha = node.alpha
        old = self._q_cells.take(cell)
        self._q_cells[cell] = old + alpha * (target - old)

    def begin(self, agents: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """Decide for the agents without a running choice (the reward read first and dropped,
        rule 4); returns their choices (``mask``: those each may take)."""
        read(self.bt._target, self.node._reward_src[1], agents)  # (a channel is reset)
        s, values = self.observe(agents)
        a = self.decide(agents, s, values, mask)
        self.choice[agents] = a
        self.start[agents] = s
        self.ret[agents] = 0.0
        self.k[agents] = 0
        return a

    def after(self, agents: np.ndarray, status: np.ndarray) -> None:
        """Credit the tick's reward; update the choices that terminated (rule 2, 3)."""
        self._afters += 1
        if self._afters >= len(self._gk):
            self._longer(self._afters)
        r = self.reward(agents)
        k = self.k.take(agents)
        ret = self.ret.take(agents)
        ret = np.where(r != 0, ret + self.gamma_k(k) * r, ret)  # (R + γ^k·0 is R)
        self.ret[agents] = ret
        k = k + 1
        self.k[agents] = k
        done = status != R
        n = np.count_nonzero(done)
        if n:
            who = agents if n == len(agents) else agents[done]
            nxt = m = None
            if not self.node.episodic:
                nxt = self.state(who)
                m = self.mask(who)
            if n == len(agents):  # (every choice ended: the arrays at hand are theirs)
                self.update(agents, self.start.take(agents), self.choice.take(agents), ret, k,
                            nxt, m)
                self.choice[agents] = -1
                return
            self.update(who, self.start.take(who), self.choice.take(who), ret[done], k[done],
                        nxt, m)
            self.choice[who] = -1

    def mask(self, agents: np.ndarray) -> np.ndarray | None:
        """The choices the agents may take now (a learning action's ``allowed``), or None."""
        src = getattr(self.node, "_allowed_src", None)
        if src is None:
            return None
        return read_mask(self.node, self.bt._target, src[1], agents)

    def close(self, agents: np.ndarray) -> None:
        """Interrupted while a choice runs: update with the partial return (bootstrapped, never
        terminal), then forget it."""
        who = agents[self.choice.take(agents) >= 0]
        if not len(who):
            return
        ran = who[self.k.take(who) > 0]
        if len(ran):
            nxt = self.state(ran)
            self.update(ran, self.start.take(ran), self.choice.take(ran), self.ret.take(ran),
                        self.k.take(ran), nxt, self.mask(ran))
        self.choice[who] = -1

    # ---- one agent's table, as the scalar node keeps it ----------------------------------
    def table(self, i: int) -> dict:
        """Agent i's ``{"q", "n", "decisions", "rng"}``: its Q-values and visit counts by state
        (rows in the order they were made), decisions made and generator."""
        q, n, decisions = self.tables(np.array([i]))[0]
        return {"q": q, "n": n, "decisions": decisions, "rng": self.streams.generator(i)}

    def tables(self, agents: np.ndarray) -> list[tuple[dict, dict, int]]:
        """Each agent's (Q-values, visit counts, decisions), as ``table`` gives them."""
        keys = self.codes.keys
        made = self.made[agents]
        order = np.argsort(made, axis=1, kind="stable").tolist()
        count = (made > 0).sum(axis=1).tolist()
        qs, vs = self.q[agents].tolist(), self.visits[agents].tolist()
        out = []
        for j, a in enumerate(agents.tolist()):
            rows = order[j][len(order[j]) - count[j]:]
            qa, va = qs[j], vs[j]
            out.append(({keys[r]: qa[r] for r in rows}, {keys[r]: va[r] for r in rows},
                        int(self.decisions[a])))
        return out


def action(bt: BatchTree, node: Any, learner: ArrayLearner) -> Any:
    """A learning action's executor: decide (when ready), perform, credit, update."""
    names = np.array(node.actions)
    perform = node._perform_src[1]
    ready = node._ready_src[1] if node._ready_src is not None else None
    masked = node._allowed_src is not None

    def run(agents: np.ndarray) -> np.ndarray:
        out = np.full(len(agents), F, I8)
        choice = learner.choice.take(agents)
        fresh = choice < 0
        go = agents
        keep = None
        if np.count_nonzero(fresh):
            fa = agents[fresh]
            # FAILURE without a decision where not ready, or where no action is allowed (the
            # mask read only for the agents that are ready, as the scalar node reads it)
            ok = read(bt._target, ready, fa).astype(bool) if ready is not None else None
            mask = None
            if masked and (ok is None or ok.any()):
                m = learner.mask(fa if ok is None else fa[ok])
                some = m.any(axis=1)
                mask = m[some]
                if ok is None:
                    ok = some
                else:
                    ok[ok] = some
            if ok is not None and np.count_nonzero(ok) != len(ok):
                keep = np.ones(len(agents), bool)
                keep[fresh.nonzero()[0][~ok]] = False
                go = agents[keep]
                fresh = fresh[keep]
                choice = choice[keep]
                fa = fa[ok]
            if len(fa):
                choice[fresh] = learner.begin(fa, mask)
        if not len(go):
            return out
        s = np.asarray(_call(bt._target, perform, go, names[choice]))
        if s.dtype == bool:
            s = (F - s.view(I8)).astype(I8)
        else:
            s = s.astype(I8)
        if s.shape != go.shape:
            raise TreeError(f"{node!r}: target.{perform}(agents, actions) returned shape "
                            f"{s.shape}: expected one status per agent ({len(go)})")
        learner.after(go, s)
        if go is agents:
            return s
        out[keep] = s
        return out
    return run


def composite(bt: BatchTree, node: Any, learner: ArrayLearner, kids: list[Any]) -> Any:
    """A learning composite's executor: decide, run each choice's agents through that child,
    credit, update."""
    if not kids:
        return lambda agents: np.full(len(agents), E, I8)

    def run(agents: np.ndarray) -> np.ndarray:
        choice = learner.choice.take(agents)
        fresh = choice < 0
        n = np.count_nonzero(fresh)
        if n == len(agents):  # (no agent had a running choice)
            choice = learner.begin(agents)
        elif n:
            choice[fresh] = learner.begin(agents[fresh])
        out = np.empty(len(agents), I8)
        for k, c in enumerate(np.bincount(choice, minlength=len(kids)).tolist()):
            if c == len(agents):
                out[:] = kids[k](agents)
            elif c:
                pos = (choice == k).nonzero()[0]
                out[pos] = kids[k](agents.take(pos))
        learner.after(agents, out)
        return out
    return run


def _call(target: Any, name: str, agents: np.ndarray, actions: np.ndarray) -> Any:
    try:
        f = _lookup(target, name)
    except TreeError:
        f = None
    if not callable(f):
        raise TreeError(f"target.{name} is not a method of the batch target "
                        f"({type(target).__name__})")
    return f(agents, actions)
