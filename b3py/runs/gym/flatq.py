"""The flat baseline: plain tabular Q-learning over the raw observation, with the tree's α, γ
and ε and the same episode seeds, side by side with the tree."""

from __future__ import annotations

from typing import Any

import numpy as np


class FlatQ:
    """Q[obs, action]; ε-greedy with uniform tie-breaking; one seeded Generator."""

    def __init__(self, n_states: int, n_actions: int, alpha: float, gamma: float,
                 epsilon: float, seed: Any, key: Any = int) -> None:
        self.key = key  # observation -> row (Blackjack's tuples have one each)
        self.q = np.zeros((n_states, n_actions))
        self.alpha, self.gamma, self.epsilon = alpha, gamma, epsilon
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
        self.q[s, a] += self.alpha * (target - self.q[s, a])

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
