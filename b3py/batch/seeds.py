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


def agent_generators(node: Any, agents: int, seed: Any) -> list[np.random.Generator]:
    """Each agent's generator of a learning node: the node's own in a tree loaded (or
    ``seed_tree``'d) with the agent's seed."""
    from b3py.learning.nodes import _Learner
    if getattr(type(node), "seed", None) is _Learner.seed:  # (the node's own rule, made here)
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
            # SeedSequence(seed, spawn_key=(a,)) has that entropy and key: not made
            return [node._generator_of(int(seed), (a,)) for a in range(agents)]
        return [node.generator_for(agent_seed(seed, a)) for a in range(agents)]
    saved = node.rng
    out = []
    for a in range(agents):
        node.seed(agent_seed(seed, a))
        out.append(node.rng)
    node.rng = saved
    return out
