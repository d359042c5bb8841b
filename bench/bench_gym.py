"""One environment step through a b3py tree against a plain Python tabular Q-learning loop on
the same Gymnasium environment, side by side (b3py[gym]).

Run from the repository root:  .venv/bin/python bench/bench_gym.py [--episodes N] [--rounds R]
[--floor]

Each row trains from scratch for N episodes (the same episode seeds for both) and reports the
microseconds per environment step, best of R rounds; the environment's own step (Gymnasium's
wrappers included) is timed alone too, so the cost of learning on top of it shows. The last
column is the same tree as ``b3py.gym.Agent`` in a loop of the user's own.
"""

from __future__ import annotations

import argparse
import random
import time
from pathlib import Path

import gymnasium as gym

import b3py
from b3py.core.blackboard import Blackboard
from b3py.runs.gym.envs import EnvSpec, Layout
from b3py.runs.gym.training import run_episode
from b3py.runs.gym.world import GymWorld

TREES = Path(__file__).resolve().parent.parent / "trees"
ROWS = [("CliffWalking-v1", "cliffwalking.json"), ("FrozenLake-v1", "frozenlake.json"),
        ("Taxi-v4", "taxi-maxq.json")]


def plain_q(env_id: str, episodes: int, alpha: float, gamma: float, epsilon: float,
            env=None) -> float:
    """The loop everyone writes: a list of lists, random.random, max over a row (``env``: the
    environment stepped, default the registered one)."""
    env = env or gym.make(env_id)
    n_a = env.action_space.n
    q = [[0.0] * n_a for _ in range(env.observation_space.n)]
    rnd = random.Random(0)
    steps = 0
    t0 = time.perf_counter()
    for e in range(episodes):
        s, _ = env.reset(seed=e)
        while True:
            row = q[s]
            if rnd.random() < epsilon:
                a = rnd.randrange(n_a)
            else:
                best = max(row)
                ties = [i for i, v in enumerate(row) if v == best]
                a = ties[0] if len(ties) == 1 else ties[rnd.randrange(len(ties))]
            s2, r, term, trunc, _ = env.step(a)
            row[a] += alpha * ((r if term else r + gamma * max(q[s2])) - row[a])
            s = s2
            steps += 1
            if term or trunc:
                break
    return (time.perf_counter() - t0) / steps * 1e6


def env_only(env_id: str, episodes: int, env=None) -> float:
    env = env or gym.make(env_id)
    rnd = random.Random(0)
    n_a = env.action_space.n
    steps = 0
    t0 = time.perf_counter()
    for e in range(episodes):
        env.reset(seed=e)
        while True:
            _, _, term, trunc, _ = env.step(rnd.randrange(n_a))
            steps += 1
            if term or trunc:
                break
    return (time.perf_counter() - t0) / steps * 1e6


def tree_steps(env_id: str, tree_file: str, episodes: int, env=None) -> float:
    spec = EnvSpec.parse(env_id)
    layout = Layout(spec, spec.make())  # (the names of the registered environment's parts)
    env = env or spec.make()
    warm = b3py.gym.load(TREES / tree_file, seed=1)  # b3py makes its tick code on first use
    run_episode(warm, GymWorld(layout, env), 0)
    tree = b3py.gym.load(TREES / tree_file, seed=0)
    world = GymWorld(layout, env)
    bb = Blackboard()
    steps = 0
    t0 = time.perf_counter()
    for e in range(episodes):
        run_episode(tree, world, e, bb)
        steps += world.steps
    return (time.perf_counter() - t0) / steps * 1e6


def agent_steps(env_id: str, tree_file: str, episodes: int) -> float:
    """µs per step of ``b3py.gym.Agent`` in a loop of the user's own (the environment stepped
    by the loop, the tree's tick held at its step in a greenlet), the same episodes."""
    env = gym.make(env_id)
    warm = b3py.gym.Agent(b3py.gym.load(TREES / tree_file), env, seed=1)
    obs, _ = env.reset(seed=0)
    warm.reset(obs)
    warm.act(obs)
    warm.close()
    agent = b3py.gym.Agent(b3py.gym.load(TREES / tree_file), env, seed=0)
    steps = 0
    t0 = time.perf_counter()
    for e in range(episodes):
        obs, _ = env.reset(seed=e)
        agent.reset(obs)
        while True:
            obs, r, term, trunc, _ = env.step(agent.act(obs))
            agent.observe(r, term, trunc, obs)
            steps += 1
            if term or trunc:
                break
    return (time.perf_counter() - t0) / steps * 1e6


class StubWalk:
    """A stand-in for CliffWalking that costs almost nothing a step (48 states, 60 steps an
    episode, a deterministic walk): what is left is the learner's own cost."""

    def __init__(self) -> None:
        self.s, self.t = 36, 0
        self.action_space = gym.spaces.Discrete(4)
        self.observation_space = gym.spaces.Discrete(48)
        self.spec, self.unwrapped = None, self

    def reset(self, seed=None):
        self.s, self.t = 36, 0
        return 36, {}

    def step(self, a):
        self.t += 1
        self.s = (self.s + a + 1) % 48
        return self.s, -1.0, self.t >= 60, False, {}


def floor(episodes: int) -> dict[str, float]:
    """µs a step on the stand-in: its step alone, the plain loop, the learning action's own
    work written out by hand on the same GymWorld and the draws of a numpy Generator read
    ahead as the node reads them (no tree), and the tree (CliffWalking's tree and settings)."""
    import numpy as np

    from b3py.learning.draws import Draws
    env_id, stub = "CliffWalking-v1", StubWalk()
    out = {"stand-in step alone": env_only(env_id, episodes, stub),
           "plain Q loop": plain_q(env_id, episodes, 1.0, 1.0, 0.1, stub)}
    spec = EnvSpec.parse(env_id)
    layout = Layout(spec, spec.make())
    names = layout.actions
    world, qd, rng = GymWorld(layout, stub), {}, Draws(np.random.default_rng(0))
    t0, n = time.perf_counter(), 0
    for _ in range(episodes):
        world.reset(None)
        while not world.done:
            world.begin_tick()
            world.reward()  # (rule 4: what came before the choice is dropped)
            s = (world.row, world.col)
            row = qd.get(s) or qd.setdefault(s, [0.0] * 4)
            if rng.random() < 0.1:
                a = rng.integers(4)
            else:
                best = max(row)
                ties = [i for i, v in enumerate(row) if v == best]
                a = ties[0] if len(ties) == 1 else ties[rng.integers(len(ties))]
            world.step(names[a])
            r = world.reward()
            s2 = (world.row, world.col)
            nxt = qd.get(s2) or qd.setdefault(s2, [0.0] * 4)
            row[a] += (r + max(nxt)) - row[a]
        n += world.steps
    out["the node's work by hand"] = (time.perf_counter() - t0) / n * 1e6
    out["b3py tree"] = tree_steps(env_id, "cliffwalking.json", episodes, stub)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--floor", action="store_true",
                    help="on a stand-in environment that costs almost nothing a step: the plain "
                    "loop, the learning action's work by hand and the tree")
    args = ap.parse_args()
    if args.floor:
        best: dict[str, float] = {}
        for _ in range(args.rounds):
            for k, v in floor(args.episodes).items():
                best[k] = min(best.get(k, 1e9), v)
        print(f"µs per step on a stand-in environment, best of {args.rounds} rounds of "
              f"{args.episodes} episodes (CliffWalking's tree and settings)")
        for k, v in best.items():
            print(f"  {k:<26}{v:6.2f}")
        return
    print(f"µs per environment step, best of {args.rounds} rounds of {args.episodes} episodes")
    print(f"{'environment':<18}{'env.step alone':>16}{'plain Q loop':>14}{'b3py tree':>12}"
          f"{'tree ÷ plain':>14}{'Agent loop':>12}")
    for env_id, tree_file in ROWS:
        tree = b3py.gym.load(TREES / tree_file)
        first = next(n for n in b3py.learning.learning_nodes(tree)
                     if isinstance(n, b3py.LearningAction))
        best = {"env": 1e9, "plain": 1e9, "tree": 1e9, "agent": 1e9}
        for _ in range(args.rounds):  # interleaved: the machine's load hits all alike
            best["env"] = min(best["env"], env_only(env_id, args.episodes))
            best["plain"] = min(best["plain"], plain_q(env_id, args.episodes, first.alpha,
                                                       first.gamma, first.epsilon))
            best["tree"] = min(best["tree"], tree_steps(env_id, tree_file, args.episodes))
            best["agent"] = min(best["agent"], agent_steps(env_id, tree_file, args.episodes))
        print(f"{env_id:<18}{best['env']:>16.1f}{best['plain']:>14.1f}{best['tree']:>12.1f}"
              f"{best['tree'] / best['plain']:>13.2f}×{best['agent']:>12.1f}")


if __name__ == "__main__":
    main()
