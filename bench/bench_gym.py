"""One environment step through a b3py tree against a plain Python tabular Q-learning loop on
the same Gymnasium environment, side by side (b3py[gym]).

Run from the repository root:  .venv/bin/python bench/bench_gym.py [--episodes N] [--rounds R]

Each row trains from scratch for N episodes (the same episode seeds for both) and reports the
microseconds per environment step, best of R rounds; the environment's own step (Gymnasium's
wrappers included) is timed alone too, so the cost of learning on top of it shows.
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


def plain_q(env_id: str, episodes: int, alpha: float, gamma: float, epsilon: float) -> float:
    """The loop everyone writes: a list of lists, random.random, max over a row."""
    env = gym.make(env_id)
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


def env_only(env_id: str, episodes: int) -> float:
    env = gym.make(env_id)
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


def tree_steps(env_id: str, tree_file: str, episodes: int) -> float:
    spec = EnvSpec.parse(env_id)
    env = spec.make()
    warm = b3py.gym.load(TREES / tree_file, seed=1)  # b3py makes its tick code on first use
    run_episode(warm, GymWorld(Layout(spec, env), env), 0)
    tree = b3py.gym.load(TREES / tree_file, seed=0)
    world = GymWorld(Layout(spec, env), env)
    bb = Blackboard()
    steps = 0
    t0 = time.perf_counter()
    for e in range(episodes):
        run_episode(tree, world, e, bb)
        steps += world.steps
    return (time.perf_counter() - t0) / steps * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    print(f"µs per environment step, best of {args.rounds} rounds of {args.episodes} episodes")
    print(f"{'environment':<18}{'env.step alone':>16}{'plain Q loop':>14}{'b3py tree':>12}"
          f"{'tree ÷ plain':>14}")
    for env_id, tree_file in ROWS:
        tree = b3py.gym.load(TREES / tree_file)
        first = next(n for n in b3py.learning.learning_nodes(tree)
                     if isinstance(n, b3py.LearningAction))
        best = {"env": 1e9, "plain": 1e9, "tree": 1e9}
        for _ in range(args.rounds):  # interleaved: the machine's load hits all alike
            best["env"] = min(best["env"], env_only(env_id, args.episodes))
            best["plain"] = min(best["plain"], plain_q(env_id, args.episodes, first.alpha,
                                                       first.gamma, first.epsilon))
            best["tree"] = min(best["tree"], tree_steps(env_id, tree_file, args.episodes))
        print(f"{env_id:<18}{best['env']:>16.1f}{best['plain']:>14.1f}{best['tree']:>12.1f}"
              f"{best['tree'] / best['plain']:>13.2f}×")


if __name__ == "__main__":
    main()
