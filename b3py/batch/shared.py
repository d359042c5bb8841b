"""Learning nodes whose Q-table and generator the agents of a batch share (``learning="shared"``).

A batch made with ``learning="shared"`` is one tree ticked for each agent in turn, in index
order, the way a game ticks one loaded tree with each NPC's blackboard: every agent decides on
the node's own Q-table (``node.q``), the node's own generator breaks its ties, and the node's
own counters count its decisions. That is exact on arrays for a node that does not learn: a
**frozen** node (greedy, no updates: a trained policy deployed to many agents) or the random
baseline (``random_policy``). Its draws come from one stream in the agents' order, as the loop
makes them, and a state no agent had met gets its row (``q0``) in the order of the first
agent that meets it. A node that learns is refused: in the loop, agent 1's decision sees the
update agent 0's tick made on the same table, after agent 0's action ran, so the agents of
one tick follow one another; ``learning="vectorised"`` gives each agent its own table.

Everything else is the vectorised node's (``b3py.batch.learning.ArrayLearner``): the agents'
running choices, returns and tick counts in arrays, the sources read as arrays from the batch
target, the reward channels read and reset where the loop reads them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from b3py.base.errors import TreeError
from b3py.batch.learning import ArrayLearner, _masked, _nth_true, _tie_counts, row_max

if TYPE_CHECKING:
    from b3py.batch.tree import BatchTree


def refusal(node: Any) -> str | None:
    """Why a learning node cannot share its table in a batch (beyond what the vectorised
    batch refuses), or None."""
    if node.frozen or node.random_policy:
        return None
    return ("a learning node that learns (frozen is false) does not share its Q-table in a "
            "batch: in a loop over the agents, agent 2's decision sees the update agent 1's "
            "tick made after its action ran, one agent after another; learning='shared' runs "
            "frozen nodes (a trained policy, greedy: the node's frozen property in the file, "
            "or node.frozen = True on the loaded tree before BatchTree(tree, agents, "
            "learning='shared')) and the random baseline, learning='vectorised' gives each "
            "agent its own table")


class SharedLearner(ArrayLearner):
    """One learning node of a ``learning="shared"`` batch: the node's own table and generator
    for every agent, the agents' running choices in arrays."""

    def __init__(self, bt: BatchTree, node: Any) -> None:
        self._init_running(bt, node)
        for key in node.q:  # (its states must be booleans and integers, as the batch's are)
            self.codes.encode_key(key)

    def _grow(self, need: int) -> None:
        """(No per-agent arrays to grow: the rows are the node's own.)"""

    def _learns(self) -> None:
        why = refusal(self.node)
        if why:
            raise TreeError(f"{self.node!r}: {why}")
        if self.node._ties is not None:
            raise TreeError(f"{self.node!r}: forced tie-breaks (exact scoring) are not run in "
                            "a batch")

    def _values(self, states: np.ndarray) -> np.ndarray:
        """The agents' rows of the node's table (one row per agent), read from ``node.q`` as
        it is now; a state without a row gets one (``node.values``), in the order of the
        first agent in it, as the loop over the agents makes them."""
        node, keys = self.node, self.codes.keys
        table = node.q
        seen = np.zeros(len(keys), bool)  # (states are small: the codes' numbers)
        seen[states] = True
        uniq = seen.nonzero()[0].tolist()
        if any(table.get(keys[u]) is None for u in uniq):
            got, first = np.unique(states, return_index=True)
            for j in np.argsort(first, kind="stable").tolist():
                key = keys[int(got[j])]
                if table.get(key) is None:
                    node.values(key)
        rows = np.zeros((len(keys), self.width))
        if uniq:
            rows[uniq] = [table[keys[u]] for u in uniq]
        return rows.take(states, axis=0)

    def decide(self, agents: np.ndarray, states: np.ndarray, values: list[np.ndarray],
               mask: np.ndarray | None = None) -> np.ndarray:
        """Greedy on the node's table, ties broken by its generator in the agents' order (a
        frozen node: ε is 0, nothing else is drawn); the random baseline: each agent's
        ``random()`` then its uniform pick, in the agents' order."""
        self._learns()
        node = self.node
        q = self._values(states)
        draws = node._draws
        if node.random_policy:  # (the scalar rule: ε = 1, so random() < 1 always explores)
            a = np.empty(len(agents), np.int64)
            if mask is None:
                for j in range(len(agents)):
                    draws.random()
                    a[j] = draws.integers(self.width)
            else:
                for j, row in enumerate(mask):
                    allowed = row.nonzero()[0]
                    draws.random()
                    a[j] = allowed[draws.integers(len(allowed))]
        else:
            qm = _masked(q, mask)
            best = row_max(qm)
            top = qm == best[:, None]
            a = top.argmax(axis=1)
            count = _tie_counts(top)
            tie = (count > 1).nonzero()[0]
            if len(tie):
                pick = np.array([draws.integers(c) for c in count.take(tie).tolist()],
                                np.int64)
                a[tie] = _nth_true(top[tie], pick)
        node.decisions += len(agents)
        for f in self.listeners:
            f(self, agents, values, a)
        return a

    def update(self, agents: np.ndarray, s: np.ndarray, a: np.ndarray, ret: np.ndarray,
               k: np.ndarray, s_next: np.ndarray | None, mask: np.ndarray | None = None
               ) -> None:
        """Nothing: a frozen node and the random baseline do not update (one that learns is
        refused, also when it was unfrozen after the batch was made)."""
        if len(agents):
            self._learns()

    def table(self, i: int) -> dict:
        """The node's own table, counts, decisions and generator: every agent's."""
        node = self.node
        return {"q": node.q, "n": node.n, "decisions": node.decisions, "rng": node.rng}

    def tables(self, agents: np.ndarray) -> list[tuple[dict, dict, int]]:
        node = self.node
        return [(node.q, node.n, node.decisions)] * len(agents)
