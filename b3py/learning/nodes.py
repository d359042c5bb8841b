"""Learning nodes: Q-learning over primitive actions and over children (SMDP options).

Implements ``learning-nodes.md``. Each node has its own state function, reward channel, Q-table
and random generator. Everything is a node property, so trees made in the editor need no Python;
subclasses can override ``observe``, ``reward``, ``perform`` and ``ready`` instead.

Q-tables live on the node (shared by every agent that ticks the tree); the running choice, its
start state, return and tick count live in the agent's node memory, so many agents can learn one
policy together. Updates happen when the choice terminates (SMDP rule with ``γ^τ``) or when the
node is closed while its choice still runs (interruption: partial return, never terminal).

In ``compat="behavior3js"`` mode the reference's close defects (A, B) mean an abandoned node may
never be closed: its interrupted choice is then neither updated nor forgotten, and it resumes on
the next activation. Use the default mode for learning.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from b3py.base.errors import TreeError
from b3py.core.node import Action, BaseNode, Composite
from b3py.core.properties import Boolean, Choice, Names, Number, Prop, String
from b3py.core.status import ERROR, FAILURE, RUNNING
from b3py.learning.draws import Draws
from b3py.learning.fused import FUSED_HOOKS, fused_tick
from b3py.learning.sources import parse_source, performer, plain, reader, state_key

if TYPE_CHECKING:
    from b3py.core.tick import Tick

_COMMON_PROPS = (
    Prop("state", Names(), "", "state sources, comma-separated: target.<name>, blackboard.<name> "
         "or tree.<name>; empty = a single state"),
    Prop("reward", String(), "blackboard.reward", "reward channel: target.<attribute or method>, "
         "blackboard.<key> or tree.<key> (a blackboard key is reset to 0 once read)"),
    Prop("alpha", Number(), 0.3, "learning rate (the first value of its schedule)", min=0, max=1),
    Prop("alphaSchedule", Choice("constant", "visits"), "constant",
         "constant, or visits: max(alphaMin, 1/n(s,o)^alphaPower)"),
    Prop("alphaMin", Number(), 0.01, "floor of the visits schedule", min=0, max=1),
    Prop("alphaPower", Number(), 1.0, "the visits schedule's exponent: 1 gives 1/n(s,o); "
         "below 1 (0.5 to 1) the step size falls more slowly, and early, wrong estimates are "
         "forgotten faster", min=0, max=1),
    Prop("gamma", Number(), 0.9, "discount per tick", min=0, max=1),
    Prop("epsilon", Number(), 0.1, "exploration rate (first value of its schedule)", min=0, max=1),
    Prop("epsilonSchedule", Choice("constant", "linear", "exponential"), "constant",
         "linear: epsilon - epsilonDecay·n; exponential: epsilon·epsilonDecay^n (n decisions)"),
    Prop("epsilonDecay", Number(), 0.0, "decay per decision", min=0),
    Prop("epsilonMin", Number(), 0.0, "floor of the epsilon schedule", min=0, max=1),
    Prop("intraOption", Boolean(), False, "intra-option updates after every tick (only valid "
         "when the state captures the option's progress)"),
    Prop("frozen", Boolean(), False, "evaluation mode: greedy choices, no updates"),
    Prop("q0", Number(), 0.0, "initial Q-value"),
    Prop("qtable", String(), "", "this node's own Q-table file (relative to the tree file); "
         "empty: the tree's file (its qtable property)"),
)


def visits_step(n: Any, power: float) -> Any:
    """The visits schedule's step size before its floor, 1/n^power, for a count or an array of
    counts (power 1: exactly ``1.0 / n``, as before the schedule had a power)."""
    return 1.0 / n if power == 1.0 else n ** -power


def _started(mem: dict, a: int, s: tuple) -> None:
    """A choice starts: the node's memory for the agent holds it until it terminates."""
    mem["choice"] = a
    mem["s"] = s
    mem["sk"] = s  # (intra-option learning: the state before the latest tick)
    mem["R"] = 0.0
    mem["k"] = 0


class _Learner:
    """The Q-learning machinery shared by both learning nodes (a mixin over BaseNode)."""

    id: str
    title: str
    state: tuple[str, ...]
    reward: str  # type: ignore[assignment]
    alpha: float
    alphaSchedule: str
    alphaMin: float
    alphaPower: float
    gamma: float
    epsilon: float
    epsilonSchedule: str
    epsilonDecay: float
    epsilonMin: float
    episodic: bool
    intraOption: bool
    frozen: bool
    q0: float
    qtable: str

    _tracer: Any = None  # the tree's Tracer while one is attached (updates go to the trace)
    #: while set, ties are broken by ``_ties.pick(node, k)`` (an index among the k tied
    #: choices), not by the generator: exact scoring enumerates a frozen tree's tie-breaks
    _ties: Any = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        own = cls.__dict__.get("observe")
        if own is not None and not getattr(own, "_typed", False):
            # a subclass's state goes through the same typing as one from the sources: (True,)
            # and (1,) are two states, as true and 1 are two JSON values
            def observe(self: Any, tick: Tick, _own: Any = own) -> tuple:
                return state_key(_own(self, tick))
            observe.__doc__, observe.__name__ = own.__doc__, "observe"
            observe.__wrapped__ = own  # type: ignore[attr-defined]
            observe._typed = True  # type: ignore[attr-defined]
            cls.observe = observe  # type: ignore[method-assign]

    def _init_learning(self) -> None:
        self.q: dict[tuple, list[float]] = {}
        self.n: dict[tuple, list[int]] = {}
        self._shown: dict[tuple, list] = {}  # state key -> plain(state) (listeners get a copy)
        self.decisions = 0
        self.rng = np.random.default_rng()
        self.listeners: list[Callable[[BaseNode, dict], None]] = []
        self.random_policy = False  # the random baseline: uniform choices, no learning
        self._getters: dict[type, tuple] = {}  # target type -> the sources' getters for it
        self._bound_to: type | None = None
        self._fused: Any = None
        self._allowed_cache: dict = {}  # an action mask read -> its choices' indices

    def _learning_check(self) -> list[tuple[str, str]]:
        errs = []
        try:
            self._state_src = [parse_source(s) for s in self.state]
        except ValueError as e:
            errs.append(("state", str(e)))
        try:
            self._reward_src = parse_source(self.reward)
        except ValueError as e:
            errs.append(("reward", str(e)))
        self._getters.clear()  # (made from the sources just parsed, when first needed)
        self._bound_to = None  # the target type the getters below were made for
        self._fused = None  # (a classic node's generated tick for that type: ``_bind``)
        return errs

    def _bind(self, tt: type) -> None:
        """Make the sources' getters for targets of type ``tt`` (kept per type)."""
        got = self._getters.get(tt)
        if got is None:
            ready = getattr(self, "_ready_src", None)
            allowed = getattr(self, "_allowed_src", None)
            got = self._getters[tt] = (
                reader(self, self._state_src, tt, "state"),  # type: ignore[arg-type]
                reader(self, [self._reward_src], tt, "reward"),  # type: ignore[list-item]
                None if ready is None else reader(self, [ready], tt, "value"),
                None if allowed is None else reader(self, [allowed], tt, "value"),
                self._make_fused(tt))
        self._state_get, self._reward_get, self._ready_get, self._allowed_get, \
            self._fused = got
        self._bound_to = tt

    def _make_fused(self, tt: type) -> Any:
        """The node's tick generated for targets of type ``tt`` (``b3py.learning.fused``), or
        None: ticked by its own methods."""
        return None

    def _allowed_of(self, names: Any) -> tuple[int, ...]:
        """The indices of the allowed actions, in the node's order, from the names read (a set,
        frozenset, list or tuple of strings; names that are not this node's actions are
        ignored: an environment's mask names all its actions)."""
        cache = self._allowed_cache
        try:
            got = cache.get(names)
        except TypeError:  # (a list: not hashable)
            got = None
        if got is None:
            if isinstance(names, (str, bytes)) or not isinstance(names, (set, frozenset, list,
                                                                            tuple)):
                raise TreeError(f"{self!r}: allowed ({self.allowed}) read {names!r}: expected "
                                "a collection of action names (a set, list or tuple; an array "
                                "of 0/1 flags is not read: name the actions)")
            bad = [x for x in names if not isinstance(x, str)]
            if bad:
                raise TreeError(f"{self!r}: allowed ({self.allowed}) read {bad[0]!r} among the "
                                "names: action names are strings")
            got = tuple(i for i, a in enumerate(self.actions) if a in names)
            if isinstance(names, (frozenset, tuple)) and len(cache) < 4096:
                cache[names] = got
        return got

    def _after_copy(self) -> None:
        """A deep copy of the node (``copy.deepcopy(tree)``): the code made for the original
        (its sources' readers, its generated tick, its performer) is made again for this one,
        and it reports to no tracer."""
        self._getters = {}
        self._bound_to = None
        self._fused = None
        self._tracer = None
        src = getattr(self, "_perform_src", None)
        if src is not None:
            self._do = performer(self, src)  # type: ignore[arg-type]

    @property
    def rng(self) -> np.random.Generator:
        """The node's generator, where its draws left it. Its decisions draw from it through
        ``_draws``, which reads ahead (``b3py.learning.draws``): each read of ``rng`` gives
        back what was read ahead and not used, so that a caller drawing from it, or reading
        or setting its state, sees the stream as if every draw had been made on it. (Take it
        from ``node.rng`` each time: a generator kept from before the node's next decision
        has had outputs read ahead of it.)"""
        return self._draws.generator()

    @rng.setter
    def rng(self, generator: np.random.Generator) -> None:
        self._draws = Draws(generator)

    # ---- hooks a subclass may override ---------------------------------------------------
    def observe(self, tick: Tick) -> tuple:
        """The node's discrete state: a tuple of JSON scalars."""
        target = tick.target
        if type(target) is not self._bound_to:
            self._bind(type(target))
        return self._state_get(tick, target)

    def allowed_now(self, tick: Tick) -> tuple[int, ...] | None:
        """The choices that may be taken now (indices), or None: every choice (a learning
        action's ``allowed`` source; a learning composite has none)."""
        return None

    def reward_of(self, tick: Tick) -> float:
        """The reward on the node's channel for this tick (read after the choice ran)."""
        t = tick.target
        if type(t) is not self._bound_to:
            self._bind(type(t))
        return self._reward_get(tick, t)  # (a blackboard channel is reset by the read)

    # ---- the learning rules ----------------------------------------------------------
    @property
    def choices(self) -> tuple[str, ...]:
        raise NotImplementedError

    def values(self, s: tuple) -> list[float]:
        row = self.q.get(s)
        if row is None:
            row = self.q[s] = [float(self.q0)] * len(self.choices)
            self.n[s] = [0] * len(self.choices)
        return row

    def current_epsilon(self) -> float:
        if self.frozen:
            return 0.0
        e = self.epsilon
        schedule = self.epsilonSchedule
        if schedule != "constant":
            if schedule == "linear":
                e = e - self.epsilonDecay * self.decisions
            else:
                e = e * (self.epsilonDecay ** self.decisions)
        floor = self.epsilonMin
        return e if e > floor else floor  # max(floor, e), without the call

    def decide(self, tick: Tick, s: tuple, allowed: tuple[int, ...] | None = None) -> int:
        """ε-greedy with uniform random tie-breaking among the maximal Q-values (among the
        ``allowed`` choices only, when given: greedy and exploring)."""
        q = self.q.get(s) or self.values(s)
        rng = self._draws  # (the generator's draws, read ahead)
        eps = 1.0 if self.random_policy else self.current_epsilon()
        explored = eps > 0 and rng.random() < eps
        if explored:
            a = rng.integers(len(q)) if allowed is None else \
                allowed[rng.integers(len(allowed))]
        else:
            if allowed is None:
                best = max(q)
                ties = None if q.count(best) == 1 else [i for i, v in enumerate(q) if v == best]
                a = q.index(best)
            else:
                best = max([q[i] for i in allowed])
                ties = [i for i in allowed if q[i] == best]
                a = ties[0]
            if ties is not None and len(ties) > 1:
                forced = self._ties
                a = ties[rng.integers(len(ties))] if forced is None else \
                    ties[forced.pick(self, len(ties))]
        self.decisions += 1
        if self.listeners or tick.tracer is not None:
            self._tell(tick, s, q, a, explored, allowed)
        return a

    def _tell(self, tick: Tick, s: tuple, q: list[float], a: int, explored: bool,
              allowed: tuple[int, ...] | None) -> None:
        """A decision made: its record to the tracer and the listeners."""
        shown = self._shown.get(s)  # a state's plain form, made once per state
        if shown is None:
            shown = self._shown[s] = plain(s)
        info = {"state": list(shown), "choice": self.choices[a], "q": list(q),
                "explored": explored}
        if allowed is not None:
            info["allowed"] = [self.choices[i] for i in allowed]
        if tick.tracer is not None:
            tick.tracer.decision(self.id, info)
        for f in self.listeners:
            f(self, info)  # type: ignore[arg-type]

    def _alpha(self, s: tuple, a: int) -> float:
        cnt = self.n.get(s)
        if cnt is None:
            cnt = self.n[s] = [0] * len(self.choices)
        cnt[a] += 1
        if self.alphaSchedule == "visits":
            return max(self.alphaMin, visits_step(cnt[a], self.alphaPower))
        return self.alpha

    def update(self, s: tuple, a: int, ret: float, k: int, s_next: tuple | None,
               allowed: tuple[int, ...] | None = None) -> None:
        """Q(s,a) ← Q(s,a) + α[R + γ^k max Q(s',·) − Q(s,a)]; no bootstrap when s' is None;
        the max over the ``allowed`` choices in s' when given (a choice never allowed keeps
        its initial value, which is no estimate of anything)."""
        if self.frozen or self.random_policy:
            return
        q = self.q.get(s) or self.values(s)
        if s_next is None:
            target = ret
        elif allowed is None:
            target = ret + (self.gamma ** k) * max(self.q.get(s_next) or self.values(s_next))
        else:
            target = ret + (self.gamma ** k) * self._best(s_next, allowed)
        old = q[a]
        q[a] += self._alpha(s, a) * (target - q[a])
        if self._tracer is not None:
            self._tracer.update(self.id, {"state": plain(s), "choice": self.choices[a],
                                          "target": target, "old": old, "new": q[a]})

    def _best(self, s: tuple, allowed: tuple[int, ...] | None) -> float:
        """max Q(s,·), over the ``allowed`` choices when given (all of them where none is)."""
        row = self.q.get(s) or self.values(s)
        return max([row[i] for i in allowed]) if allowed else max(row)

    def _begin(self, tick: Tick, mem: dict, allowed: tuple[int, ...] | None = None) -> int:
        # rule 4: a reward written while the node held no running choice belongs to no choice
        # of this node; read the channel once and drop it (a blackboard key is reset to 0)
        self.reward_of(tick)
        s = self.observe(tick)
        a = self.decide(tick, s) if allowed is None else self.decide(tick, s, allowed)
        _started(mem, a, s)
        return a

    def _after_tick(self, tick: Tick, mem: dict, status: Any) -> None:
        r = self.reward_of(tick)
        k = mem["k"]
        if r:  # (adding γ^k·0 changes nothing)
            mem["R"] += (self.gamma ** k) * r
        mem["k"] = k + 1
        done = status != RUNNING
        if self.intraOption:
            s_next = self.observe(tick)
            a = mem["choice"]
            if not (self.frozen or self.random_policy):
                q = self.values(mem["sk"])
                if done and self.episodic:
                    u = 0.0
                else:
                    u = self._best(s_next, self.allowed_now(tick)) if done else \
                        self.values(s_next)[a]
                old = q[a]
                q[a] += self._alpha(mem["sk"], a) * (r + self.gamma * u - q[a])
                if self._tracer is not None:
                    self._tracer.update(self.id, {"state": plain(mem["sk"]),
                                                  "choice": self.choices[a],
                                                  "target": r + self.gamma * u, "old": old,
                                                  "new": q[a]})
            mem["sk"] = s_next
            if done:
                mem["choice"] = None
            return
        if done:
            if self.episodic:
                self.update(mem["s"], mem["choice"], mem["R"], mem["k"], None)
            else:
                self.update(mem["s"], mem["choice"], mem["R"], mem["k"], self.observe(tick),
                            self.allowed_now(tick))
            mem["choice"] = None

    def close(self, tick: Tick) -> None:
        """Interrupted while its choice runs: update with the partial return, then forget it."""
        mem = tick.memory(self)
        if mem.get("choice") is None:
            return
        if mem["k"] > 0 and not self.intraOption:
            self.update(mem["s"], mem["choice"], mem["R"], mem["k"], self.observe(tick),
                        self.allowed_now(tick))
        mem["choice"] = None

    # ---- persistence support ---------------------------------------------------------
    def hyperparameters(self) -> dict:
        return {p.key: getattr(self, p.key) for p in type(self).props  # type: ignore[attr-defined]
                if p.key in ("alpha", "alphaSchedule", "alphaMin", "alphaPower", "gamma", "epsilon",
                             "epsilonSchedule", "epsilonDecay", "epsilonMin", "episodic",
                             "intraOption", "q0")}

    def reset(self) -> None:
        """Forget everything learned (Q-values, visit counts, decision count)."""
        self.q.clear()
        self.n.clear()
        self.decisions = 0

    def seed(self, seed: int | np.random.SeedSequence | None) -> None:
        """Derive this node's generator from a tree/run seed and the node's id."""
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        self.rng = self._generator_of(ss.entropy, ss.spawn_key)

    def _generator_of(self, entropy: Any, spawn_key: tuple) -> np.random.Generator:
        """The generator ``seed(SeedSequence(entropy, spawn_key=spawn_key))`` gives the node,
        made, not set (a batch makes one per agent: ``b3py.batch.seeds``)."""
        child = np.random.SeedSequence(entropy, spawn_key=(*spawn_key,
                                                            zlib.crc32(self.id.encode())))
        return np.random.Generator(np.random.PCG64(child))  # (what default_rng(child) makes)


class _Classic(_Learner):
    """A learning node of classic trees, ticked by its driver (v2 trees run their own)."""

    _composite = False  # its choices are its children (else primitive actions)
    #: the rules and hooks the generated tick (``b3py.learning.fused``) writes out: a subclass
    #: that overrides one of them, or a node with one set on itself, is ticked through them
    #: all (``_tick_by_hooks``), and a batch does not run it on arrays
    _rules = ("observe", "reward_of", "allowed_now", "_begin", "_after_tick", "_tick_by_hooks",
              "is_ready", "do", *FUSED_HOOKS)

    def _init_learning(self) -> None:
        super()._init_learning()
        cls = type(self)
        base = LearningComposite if self._composite else LearningAction
        self._by_hooks = any(getattr(cls, h, None) is not getattr(base, h, None)
                             for h in self._rules)

    def _make_fused(self, tt: type) -> Any:
        if self._by_hooks:
            return None
        own = vars(self)  # (a rule set on the node itself, not its class: its methods run it)
        if any(callable(own.get(h)) for h in self._rules):
            return None
        return fused_tick(self, tt, visits_step)

    def tick(self, tick: Tick) -> Any:
        """Decide when no choice runs (rule 1), run the choice, credit its reward (rule 2),
        update when it terminates (rule 3): by the tick generated for the target's type
        (``b3py.learning.fused``: every rule's code in one function), else by the hooks."""
        f = self._fused
        if f is not None:
            return f(tick)  # (which sends another target type or a traced tick back here)
        return self._tick_slow(tick)

    def _tick_slow(self, tick: Tick) -> Any:
        """A tick the generated function did not take: a target of a type the node is not
        bound to yet (bound now, then ticked by the function made for it); a traced tick,
        intra-option learning or the node's own rules: through the hooks."""
        if not (self._by_hooks or self.intraOption or tick.tracer is not None or
                self._tracer is not None):
            tt = type(tick.target)
            if tt is not self._bound_to:
                self._bind(tt)
            f = self._fused
            if f is not None:
                return f(tick)
        return self._tick_by_hooks(tick)

    def _tick_by_hooks(self, tick: Tick) -> Any:
        raise NotImplementedError


class LearningAction(_Classic, Action):
    """Learns which primitive action to perform in each state (an option over actions).

    ``perform`` carries the chosen action out: ``target.<method>`` is called with the action's
    name and returns a status (or a bool); ``blackboard.<key>`` / ``tree.<key>`` is set to the
    action's name and the node succeeds. With ``ready`` set, the node returns FAILURE without
    deciding (and learns nothing) whenever that source reads false.
    """

    builtin = True
    title = "Learn <actions>"
    props = (
        Prop("actions", Names(min_items=1), "A,B", "the primitive actions (comma-separated)"),
        Prop("perform", String(), "blackboard.action", "how a chosen action is carried out: "
             "target.<method>(action) returns a status; blackboard.<key> is set to it"),
        Prop("ready", String(), "", "optional precondition: target.<name>, blackboard.<name> or "
             "tree.<name>; when false, FAILURE without a decision"),
        Prop("allowed", String(), "", "optional: the actions that may be chosen now, a "
             "collection of action names read from target.<name>, blackboard.<name> or "
             "tree.<name> (an action mask); a decision takes only those, an update "
             "bootstraps from the best of those allowed in the next state; none allowed: "
             "FAILURE without a decision"),
        *_COMMON_PROPS,
        Prop("episodic", Boolean(), True, "one activation is one episode: no bootstrap on "
             "termination"),
    )
    actions: tuple[str, ...]
    perform: str  # type: ignore[assignment]
    ready: str  # type: ignore[assignment]
    allowed: str  # type: ignore[assignment]

    def __init__(self, **kw: Any) -> None:
        super().__init__(**kw)
        self._init_learning()

    @property
    def choices(self) -> tuple[str, ...]:
        return self.actions

    def check(self, compat: bool) -> list[tuple[str, str]]:
        errs = self._learning_check()
        try:
            self._perform_src = parse_source(self.perform)
            self._do = performer(self, self._perform_src)  # type: ignore[arg-type]
        except ValueError as e:
            errs.append(("perform", str(e)))
        try:
            self._ready_src = parse_source(self.ready, allow_empty=True)
        except ValueError as e:
            errs.append(("ready", str(e)))
        try:
            self._allowed_src = parse_source(self.allowed, allow_empty=True)
        except ValueError as e:
            errs.append(("allowed", str(e)))
        self._allowed_cache: dict = {}
        return errs

    def allowed_now(self, tick: Tick) -> tuple[int, ...] | None:
        if self._allowed_src is None:
            return None
        t = tick.target
        if type(t) is not self._bound_to:
            self._bind(type(t))
        return self._allowed_of(self._allowed_get(tick, t))

    def is_ready(self, tick: Tick) -> bool:
        if self._ready_src is None:
            return True
        t = tick.target
        if type(t) is not self._bound_to:
            self._bind(type(t))
        return bool(self._ready_get(tick, t))

    def do(self, tick: Tick, action: str) -> Any:
        """Carry out ``action``; return its status."""
        return self._do(tick, action)

    def _tick_by_hooks(self, tick: Tick) -> Any:
        mem = tick.memory(self)
        a = mem.get("choice")
        if a is None:
            if not self.is_ready(tick):
                return FAILURE
            allowed = self.allowed_now(tick)
            if allowed is None:
                a = self._begin(tick, mem)
            elif not allowed:
                return FAILURE
            else:
                a = self._begin(tick, mem, allowed)
        status = self.do(tick, self.actions[a])
        self._after_tick(tick, mem, status)
        return status


class LearningComposite(_Classic, Composite):
    """Learns which child to tick in each state; the chosen child runs until it finishes."""

    builtin = True
    _composite = True
    _one_open = True  # its choice is its only open child (tree._one_path)
    title = "Learn a child"
    props = (*_COMMON_PROPS,
             Prop("episodic", Boolean(), False, "no bootstrap when a choice terminates"))

    def __init__(self, children: Any = (), **kw: Any) -> None:
        super().__init__(children, **kw)
        self._init_learning()
        self._choices: tuple[str, ...] = ()
        self._choices_of: tuple | None = None

    @property
    def choices(self) -> tuple[str, ...]:
        # the children's ids, made once per wiring (the tree rewires when its nodes change)
        execs = self._execs
        if self._choices_of is not execs or not execs:
            self._choices = tuple(c.id for c in self.children)
            self._choices_of = execs
        return self._choices

    def check(self, compat: bool) -> list[tuple[str, str]]:
        return self._learning_check()

    def _tick_by_hooks(self, tick: Tick) -> Any:
        execs = self._execs
        if not execs:
            return ERROR
        mem = tick.memory(self)
        a = mem.get("choice")
        if a is None:
            a = self._begin(tick, mem)
        status = execs[a](tick)
        self._after_tick(tick, mem, status)
        return status


# ``close`` does nothing when these nodes' own ``tick`` finishes (it ended the choice and forgot
# it), so the untraced driver does not call it then (a subclass that overrides either does get
# the call); the tree's closing of an abandoned node (``_closer``) and the traced driver still do
_Classic._idle_close = (_Learner.close, _Classic.tick)  # type: ignore[attr-defined]


def labels(nodes: list[Any]) -> list[str]:
    """Report labels of learning nodes: the title, with the id's start added when two nodes
    share a title (a report keyed by title alone would drop one of them)."""
    titles = [n.title or n.id for n in nodes]
    dup = {t for t in titles if titles.count(t) > 1}
    return [f"{t} [{n.id[:8]}]" if t in dup else t for t, n in zip(titles, nodes)]


def learning_nodes(tree: Any) -> list[_Learner]:
    """The learning nodes of a tree, in tree order."""
    return [n for n in tree.nodes() if isinstance(n, _Learner)]


def seed_tree(tree: Any, seed: int | np.random.SeedSequence | None) -> None:
    """Seed every learning node of ``tree`` from one seed (SeedSequence, keyed by node id)."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    for n in learning_nodes(tree):
        n.seed(ss)


__all__ = ["LearningAction", "LearningComposite", "labels", "learning_nodes", "plain", "seed_tree",
           "state_key"]
