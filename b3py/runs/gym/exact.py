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

    def _backup(self, v: np.ndarray, gamma: float = 1.0) -> np.ndarray:
        """Q(s, a) = Σ p (r + γ V(s') unless terminal), as an (S, A) array."""
        nxt = v[self.s2] if gamma == 1.0 else gamma * v[self.s2]
        q = np.bincount(self.sa, weights=self.p * (self.r + np.where(self.term, 0.0, nxt)),
                        minlength=self.n_states * self.n_actions)
        return q.reshape(self.n_states, self.n_actions)

    def optimum(self, horizon: int) -> float:
        """The best expected return within ``horizon`` steps (a non-stationary policy may
        beat every stationary one when the horizon binds: FrozenLake 8×8)."""
        v = np.zeros(self.n_states)
        for _ in range(horizon):
            v = self._backup(v).max(axis=1)
        return float(self.isd @ v)

    def q_by_steps_left(self, horizon: int) -> np.ndarray:
        """Q* by the steps left: ``[h, s, a]`` with h + 1 steps left (kept per horizon)."""
        cache = self.__dict__.setdefault("_q_by_h", {})
        q = cache.get(horizon)
        if q is None:
            out, v = [], np.zeros(self.n_states)
            for _ in range(horizon):
                qh = self._backup(v)
                out.append(qh)
                v = qh.max(axis=1)
            q = cache[horizon] = np.stack(out) if out else np.zeros((0, self.n_states,
                                                                    self.n_actions))
        return q

    def stationary_optimum(self, tol: float = 1e-12, most: int = 100_000) -> np.ndarray:
        """Q* without a horizon (γ = 1, episodic): its greedy policy is the best one when no
        time limit binds (``best_stationary`` searches further when one does)."""
        return self.discounted_optimum(1.0, tol, most)

    def discounted_optimum(self, gamma: float, tol: float = 1e-12, most: int = 100_000
                           ) -> np.ndarray:
        """Q*_γ without a horizon: its greedy policy is one stationary candidate."""
        v = np.zeros(self.n_states)
        for _ in range(max(most, 1)):
            q = self._backup(v, gamma)
            nv = q.max(axis=1)
            if np.max(np.abs(nv - v)) < tol:
                break
            v = nv
        return q

    def best_stationary(self, horizon: int, most_rounds: int = 200) -> tuple[float, np.ndarray]:
        """The best stationary deterministic policy found for the return within ``horizon``
        steps, and its value: a lower bound on the best stationary policy, which a finite
        horizon makes a hard search (the greedy policy of Q* without a horizon is not it:
        FrozenLake 8×8's scores 0.8857 within 200 steps, a policy that hurries 0.894).

        Candidates: the greedy policies of the discounted optima (γ from 1 down to 0.9, ties
        to the lowest action); from the best, a local search switches one state's action at
        a time while that raises the exact return (switches ranked by their first-order
        gain: the time-indexed occupancy of the state times the action's advantage there)."""
        best_v, best_pi = -np.inf, None
        for g in (1.0, 0.999, 0.995, 0.99, 0.98, 0.95, 0.9):
            q = self.discounted_optimum(g)
            pi = q.argmax(axis=1)
            v = self.evaluate(pi, horizon)
            if v > best_v + 1e-12:
                best_v, best_pi = v, pi
        assert best_pi is not None
        pi = best_pi.copy()
        states = np.arange(self.n_states)
        for _ in range(most_rounds):
            # values by steps left (qs[h]: h + 1 steps left) and occupancies by time step
            qs, v = [], np.zeros(self.n_states)
            for _h in range(horizon):
                q = self._backup(v)
                qs.append(q)
                v = q[states, pi]
            d = self.isd.astype(float)
            gain = np.zeros((self.n_states, self.n_actions))
            stay = np.where(self.term, 0.0, self.p)  # (a transition that does not end it)
            for t in range(horizon):
                q = qs[horizon - 1 - t]
                gain += d[:, None] * (q - q[states, pi][:, None])
                on = pi[self.s] == self.a  # the policy's transitions
                d = np.bincount(self.s2[on], weights=(d[self.s] * stay)[on],
                                minlength=self.n_states)
            order = np.argsort(-gain, axis=None)
            improved = False
            for flat in order[:64]:
                s, a = divmod(int(flat), self.n_actions)
                if gain[s, a] <= 1e-12:
                    break
                trial = pi.copy()
                trial[s] = a
                v = self.evaluate(trial, horizon)
                if v > best_v + 1e-12:
                    pi, best_v, improved = trial, v, True
                    break
            if not improved:
                break
        return float(best_v), pi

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
