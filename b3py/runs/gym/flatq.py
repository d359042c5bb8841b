"""The flat baseline: plain tabular Q-learning over the raw observation, with the tree's α (and
its schedule), γ and ε and the same episode seeds, side by side with the tree."""

from __future__ import annotations

from typing import Any

import numpy as np

from b3py.learning.nodes import visits_step


class FlatQ:
    """Q[obs, action]; ε-greedy with uniform tie-breaking; one seeded Generator."""

    def __init__(self, n_states: int, n_actions: int, alpha: float, gamma: float,
                 epsilon: float, seed: Any, key: Any = int, alpha_schedule: str = "constant",
                 alpha_min: float = 0.0, alpha_power: float = 1.0) -> None:
        self.key = key  # observation -> row (Blackjack's tuples have one each)
        self.q = np.zeros((n_states, n_actions))
        self.alpha, self.gamma, self.epsilon = alpha, gamma, epsilon
        # "visits": α = max(alpha_min, 1/visits of (s, a) ** alpha_power), as a learning
        # node's schedule
        self.visits = np.zeros((n_states, n_actions)) if alpha_schedule == "visits" else None
        self.alpha_min = alpha_min
        self.alpha_power = alpha_power
        self.rng = np.random.default_rng(seed)
        self.n_actions = n_actions

    def act(self, s: int) -> int:
        rng = self.rng
        row = self.q[s]
        if self.epsilon > 0 and rng.random() < self.epsilon:
            return int(rng.integers(self.n_actions))
        best = row.max()
        ties = np.flatnonzero(row == best)
        return int(ties[0]) if len(ties) == 1 else int(ties[rng.integers(len(ties))])

    def update(self, s: int, a: int, r: float, s2: int, terminal: bool) -> None:
        target = r if terminal else r + self.gamma * self.q[s2].max()
        alpha = self.alpha
        if self.visits is not None:
            self.visits[s, a] += 1
            alpha = max(self.alpha_min, visits_step(float(self.visits[s, a]), self.alpha_power))
        self.q[s, a] += alpha * (target - self.q[s, a])

    def episode(self, env: Any, seed: int, counter: dict) -> float:
        key = self.key
        s, _ = env.reset(seed=seed)
        total = 0.0
        steps = 0
        while True:
            row = key(s)
            a = self.act(row)
            s2, r, term, trunc, _ = env.step(a)
            r = float(r)
            self.update(row, a, r, 0 if term else key(s2), bool(term))
            total += r
            steps += 1
            if r == -10:
                counter["minus_ten"] = counter.get("minus_ten", 0) + 1
            s = s2
            if term or trunc or steps >= counter.get("max_steps", 10 ** 9):
                break
        counter["steps"] = counter.get("steps", 0) + steps
        return total
