"""A plain-Python stand-in of the shipped FrozenLake 8×8 tree's Q-learning, to search its
settings on training seeds fast (about 40 s for 20 trials of 10,000 episodes, against some 5
minutes for ``b3py trials``).

It is the same learning rule as the tree's one learning action (episodic false, ε-greedy with
ties broken at random, a constant step size or 1/visits down to a floor), stepping the
environment's own transition table with its own generator, so its numbers are statistically
the tree's, not draw for draw. Each trial's greedy policy is scored exactly within the 200-step
limit (``Table.evaluate``). The shipped settings (docs/benchmarks.md) were chosen with it on
training seeds 0-19, then checked with ``b3py trials`` on training seed 0; the benchmark seed
1000 was never used for the choice.

    .venv/bin/python tools/frozenlake_standin.py --alpha-min 0.03 --epsilon 0.5 --seeds 0 20
    .venv/bin/python tools/frozenlake_standin.py --schedule constant --alpha 0.05 --epsilon 0.2
    .venv/bin/python tools/frozenlake_standin.py --safe-moves   # only moves that cannot slip
                                                                # into a hole (none better)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from b3py.runs.gym.envs import EnvSpec, transitions  # noqa: E402
from b3py.runs.gym.exact import Table, greedy_policy  # noqa: E402


def trial(P: dict, n_states: int, n_actions: int, moves: list[list[int]], seed: int,
          episodes: int, alpha: float, schedule: str, alpha_min: float, gamma: float,
          epsilon: float, horizon: int, decay: float = 0.0, floor: float = 0.0,
          power: float = 1.0) -> np.ndarray:
    """One trial's Q-table after ``episodes`` episodes from state 0 (``decay``: ε falls by
    that much a decision down to ``floor``, the node's linear schedule)."""
    rng = np.random.default_rng(seed)
    rand, ints = rng.random, rng.integers
    q = [[0.0] * n_actions for _ in range(n_states)]
    visits = [[0] * n_actions for _ in range(n_states)]
    decisions = 0
    for _ in range(episodes):
        s = 0
        for _t in range(horizon):
            m = moves[s]
            e = epsilon - decay * decisions if decay else epsilon
            decisions += 1
            if rand() < (e if e > floor else floor):
                a = m[int(ints(len(m)))]
            else:
                row = q[s]
                best = max(row[x] for x in m)
                ties = [x for x in m if row[x] == best]
                a = ties[int(ints(len(ties)))] if len(ties) > 1 else ties[0]
            u, c = rand(), 0.0
            for outcome in P[s][a]:  # (p, next state, reward, terminated)
                c += outcome[0]
                if u < c:
                    break
            _p, s2, r, done = outcome
            if schedule == "visits":
                visits[s][a] += 1
                step = max(visits[s][a] ** -power, alpha_min)
            else:
                step = alpha
            target = r if done else r + gamma * max(q[s2][x] for x in moves[s2])
            q[s][a] += step * (target - q[s][a])
            s = s2
            if done:
                break
    out = np.array(q)
    for s in range(n_states):  # (a move left out is never the greedy one)
        out[s, [a for a in range(n_actions) if a not in moves[s]]] = -np.inf
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="FrozenLake8x8-v1")
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--seeds", type=int, nargs=2, default=(0, 20), metavar=("FIRST", "N"))
    ap.add_argument("--schedule", choices=("constant", "visits"), default="visits")
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--alpha-min", type=float, default=0.03)
    ap.add_argument("--gamma", type=float, default=0.999)
    ap.add_argument("--epsilon", type=float, default=0.5)
    ap.add_argument("--epsilon-decay", type=float, default=0.0,
                    help="ε falls by this much a decision (the linear schedule)")
    ap.add_argument("--epsilon-min", type=float, default=0.0)
    ap.add_argument("--power", type=float, default=1.0,
                    help="the visits schedule's step size: visits ** -power (1: 1/visits)")
    ap.add_argument("--safe-moves", action="store_true",
                    help="in each cell only the moves none of whose slips ends in a hole")
    a = ap.parse_args()
    env = EnvSpec.parse(a.env).make()
    table = Table(transitions(env))
    horizon = env.spec.max_episode_steps
    P, desc = env.unwrapped.P, env.unwrapped.desc.astype(str)
    n_s, n_a = table.n_states, table.n_actions
    holes = {s for s in range(n_s) if desc.flat[s] == "H"}
    moves = [list(range(n_a)) for _ in range(n_s)]
    if a.safe_moves:
        for s in range(n_s):
            safe = [m for m in range(n_a) if all(s2 not in holes for p, s2, _r, _d in P[s][m]
                                                  if p > 0)]
            moves[s] = safe or moves[s]
    t0 = time.perf_counter()
    first, n = a.seeds
    scores = np.array([table.evaluate(greedy_policy(trial(
        P, n_s, n_a, moves, seed, a.episodes, a.alpha, a.schedule, a.alpha_min, a.gamma,
        a.epsilon, horizon, a.epsilon_decay, a.epsilon_min, a.power)), horizon)
        for seed in range(first, first + n)])
    print(f"{a.env} {a.schedule}{f' ^{a.power:g}' if a.power != 1 else ''} α {a.alpha:g} "
          f"(floor {a.alpha_min:g}) γ {a.gamma:g} "
          f"ε {a.epsilon:g}"
          + (f" (−{a.epsilon_decay:g} a decision, floor {a.epsilon_min:g})"
             if a.epsilon_decay else "")
          + f"{' safe moves' if a.safe_moves else ''}, seeds {first}-"
          f"{first + n - 1}: mean {scores.mean():.4f}, min {scores.min():.4f}, "
          f"≥ 0.88: {(scores >= 0.88).sum()} of {n}  ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
