"""Many agents of one tree in one call: ``b3py.batch.load(source, names, agents=N).tick(target)``
returns the N agents' statuses, each exactly what ``BehaviorTree.tick`` gives that agent.

See docs/batch.md: what a leaf's ``tick_batch`` receives, and what the batch does not cover.
"""

from __future__ import annotations

from typing import Any

from b3py.batch.nodes import status
from b3py.batch.tree import AgentTick, BatchTick, BatchTree


def load(source: Any, names: Any = None, *, agents: int, all_flags: bool = False,
         learning: str | None = None, heap_pad: int | None = None, **kw: Any) -> BatchTree:
    """Load a classic tree (``b3py.load``'s arguments) as a batch of ``agents`` agents.
    ``learning="per-agent"`` or ``"vectorised"``: each agent's learning nodes learn on their
    own Q-table and generator (agent ``a``'s seeded with ``SeedSequence(seed, spawn_key=(a,))``);
    ``"shared"``: every agent on the nodes' own (frozen nodes: a trained policy).
    ``heap_pad``: see ``BatchTree``."""
    from b3py.classic.loader import load as load_tree
    return BatchTree(load_tree(source, names, **kw), agents, all_flags=all_flags,
                     learning=learning, seed=kw.get("seed"), heap_pad=heap_pad)


__all__ = ["AgentTick", "BatchTick", "BatchTree", "load", "status"]
