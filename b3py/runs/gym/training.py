"""Trials of a tree in a Gymnasium environment, scored exactly, beside flat Q-learning.

A trial trains the tree for ``episodes`` episodes (one tick is one environment step) and, every
``eval_every`` episodes and at the end, scores the frozen greedy tree exactly (``exact``): in a
deterministic environment by running it from every start state, in a stochastic one by reading
its policy state by state and evaluating that policy on the transition table. Trial i's
randomness comes from ``SeedSequence(seed, spawn_key=(i,))`` alone: the episode seeds (shared by
the tree and the flat baseline), the tree's learning nodes and the baseline's generator.
"""

from __future__ import annotations

import statistics
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from b3py.base.errors import ConfigError, TreeError
from b3py.core.blackboard import Blackboard
from b3py.learning.nodes import LearningAction, learning_nodes
from b3py.runs.gym.envs import EnvSpec, Layout
from b3py.runs.gym.exact import Table, as_table, greedy_policy
from b3py.runs.gym.flatq import FlatQ
from b3py.runs.gym.ties import (  # noqa: F401  (every_tie_break, merged_episode: their old place)
    FROZEN_IDLE,
    SCORE_STATES,
    TIE_EPISODES,
    TIE_STATES,
    _TieCount,
    _ties_broken_by,
    every_tie_break,
    merged_episode,
)
from b3py.runs.gym.world import GymWorld

#: ticks in a row without an environment step before a trial stops with an error
IDLE_TICKS = 1000
#: a tolerance for "exactly optimal" (the sums of a few hundred doubles)
OPTIMAL_TOL = 1e-9


def registry() -> Any:
    """A Registry with the gym nodes (and b3py's built-ins)."""
    from b3py.classic.registry import Registry
    from b3py.runs.gym.nodes import NODES
    return Registry(NODES)


def load(source: Any, qtables: Any = False, seed: Any = None, **kw: Any) -> Any:
    """A classic tree with the gym nodes registered (``b3py.load``'s arguments)."""
    from b3py.classic.loader import load as load_tree
    return load_tree(source, registry(), qtables=qtables, seed=seed, **kw)


class _ModelEnv:
    """The environment's transition table as an environment: starts where it is told, steps by
    ``P`` (sampled with its own generator when a step has several outcomes)."""

    def __init__(self, env: Any, horizon: int, rng: np.random.Generator | None = None) -> None:
        self.P = env.unwrapped.P
        self.horizon = horizon
        self.rng = rng or np.random.default_rng(0)
        self.s = 0
        self.t = 0

    def start(self, s: int) -> None:
        self.s, self.t = int(s), 0

    def reset(self, seed: Any = None) -> tuple:
        return self.s, {}

    def step(self, a: int) -> tuple:
        outs = self.P[self.s][a]
        i = 0 if len(outs) == 1 else int(self.rng.choice(len(outs), p=[o[0] for o in outs]))
        _p, s2, r, term = outs[i]
        self.s = int(s2)
        self.t += 1
        return self.s, float(r), bool(term), self.t >= self.horizon, {}


@contextmanager
def frozen(tree: Any):
    """The tree's learning nodes greedy and not learning, their generators and decision counts
    restored afterwards: scoring the policy changes nothing of the training run."""
    nodes = learning_nodes(tree)
    saved = [(n.frozen, n.rng.bit_generator.state, n.decisions, list(n.listeners)) for n in nodes]
    tracer = getattr(tree, "tracer", None)  # (a traced trial: its scores are not in the trace)
    try:
        if tracer is not None:
            tree.trace(None)
        for n in nodes:
            n.frozen = True
            n.listeners.clear()
        yield
    finally:
        if tracer is not None:
            tree.trace(tracer)
        for n, (f, st, d, ls) in zip(nodes, saved):
            n.frozen = f
            n.rng.bit_generator.state = st
            n.decisions = d
            n.listeners[:] = ls


def run_episode(tree: Any, world: GymWorld, seed: int | None, bb: Blackboard | None = None,
                stuck: list | None = None, session: Any = None) -> float:
    """One episode: reset, tick until the environment ends it, close the tree (interrupted
    choices are updated). Returns the episode's return. A tree that takes no action for
    IDLE_TICKS ticks in a row is an error, or with ``stuck`` (scoring a frozen tree: greedy,
    it may loop without acting for ever) it ends after FROZEN_IDLE such ticks, and ``stuck``
    counts it. ``session``: ticks and closes the tree instead (a debugger's)."""
    bb = bb if bb is not None else Blackboard()
    world.reset(seed)
    idle = 0
    tick = tree.tick if session is None else None
    while not (world.terminated or world.truncated):  # (world.done and begin_tick, inline)
        world.chosen = None
        if tick is not None:
            tick(world, bb)
        else:
            session.tick(world)
        if world.chosen is None:
            idle += 1
            if stuck is not None and idle >= FROZEN_IDLE:
                stuck.append(world.observation)
                break
            if idle >= IDLE_TICKS:
                raise TreeError(f"the tree ticked {IDLE_TICKS} times in a row without taking an "
                                "action (no target.step): one tick should be one step")
        else:
            idle = 0
    (tree if session is None else session).close(world, bb)
    return world.episode_return


def probe_policy(tree: Any, layout: Layout, observations: Any) -> tuple[np.ndarray, int]:
    """The frozen tree's action distribution at each observation (rows: observations, columns:
    actions; a row sums to less than 1 by the chance it takes no action in FROZEN_IDLE ticks),
    read by ticking a fresh agent there, once for every way its ties can be broken
    (``every_tie_break``); and how many observations had more tie-breaks than TIE_RUNS (read
    with one draw of the nodes' generators instead)."""
    world = GymWorld(layout)
    obs = list(observations)
    out = np.zeros((len(obs), len(layout.actions)))
    nodes = learning_nodes(tree)
    sampled = 0

    def one() -> int:
        bb = Blackboard()
        chosen = -1
        for _ in range(FROZEN_IDLE):
            world.begin_tick()
            tree.tick(world, bb)
            if world.chosen is not None:
                chosen = world.chosen
                break
        tree.close(world, bb)
        return chosen
    for s, o in enumerate(obs):
        world.show(o)
        leaves = every_tie_break(nodes, one)
        if leaves is None:
            sampled += 1
            leaves = [(1.0, one())]
        for p, a in leaves:
            if a >= 0:
                out[s, a] += p
    return out, sampled


def _follows(tree: Any, world: GymWorld, starts: list, policy: Any, start: Any = None) -> bool:
    """Does the frozen tree, run for an episode from each start (a reset seed, or a state given
    to ``start``), take an action the read policy gives a chance at every observation? (Is the
    read policy its own?) ``policy(o)``: the actions it may take there, -1 for none. Where it
    takes no action for FROZEN_IDLE ticks in a row the episode ends (greedy and learning
    nothing, it would tick there for ever): the same as the read policy if that may take none
    there either."""
    for s in starts:
        if start is not None:
            start(s)
        world.reset(None if start is not None else s)
        bb = Blackboard()
        same = True
        idle = 0
        while not world.done and same:
            o = world.observation
            world.begin_tick()
            tree.tick(world, bb)
            if world.chosen is not None:
                idle = 0
                same = world.chosen in policy(o)
                continue
            idle += 1
            if idle >= FROZEN_IDLE:
                same = -1 in policy(o)
                break
        tree.close(world, bb)
        if not same:
            return False
    return True


def _support(row: np.ndarray) -> set[int]:
    """The actions a probed row gives a chance, and -1 when it may take none."""
    out = {int(a) for a in np.flatnonzero(row > 0)}
    if row.sum() < 1 - 1e-12:
        out.add(-1)
    return out


def exact_return(tree: Any, env: Any, layout: Layout, table: Table,
                 enumerate_episodes: bool = True, prove: bool = True) -> dict:
    """The frozen greedy tree's expected return, exactly: every tie a learning node meets is
    broken every way it can be, each weighted by its chance (``every_tie_break``).
    Stochastic environment: its action distribution read state by state (``probe_policy``)
    evaluated on the table; ``markov`` says whether the tree's actions in 5 sampled episodes
    were that policy's. Deterministic: the tree runs from every start state (weighted by the
    start distribution), each start's episode once for every way its ties break, up to
    TIE_EPISODES ways (``enumerate_episodes``; False: once, the ties drawn by the nodes'
    generators, for the checkpoints of a curve), past that searched tick by tick
    (``merged_episode``), past that proved optimal if it can be (``prove``: every way it
    breaks its ties steps optimally, so the start scores the optimum from it). ``sampled``:
    the starts (or states probed) whose result is one draw of their tie-breaks, not all of
    them."""
    horizon = layout.max_steps
    from b3py.runs.gym.blackjack import Score
    with frozen(tree):
        if isinstance(table, Score):  # Blackjack: its rules, as probabilities
            pi, sampled = probe_policy(tree, layout, table.obs)
            acts = {o: {int(a): float(row[a]) for a in np.flatnonzero(row > 0)}
                    for o, row in zip(table.obs, pi) if row.sum() > 0}
            # the real environment, on seeds apart from training's
            markov = _follows(tree, GymWorld(layout, env), [2 ** 31 + i for i in range(5)],
                              lambda o: _support(pi[table.index[tuple(int(x) for x in o)]]))
            return {"return": table.evaluate_actions(acts), "how": "Blackjack's rules as "
                    "probabilities, the policy read state by state", "markov": markov,
                    "stuck": int((pi.sum(axis=1) < 1 - 1e-12).sum()), "sampled": sampled}
        nodes = learning_nodes(tree)
        if table.deterministic:
            model = _ModelEnv(env, horizon)
            world = GymWorld(layout, model)
            total = 0.0
            stuck_at = 0
            sampled = 0
            prove = prove and _Proof.fits(table, horizon)
            proof = None
            spent = [0]  # (the states the tick-by-tick searches visited, of SCORE_STATES)
            starts = [int(s) for s in table.starts()]
            stuck: dict[int, list] = {s: [] for s in starts}

            def one(s: int) -> float:
                model.start(s)
                return run_episode(tree, world, None, stuck=stuck[s])
            leaves: dict[int, list] = {}
            pending = []  # the starts with too many ways to run each once
            for s in starts:
                got = every_tie_break(nodes, lambda s=s: one(s), TIE_EPISODES) \
                    if enumerate_episodes else None
                if got is None:
                    pending.append(s)
                else:
                    leaves[s] = got
            # searched tick by tick where the ways meet (or proved optimal), each pending start
            # with a small share of SCORE_STATES first, then a larger one for those that
            # needed more: a start that cannot be searched within TIE_STATES no longer takes
            # the shares of the starts after it (it took 20,000 states and failed; a start
            # that needs 1,000 was then left to a draw)
            share = FIRST_SEARCH
            tried = found = 0

            def budget() -> int:  # what the next search may visit: its share, while it lasts
                return min(share, SCORE_STATES - spent[0])
            while pending and enumerate_episodes and spent[0] < SCORE_STATES:
                left = []
                for s in pending:
                    if tried >= HOPELESS[0] and found * HOPELESS[1] < tried:
                        left.append(s)  # (the searches mostly fail: a tree far from trained)
                        continue
                    tried += 1
                    v = merged_episode(tree, world, model, nodes, s, budget(), spent=spent) \
                        if budget() > 0 else None
                    if v is None and prove and budget() > 0:  # still too many: every way
                        if proof is None:  # optimal, if it can be proved
                            proof = _Proof(table, horizon)
                        if proof.start(tree, world, model, nodes, s, budget(), spent):
                            v = proof.value(s)
                    if v is None:
                        left.append(s)
                    else:
                        found += 1
                        leaves[s] = [(1.0, v)]
                pending = left
                if share >= TIE_STATES:
                    break
                share = min(TIE_STATES, share * 4)
            for s in pending:  # one run, its ties drawn (and counted)
                count = _TieCount()
                with _ties_broken_by(nodes, count):
                    leaves[s] = [(1.0, one(s))]
                sampled += count.n > 0
            for s in starts:
                total += table.isd[s] * sum(p * v for p, v in leaves[s])
                stuck_at += bool(stuck[s])
            return {"return": total, "how": "every start state run", "markov": True,
                    "stuck": stuck_at, "sampled": sampled}
        pi, sampled = probe_policy(tree, layout, range(table.n_states))
        value = table.evaluate(pi, horizon)  # (a state where it takes no action: a row of
        model = _ModelEnv(env, horizon, np.random.default_rng(12345))  # zeros, nothing more)
        rng = np.random.default_rng(2)
        starts = [int(rng.choice(table.n_states, p=table.isd)) for _ in range(5)]
        markov = _follows(tree, GymWorld(layout, model), starts, lambda o: _support(pi[o]),
                          model.start)
        return {"return": value, "how": "the policy read state by state, evaluated on P",
                "markov": markov, "stuck": int((pi.sum(axis=1) < 1 - 1e-12).sum()),
                "sampled": sampled}


def sampled_return(tree: Any, env: Any, layout: Layout, seeds: list[int]) -> dict:
    """An environment with no transition table (CartPole...): the frozen greedy tree's mean
    return over the seeded episodes ``seeds``, and its standard error. Not exact: the report
    says so, and there is no optimum to reach."""
    with frozen(tree):
        world = GymWorld(layout, env)
        stuck: list = []
        rets = [run_episode(tree, world, seed, stuck=stuck) for seed in seeds]
    se = statistics.stdev(rets) / len(rets) ** 0.5 if len(rets) > 1 else 0.0
    return {"return": statistics.fmean(rets), "se": se, "how": f"mean of {len(rets)} episodes",
            "markov": None, "stuck": len(stuck), "sampled": 0}


@dataclass
class GymSettings:
    env: str
    tree: str
    episodes: int = 1000
    trials: int = 5
    seed: int = 0
    eval_every: int = 50
    baseline: str | None = None  # "flat-q"
    flat_episodes: int | None = None  # the baseline's episodes (default: ``episodes``)
    #: an environment with no transition table to score on (CartPole...): a greedy return is
    #: the mean over this many seeded episodes, the same seeds at every checkpoint of a trial
    eval_episodes: int = 100
    overrides: dict = field(default_factory=dict)  # node properties by title or id

    def check(self) -> None:
        for key in ("episodes", "trials", "eval_every", "flat_episodes", "eval_episodes"):
            if getattr(self, key) is not None and getattr(self, key) < 1:
                raise ConfigError(f"{key} must be ≥ 1, got {getattr(self, key)}")
        if self.baseline not in (None, "flat-q"):
            raise ConfigError(f"baseline must be 'flat-q' or absent, got {self.baseline!r}")


class _Suboptimal(Exception):
    pass


#: the states the first tick-by-tick search of a start may visit (then 4 times more, up to
#: TIE_STATES, for the starts that needed more, while SCORE_STATES lasts)
FIRST_SEARCH = 1_250

#: once (n, k): n first searches are made and fewer than 1 in k found the start's value, the
#: other starts are drawn (a tree that has learnt little wanders: its searches fail, and
#: each failure costs its whole share)
HOPELESS = (8, 4)

#: the most Q* values by steps left (horizon × states × actions) a proof keeps (160 MB)
PROOF_CELLS = 20_000_000


class _Proof:
    """Optimality proofs from single start states of a deterministic environment: a return
    within the horizon is the optimum exactly when no step loses against it (its advantage,
    r + V*(s') - V*(s) with the steps left, is 0), so a search of every way the frozen tree's
    ties break (``merged_episode``) can end at the first step that loses."""

    def __init__(self, table: Table, horizon: int) -> None:
        self.horizon = horizon
        self.q = table.q_by_steps_left(horizon)  # q[h]: h + 1 steps left
        self.v = self.q.max(axis=2)
        self.tol = OPTIMAL_TOL * max(1.0, float(np.abs(self.v[-1]).max()))

    @staticmethod
    def fits(table: Table, horizon: int) -> bool:
        """Does Q* by the steps left fit (else no proof: the full exact score instead)?"""
        return horizon * table.n_states * table.n_actions <= PROOF_CELLS

    def check(self, s: int, t: int, a: Any) -> None:
        h = self.horizon - t
        v = self.v
        if a is None:  # stuck: the episode's scoring ends here, with nothing more to gain
            if h > 0 and abs(v[h - 1, s]) > self.tol:
                raise _Suboptimal
            return
        if h <= 0 or self.q[h - 1, s, a] < v[h - 1, s] - self.tol:
            raise _Suboptimal

    def value(self, s: int) -> float:
        """The optimum from ``s``: the start's exact score once it is proved."""
        return float(self.v[-1, s])

    def start(self, tree: Any, world: GymWorld, model: Any, nodes: list, s: int,
              budget: int = TIE_STATES, spent: list | None = None) -> bool | None:
        """Does the frozen tree step optimally from ``s``, every way? None past ``budget``."""
        try:
            v = merged_episode(tree, world, model, nodes, s, budget, self.check, spent)
        except _Suboptimal:
            return False
        return None if v is None else True


def proves_optimal(tree: Any, env: Any, layout: Layout, table: Table,
                   budget: int = TIE_STATES) -> bool | None:
    """Does the frozen tree take an optimal action at every step of every episode, every tie
    broken every way, from every start of a deterministic environment? Then its exact
    return is the optimum (``_Proof``). False at the first step that loses; None when a start
    needs more than ``budget`` states (a proof along optimal paths rarely does), or Q* by the
    steps left is too big to keep."""
    horizon = layout.max_steps
    if not _Proof.fits(table, horizon):
        return None
    proof = _Proof(table, horizon)
    model = _ModelEnv(env, horizon)
    world = GymWorld(layout, model)
    nodes = learning_nodes(tree)
    with frozen(tree):
        for s in table.starts():
            ok = proof.start(tree, world, model, nodes, int(s), budget)
            if not ok:
                return ok
    return True


def checkpoint_score(tree: Any, env: Any, layout: Layout, table: Any,
                     optimum: float | None) -> tuple[float, bool, bool]:
    """A curve checkpoint's score; whether it is optimal, exactly; and whether the score reads
    as the optimum without being it, or without that being known: some start's ties had too
    many ways to break them all, and its part of the score is one draw of them.

    In a deterministic environment the starts first run once each, their ties drawn: cheap,
    and enough where that falls short of the optimum, since every way of breaking the ties
    scores at most the optimum, so one way below it puts the expectation below it too. Where
    the draw reaches the optimum, ``proves_optimal`` follows every way, and is cheap where the
    tree is optimal (it follows optimal steps only); where it finds a way that loses, the score
    is ``exact_return``'s. A stochastic environment's probed policy breaks every tie every way
    at each checkpoint. So "episodes until optimal" is exact."""
    if not isinstance(table, Table) or not table.deterministic or optimum is None:
        r = exact_return(tree, env, layout, table)
        drawn = r.get("sampled", 0) > 0
        ok = optimum is not None and is_optimal(r["return"], optimum)
        return r["return"], ok and not drawn, ok and drawn
    drawn_score = exact_return(tree, env, layout, table, enumerate_episodes=False)["return"]
    if not is_optimal(drawn_score, optimum):
        return drawn_score, False, False
    proof = proves_optimal(tree, env, layout, table)
    if proof:
        return optimum, True, False
    r = exact_return(tree, env, layout, table, prove=proof is False)  # (None: it gave up)
    reads = is_optimal(r["return"], optimum)  # (with some starts drawn it may read so)
    ok = reads and not r["sampled"] and proof is None  # (False: a way loses somewhere)
    return r["return"], ok, reads and not ok


def policy_key(nodes: list) -> tuple:
    """What a frozen tree's behaviour depends on: each learning node's greedy choices (the
    choices tied at its best Q-value; with an action mask, the order of its values) in each
    state it has values for. Two checkpoints with
    the same key score the same, exactly (the composite's values, for one, keep moving while
    its choices stay)."""
    out = []
    for n in nodes:
        rows = []
        masked = bool(getattr(n, "allowed", ""))  # (a learning action with an action mask)
        for s, row in n.q.items():
            if masked:  # (its best allowed choice depends on the whole order of the values)
                order = sorted(set(row))
                rows.append((s, tuple(order.index(x) for x in row)))
                continue
            best = max(row)
            rows.append((s, tuple(i for i, x in enumerate(row) if x == best)))
        out.append((n.id, n.q0, frozenset(rows)))
    return tuple(out)


def is_optimal(ret: float, optimum: float) -> bool:
    """Is a score the optimum (to rounding)?"""
    return abs(ret - optimum) <= OPTIMAL_TOL * max(1.0, abs(optimum))


def _checkpoints(episodes: int, every: int) -> list[int]:
    marks = list(range(every, episodes + 1, every))
    if not marks or marks[-1] != episodes:
        marks.append(episodes)
    return marks


def _first_optimal(curve: list[tuple[int, float]], optimum: float,
                   not_optimal: Any = ()) -> int | None:
    """The first checkpoint whose score is the optimum, leaving out those ``not_optimal``
    says are not (a score holding a draw of the ties may be a lucky one)."""
    for ep, ret in curve:
        if is_optimal(ret, optimum) and ep not in not_optimal:
            return ep
    return None


_STATIONARY: dict[tuple[str, int], float] = {}


def _best_stationary(env: str, table: Table, horizon: int) -> float:
    """``Table.best_stationary``'s value, searched once per environment and process."""
    key = (env, horizon)
    v = _STATIONARY.get(key)
    if v is None:
        v = _STATIONARY[key] = table.best_stationary(horizon)[0]
    return v


class _Traced:
    """A session that ticks the learning episodes with each tick's line written to a trace
    (``b3py trials --trace-trial N``), each episode's end a closed line."""

    def __init__(self, tree: Any, bb: Blackboard, fh: Any, file: str | None) -> None:
        from b3py.traces.trace import Tracer, TraceWriter
        self.tree, self.bb = tree, bb
        self.tracer = Tracer()
        tree.trace(self.tracer)
        self.writer = TraceWriter(fh, tree, bb, file)
        self.n = 0

    def tick(self, world: Any) -> Any:
        self.n += 1
        status = self.tree.tick(world, self.bb)
        self.writer.write(self.n, status, self.tracer)
        return status

    def close(self, world: Any, bb: Any) -> None:
        self.tree.close(world, bb)
        self.n += 1
        self.writer.write(self.n, None, self.tracer, closed=True)



def trace_trial(settings: GymSettings, index: int, out: Any, data: Any = None) -> Any:
    """Run trial ``index`` again with the trace of its learning episodes written to
    ``out/trace-trial-NNN.jsonl`` (atomically): the same trial as in the report, decision for
    decision (the scores tick an untraced tree). Returns the path."""
    from pathlib import Path

    from b3py.base.atomic import atomic_path
    if data is None:
        data, _ = prepare(settings)
    path = Path(out) / f"trace-trial-{index:03d}.jsonl"
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        run_trial(settings, index, data,
                  ticker=lambda tree, bb: _Traced(tree, bb, fh, settings.tree))
    return path


def run_trial(settings: GymSettings, index: int, data: Any, ticker: Any = None) -> dict:
    """One trial; ``ticker(tree, blackboard)``: the session that ticks the learning episodes
    (``b3py trials --debug``, ``--trace-trial``; the exact scores tick the tree itself)."""
    spec = EnvSpec.parse(settings.env)
    env = spec.make()
    layout = Layout(spec, env)
    table = as_table(env)
    ss = np.random.SeedSequence(settings.seed, spawn_key=(index,))
    ep_ss, tree_ss, flat_ss = ss.spawn(3)
    flat_n = settings.flat_episodes or settings.episodes
    # the episode seeds, the same for both arms (the baseline may run more episodes)
    seeds = [int(x) for x in ep_ss.generate_state(max(settings.episodes, flat_n), np.uint32)]
    tree = load(data, seed=tree_ss, file=settings.tree, warn=False)
    world = GymWorld(layout, env)
    bb = Blackboard()
    session = ticker(tree, bb) if ticker is not None else None
    marks = _checkpoints(settings.episodes, settings.eval_every)
    optimum = table.optimum(layout.max_steps) if table is not None else None
    eval_seeds = None if table is not None else [  # (a fourth stream: the others unchanged)
        int(x) for x in ss.spawn(1)[0].generate_state(settings.eval_episodes, np.uint32)]
    out: dict[str, Any] = {"trial": index}
    if isinstance(table, Table):  # the best stationary policy found, within the time limit
        out["stationary"] = _best_stationary(settings.env, table, layout.max_steps)
    curve: list[tuple[int, float]] = []
    not_optimal: set[int] = set()  # checkpoints not optimal, exactly
    nodes = learning_nodes(tree)
    proved: list = [None]  # the policy_key of the last checkpoint proved optimal
    undecided_at = 0  # checkpoints of those whose score reads as the optimum (a draw in it)
    returns = []
    steps = 0
    t0 = time.process_time()
    for e, seed in enumerate(seeds[:settings.episodes], 1):
        returns.append(run_episode(tree, world, seed, bb, session=session))
        steps += world.steps
        if e not in marks or e == settings.episodes:  # (the end is scored below)
            continue
        if table is None:
            curve.append((e, sampled_return(tree, env, layout, eval_seeds)["return"]))
        else:
            key = policy_key(nodes) if optimum is not None else None
            if key is not None and key == proved[0]:  # the same greedy policy, proved optimal
                score, ok, undecided = optimum, True, False
            else:
                score, ok, undecided = checkpoint_score(tree, env, layout, table, optimum)
                proved[0] = key if ok else None
            curve.append((e, score))
            if not ok:
                not_optimal.add(e)
            undecided_at += undecided
    final = exact_return(tree, env, layout, table) if table is not None else \
        sampled_return(tree, env, layout, eval_seeds)
    if settings.episodes in marks:
        curve.append((settings.episodes, final["return"]))
        if final.get("sampled"):
            not_optimal.add(settings.episodes)
    out["tree"] = {"curve": curve, "returns": returns, "steps": steps, "illegal": world.illegal,
                   "final": final["return"], "markov": final["markov"],
                   **({"final_se": final["se"]} if "se" in final else {}),
                   "tie_draws": final.get("sampled", 0),
                   "checkpoint_draws": undecided_at,
                   "first_optimal": _first_optimal(curve, optimum, not_optimal)
                   if optimum is not None else None, "cpu": time.process_time() - t0}
    from b3py.learning.qtable import to_document
    out["qtable"] = to_document(tree)  # (what the trial learned: qtables/trial-NNN.json)
    if settings.baseline == "flat-q":
        out["flat"] = _flat_trial(tree, env, table, layout, seeds[:flat_n],
                                  _checkpoints(flat_n, settings.eval_every), flat_ss, optimum)
    out["optimum"] = optimum
    out["scoring"] = "exact" if table is not None else "sampled"
    out["deterministic"] = isinstance(table, Table) and table.deterministic
    return out


def flat_fits(env: Any, table: Any = False) -> bool:
    """Can flat Q-learning (``--baseline flat-q``) learn a table over the environment's
    observations: a discrete observation space, or a table of its own (Blackjack's)?
    ``table``: ``as_table(env)`` when the caller has it."""
    from gymnasium import spaces
    if table is False:
        table = as_table(env)
    return table is not None or isinstance(env.observation_space, spaces.Discrete)


def _flat_trial(tree: Any, env: Any, table: Table | None, layout: Layout, seeds: list[int],
                marks: list[int], flat_ss: Any, optimum: float | None) -> dict:
    nodes = learning_nodes(tree)
    ref = next((n for n in nodes if isinstance(n, LearningAction)), nodes[0] if nodes else None)
    if ref is None:
        raise ConfigError("--baseline flat-q takes α, γ and ε from the tree's learning nodes: "
                          "the tree has none")
    from b3py.runs.gym.blackjack import Score
    if not flat_fits(env, table):
        raise ConfigError(f"--baseline flat-q learns a table over the observation: "
                          f"{env.observation_space} is not one discrete space")
    n_states = table.n_states if table is not None else int(env.observation_space.n)
    key: Any = int
    if isinstance(table, Score):
        index = table.index

        def key(o: Any) -> int:
            return index[(int(o[0]), int(o[1]), int(o[2]))]
    agent = FlatQ(n_states, int(env.action_space.n), ref.alpha, ref.gamma, ref.epsilon, flat_ss,
                  key, ref.alphaSchedule, ref.alphaMin, ref.alphaPower)
    counter: dict[str, Any] = {"max_steps": layout.max_steps}
    curve, returns = [], []
    t0 = time.process_time()
    for e, seed in enumerate(seeds, 1):
        returns.append(agent.episode(env, seed, counter))
        if table is not None and e in marks:
            curve.append((e, table.evaluate_q(agent.q) if isinstance(table, Score) else
                          table.evaluate(greedy_policy(agent.q), layout.max_steps)))
    return {"curve": curve, "returns": returns, "steps": counter.get("steps", 0),
            "illegal": counter.get("minus_ten", 0) if layout.spec.family == "Taxi" else 0,
            "final": curve[-1][1] if curve else None,
            "first_optimal": _first_optimal(curve, optimum) if optimum is not None else None,
            "alpha": ref.alpha, "alphaSchedule": ref.alphaSchedule, "alphaMin": ref.alphaMin,
            "alphaPower": ref.alphaPower,
            "gamma": ref.gamma, "epsilon": ref.epsilon,
            "cpu": time.process_time() - t0}


def prepare(settings: GymSettings) -> tuple[Any, list]:
    """The tree's data with the overrides applied, and its load warnings (for the caller to
    show: not as Python warnings); every problem of the settings, the tree and the
    environment found before the first trial."""
    settings.check()
    from b3py.classic.loader import read_document
    data = read_document(settings.tree).data
    if settings.overrides:
        from b3py.runs.trials import apply_overrides
        data = apply_overrides(data, settings.overrides, settings.tree, registry())
    tree = load(data, file=settings.tree, warn=False)
    EnvSpec.parse(settings.env).make()
    return data, list(tree.warnings)


def _job(args: tuple) -> dict:
    settings, index, data = args
    return run_trial(settings, index, data)


def run(settings: GymSettings, progress: Any = None, jobs: int = 1,
        cluster: str | None = None, warned: Any = None) -> dict:
    """Every trial; the summary the report shows. The trials run here, in ``jobs`` local
    worker processes or on the Dask scheduler ``cluster`` (``b3py.runs.pool``): the results
    are the same whatever runs them, since a trial's draws come from its seed and index.
    KeyboardInterrupt stops the run; the finished trials are kept and ``interrupted`` is set."""
    from b3py.runs.pool import Pool
    data, warnings = prepare(settings)
    if warned is not None:
        warned(warnings)
    spec = EnvSpec.parse(settings.env)
    done: dict[int, dict] = {}
    interrupted = False
    try:
        with Pool.open(jobs, cluster) as where:
            for i, r in where.run(_job, [(settings, i, data) for i in range(settings.trials)]):
                done[i] = r
                if progress is not None:
                    progress(1)
    except KeyboardInterrupt:  # (Ctrl-C: the finished trials are kept)
        interrupted = True
    results = [done[i] for i in sorted(done)]
    return {"settings": settings.__dict__, "env": str(spec), "results": results,
            "optimum": results[0]["optimum"] if results else None, "interrupted": interrupted}
