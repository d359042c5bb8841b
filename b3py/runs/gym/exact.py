"""Exact scores on the environment's own transition table (``env.unwrapped.P``): the optimum by
value iteration, and a policy's expected return by the same recursion with the policy fixed,
both over the episode's horizon (the time limit) from the start distribution. No sampling."""

from __future__ import annotations

from typing import Any

import numpy as np


class Table:
    """One environment's transitions as flat arrays (from ``envs.transitions``)."""

    def __init__(self, flat: tuple) -> None:
        (self.s, self.a, self.p, self.s2, self.r, self.term, self.isd, self.n_states,
         self.n_actions) = flat
        self.sa = self.s * self.n_actions + self.a
        self.deterministic = bool(np.all(self.p == 1.0))

    def _backup(self, v: np.ndarray) -> np.ndarray:
        """Q(s, a) = Σ p (r + V(s') unless terminal), as an (S, A) array."""
        q = np.bincount(self.sa, weights=self.p * (self.r + np.where(self.term, 0.0, v[self.s2])),
                        minlength=self.n_states * self.n_actions)
        return q.reshape(self.n_states, self.n_actions)

    def optimum(self, horizon: int) -> float:
        """The best expected return within ``horizon`` steps (a non-stationary policy may
        beat every stationary one when the horizon binds: FrozenLake 8×8)."""
        v = np.zeros(self.n_states)
        for _ in range(horizon):
            v = self._backup(v).max(axis=1)
        return float(self.isd @ v)

    def stationary_optimum(self, tol: float = 1e-12, most: int = 100_000) -> np.ndarray:
        """Q* without a horizon (γ = 1, episodic): the best stationary policy's values."""
        v = np.zeros(self.n_states)
        for _ in range(most):
            q = self._backup(v)
            nv = q.max(axis=1)
            if np.max(np.abs(nv - v)) < tol:
                return q
            v = nv
        return q

    def evaluate(self, policy: np.ndarray, horizon: int) -> float:
        """The expected return of ``policy`` (S × A action probabilities, or S action
        indices) within ``horizon`` steps from the start distribution."""
        pi = np.asarray(policy)
        if pi.ndim == 1:
            onehot = np.zeros((self.n_states, self.n_actions))
            onehot[np.arange(self.n_states), pi] = 1.0
            pi = onehot
        v = np.zeros(self.n_states)
        for _ in range(horizon):
            v = (self._backup(v) * pi).sum(axis=1)
        return float(self.isd @ v)

    def starts(self) -> np.ndarray:
        return np.flatnonzero(self.isd > 0)


def greedy_policy(q: np.ndarray) -> np.ndarray:
    """Uniform over each state's maximal Q-values (S × A probabilities): the exact expectation
    of a greedy policy that breaks ties at random."""
    best = q.max(axis=1, keepdims=True)
    ties = (q == best).astype(float)
    return ties / ties.sum(axis=1, keepdims=True)


def as_table(env: Any) -> Any:
    """The environment's exact scores: its transition table, Blackjack's rules
    (``blackjack.Score``), or None."""
    from b3py.runs.gym.envs import transitions
    flat = transitions(env)
    if flat is not None:
        return Table(flat)
    from b3py.runs.gym.blackjack import score_for
    return score_for(env)
