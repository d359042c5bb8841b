"""Trials of a tree in a Gymnasium environment, scored exactly, beside flat Q-learning.

A trial trains the tree for ``episodes`` episodes (one tick is one environment step) and, every
``eval_every`` episodes and at the end, scores the frozen greedy tree exactly (``exact``): in a
deterministic environment by running it from every start state, in a stochastic one by reading
its policy state by state and evaluating that policy on the transition table. Trial i's
randomness comes from ``SeedSequence(seed, spawn_key=(i,))`` alone: the episode seeds (shared by
the tree and the flat baseline), the tree's learning nodes and the baseline's generator.
"""

from __future__ import annotations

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
from b3py.runs.gym.world import GymWorld

#: ticks in a row without an environment step before a trial stops with an error
IDLE_TICKS = 1000
#: ... before a frozen tree being scored counts as stuck there (greedy and learning nothing,
#: it loops for ever; only tie-breaking draws could get it out, at 2^-100 odds or less)
FROZEN_IDLE = 100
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
    try:
        for n in nodes:
            n.frozen = True
            n.listeners.clear()
        yield
    finally:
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
    ticker = tree if session is None else None
    while not world.done:
        world.begin_tick()
        if ticker is not None:
            ticker.tick(world, bb)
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


def probe_policy(tree: Any, layout: Layout, observations: Any) -> np.ndarray:
    """The frozen tree's action at each observation, read by ticking a fresh agent once there
    (more ticks while it takes none); -1 where it takes none in FROZEN_IDLE ticks."""
    world = GymWorld(layout)
    obs = list(observations)
    out = np.full(len(obs), -1, np.int64)
    for s, o in enumerate(obs):
        world.show(o)
        bb = Blackboard()
        for _ in range(FROZEN_IDLE):
            world.begin_tick()
            tree.tick(world, bb)
            if world.chosen is not None:
                out[s] = world.chosen
                break
        tree.close(world, bb)
    return out


def _follows(tree: Any, world: GymWorld, starts: list, policy: Any, start: Any = None) -> bool:
    """Does the frozen tree, run for an episode from each start (a reset seed, or a state given
    to ``start``), take ``policy``'s action at every observation? (Is the read policy its own?)
    Where it takes no action for FROZEN_IDLE ticks in a row the episode ends (greedy and
    learning nothing, it would tick there for ever): the same as the read policy if that has
    no action there either (None or -1)."""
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
                same = world.chosen == policy(o)
                continue
            idle += 1
            if idle >= FROZEN_IDLE:
                p = policy(o)
                same = p is None or p < 0
                break
        tree.close(world, bb)
        if not same:
            return False
    return True


def exact_return(tree: Any, env: Any, layout: Layout, table: Table) -> dict:
    """The frozen greedy tree's expected return, exactly. Deterministic environment: the tree
    runs from every start state (weighted by the start distribution). Stochastic: its policy
    read state by state (``probe_policy``) evaluated on the table; ``markov`` says whether the
    tree's actions in 5 sampled episodes were that policy's."""
    horizon = layout.max_steps
    from b3py.runs.gym.blackjack import Score
    with frozen(tree):
        if isinstance(table, Score):  # Blackjack: its rules, as probabilities
            pi = probe_policy(tree, layout, table.obs)
            acts = {o: int(a) for o, a in zip(table.obs, pi) if a >= 0}
            # the real environment, on seeds apart from training's
            markov = _follows(tree, GymWorld(layout, env), [2 ** 31 + i for i in range(5)],
                              lambda o: acts.get(tuple(int(x) for x in o)))
            return {"return": table.evaluate_actions(acts), "how": "Blackjack's rules as "
                    "probabilities, the policy read state by state", "markov": markov,
                    "stuck": int((pi < 0).sum())}
        if table.deterministic:
            model = _ModelEnv(env, horizon)
            world = GymWorld(layout, model)
            total = 0.0
            stuck: list = []
            for s in table.starts():
                model.start(s)
                total += table.isd[s] * run_episode(tree, world, None, stuck=stuck)
            return {"return": total, "how": "every start state run", "markov": True,
                    "stuck": len(stuck)}
        pi = probe_policy(tree, layout, range(table.n_states))
        acts = np.zeros((table.n_states, table.n_actions))  # a state where it takes no action
        moving = np.flatnonzero(pi >= 0)  # is a row of zeros: nothing more happens there
        acts[moving, pi[moving]] = 1.0
        value = table.evaluate(acts, horizon)
        model = _ModelEnv(env, horizon, np.random.default_rng(12345))
        rng = np.random.default_rng(2)
        starts = [int(rng.choice(table.n_states, p=table.isd)) for _ in range(5)]
        markov = _follows(tree, GymWorld(layout, model), starts, lambda o: pi[o],
                          model.start)
        return {"return": value, "how": "the policy read state by state, evaluated on P",
                "markov": markov, "stuck": int((pi < 0).sum())}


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
    overrides: dict = field(default_factory=dict)  # node properties by title or id

    def check(self) -> None:
        for key in ("episodes", "trials", "eval_every", "flat_episodes"):
            if getattr(self, key) is not None and getattr(self, key) < 1:
                raise ConfigError(f"{key} must be ≥ 1, got {getattr(self, key)}")
        if self.baseline not in (None, "flat-q"):
            raise ConfigError(f"baseline must be 'flat-q' or absent, got {self.baseline!r}")


def _checkpoints(episodes: int, every: int) -> list[int]:
    marks = list(range(every, episodes + 1, every))
    if not marks or marks[-1] != episodes:
        marks.append(episodes)
    return marks


def _first_optimal(curve: list[tuple[int, float]], optimum: float) -> int | None:
    for ep, ret in curve:
        if abs(ret - optimum) <= OPTIMAL_TOL * max(1.0, abs(optimum)):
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


def run_trial(settings: GymSettings, index: int, data: Any, ticker: Any = None) -> dict:
    """One trial; ``ticker(tree, blackboard)``: the session that ticks the learning episodes
    (``b3py trials --debug``; the exact scores tick the tree itself)."""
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
    out: dict[str, Any] = {"trial": index}
    if isinstance(table, Table):  # the best stationary policy found, within the time limit
        out["stationary"] = _best_stationary(settings.env, table, layout.max_steps)
    curve: list[tuple[int, float]] = []
    returns = []
    steps = 0
    t0 = time.process_time()
    for e, seed in enumerate(seeds[:settings.episodes], 1):
        returns.append(run_episode(tree, world, seed, bb, session=session))
        steps += world.steps
        if table is not None and e in marks:
            curve.append((e, exact_return(tree, env, layout, table)["return"]))
    final = exact_return(tree, env, layout, table) if table is not None else None
    out["tree"] = {"curve": curve, "returns": returns, "steps": steps, "illegal": world.illegal,
                   "final": final["return"] if final else None,
                   "markov": final["markov"] if final else None,
                   "first_optimal": _first_optimal(curve, optimum) if optimum is not None
                   else None, "cpu": time.process_time() - t0}
    if settings.baseline == "flat-q":
        out["flat"] = _flat_trial(tree, env, table, layout, seeds[:flat_n],
                                  _checkpoints(flat_n, settings.eval_every), flat_ss, optimum)
    out["optimum"] = optimum
    return out


def _flat_trial(tree: Any, env: Any, table: Table | None, layout: Layout, seeds: list[int],
                marks: list[int], flat_ss: Any, optimum: float | None) -> dict:
    nodes = learning_nodes(tree)
    ref = next((n for n in nodes if isinstance(n, LearningAction)), nodes[0] if nodes else None)
    if ref is None:
        raise ConfigError("--baseline flat-q takes α, γ and ε from the tree's learning nodes: "
                          "the tree has none")
    from gymnasium import spaces

    from b3py.runs.gym.blackjack import Score
    if table is None and not isinstance(env.observation_space, spaces.Discrete):
        raise ConfigError(f"--baseline flat-q learns a table over the observation: "
                          f"{env.observation_space} is not one discrete space")
    n_states = table.n_states if table is not None else int(env.observation_space.n)
    key: Any = int
    if isinstance(table, Score):
        index = table.index

        def key(o: Any) -> int:
            return index[(int(o[0]), int(o[1]), int(o[2]))]
    agent = FlatQ(n_states, int(env.action_space.n), ref.alpha, ref.gamma, ref.epsilon, flat_ss,
                  key, ref.alphaSchedule, ref.alphaMin)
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
            "gamma": ref.gamma, "epsilon": ref.epsilon,
            "cpu": time.process_time() - t0}


def prepare(settings: GymSettings) -> Any:
    """The tree's data with the overrides applied, every problem of the settings, the tree and
    the environment found before the first trial."""
    settings.check()
    from b3py.classic.loader import read_document
    data = read_document(settings.tree).data
    if settings.overrides:
        from b3py.runs.trials import apply_overrides
        data = apply_overrides(data, settings.overrides, settings.tree, registry())
    load(data, file=settings.tree)
    EnvSpec.parse(settings.env).make()
    return data


def _job(args: tuple) -> dict:
    settings, index, data = args
    return run_trial(settings, index, data)


def run(settings: GymSettings, progress: Any = None, jobs: int = 1,
        cluster: str | None = None) -> dict:
    """Every trial; the summary the report shows. The trials run here, in ``jobs`` local
    worker processes or on the Dask scheduler ``cluster`` (``b3py.runs.pool``): the results
    are the same whatever runs them, since a trial's draws come from its seed and index."""
    from b3py.runs.pool import Pool
    data = prepare(settings)
    spec = EnvSpec.parse(settings.env)
    done: dict[int, dict] = {}
    with Pool.open(jobs, cluster) as where:
        for i, r in where.run(_job, [(settings, i, data) for i in range(settings.trials)]):
            done[i] = r
            if progress is not None:
                progress(1)
    results = [done[i] for i in sorted(done)]
    return {"settings": settings.__dict__, "env": str(spec), "results": results,
            "optimum": results[0]["optimum"] if results else None}
