"""Learning: the Learning Action and Learning Composite (``nodes``: Q-learning over actions and
over which child to run, an SMDP option) and their Q-table files (``qtable``). Imports ``base``
and ``core``.

``b3py.learning`` is also the module the learning nodes were in: its public names stay here.
"""

from .nodes import (
    LearningAction,
    LearningComposite,
    labels,
    learning_nodes,
    plain,
    seed_tree,
    state_key,
)

__all__ = ["LearningAction", "LearningComposite", "labels", "learning_nodes", "plain", "seed_tree",
           "state_key"]
