"""What a scenario provides to ``b3py trials``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from b3py.core.node import BaseNode


def as_generator(seed: int | np.random.SeedSequence | np.random.Generator | None
                 ) -> np.random.Generator:
    """A seed, a SeedSequence or a Generator as a Generator (Gymnasium's ``reset(seed=...)``)."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


class Scenario:
    """A simulated world family. Subclasses set the class attributes and implement the methods.

    A trial is: ``world = scenario.reset(rng)``; then per iteration ``world.begin_tick()``,
    ``tree.tick(world, blackboard)``; ``world.expected`` (set by begin_tick) and
    ``world.first`` (set by the world's actions) give the behaviour accuracy.
    """

    name = "scenario"
    behaviours: tuple[str, ...] = ()
    default_tree: str | None = None  # file name inside b3py's shipped trees
    paper_table: dict[str, float] | None = None

    def nodes(self) -> list[type[BaseNode]]:
        """Node classes the scenario's trees use (besides b3py's built-ins)."""
        return []

    def reset(self, seed: int | np.random.SeedSequence | np.random.Generator | None = None) -> Any:
        """A fresh world for one trial, drawing all its randomness from one generator."""
        return self.make_world(as_generator(seed))

    def make_world(self, rng: np.random.Generator) -> Any:
        raise NotImplementedError

    def score(self, world: Any, node: Any, info: dict) -> bool | None:
        """Was a learning node's decision the right one? None: not scored."""
        return None

    def policy_ok(self, tree: Any, world: Any) -> dict[str, bool]:
        """Per learning node (by ``b3py.learning.labels``: the title, made unique): does its
        greedy policy equal the expert's?"""
        return {}

    def measures(self, world: Any) -> dict[str, float]:
        """The trial's own measures, by name, read from the world at the trial's end (say
        ``{"mean return": ..., "success rate": ...}``): the report gives their mean over the
        trials. Most useful where there is no expert to compare with (``policy_ok`` gives
        nothing)."""
        return {}

    # ---- batched trials (``b3py trials --batch``): all trials as one batch ---------------
    def make_batch_world(self, rngs: list[np.random.Generator]) -> Any:
        """One world for N trials at once, trial i drawing from ``rngs[i]`` exactly what
        ``make_world(rngs[i])`` draws (a vectorised world: perceptions as arrays, actions as
        methods of an index array), or None when the scenario has none."""
        return None

    def score_batch(self, world: Any, node: Any, agents: Any, states: list, choices: Any
                    ) -> Any:
        """``score`` for many trials' decisions at once: ``states`` the state sources' value
        arrays, ``choices`` the choice indices; a bool array, or None (not scored)."""
        return None

    def trial_world(self, world: Any, i: int) -> Any:
        """Trial i's world at the end of a batch, as ``make_world`` makes it (what
        ``policy_ok`` and ``measures`` read)."""
        raise NotImplementedError

    def tree_path(self) -> Path | None:
        if self.default_tree is None:
            return None
        from b3py.runs.trees import tree_path
        return tree_path(self.default_tree)
