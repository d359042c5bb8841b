"""Each agent's seed and generators in a batch with learning nodes."""

from __future__ import annotations

from typing import Any

import numpy as np


def agent_seed(seed: Any, a: int) -> Any:
    """Agent ``a``'s seed: ``seed[a]`` when ``seed`` is one per agent (a list), else
    ``SeedSequence(seed, spawn_key=(a,))``."""
    if isinstance(seed, (list, tuple)):
        return seed[a]
    return np.random.SeedSequence(seed, spawn_key=(a,))


def _entropy_and_key(seed: Any, a: int) -> tuple[Any, tuple]:
    """The entropy and spawn key of agent ``a``'s seed (``agent_seed``), without making its
    SeedSequence where the seed is a whole number (that one would only be read)."""
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
        return int(seed), (a,)
    ss = agent_seed(seed, a)
    if not isinstance(ss, np.random.SeedSequence):  # (a list of plain seeds)
        ss = np.random.SeedSequence(ss)
    return ss.entropy, ss.spawn_key


def agent_generators(node: Any, agents: int, seed: Any) -> list[np.random.Generator]:
    """Each agent's generator of a learning node: the node's own in a tree loaded (or
    ``seed_tree``'d) with the agent's seed."""
    from b3py.learning.nodes import _Learner
    if getattr(type(node), "seed", None) is _Learner.seed:  # (the node's own rule, made here)
        return [node._generator_of(*_entropy_and_key(seed, a)) for a in range(agents)]
    saved = node.rng
    out = []
    for a in range(agents):
        node.seed(agent_seed(seed, a))
        out.append(node.rng)
    node.rng = saved
    return out
