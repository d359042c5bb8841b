"""A Gymnasium environment as a scenario of the registry (``gym:ENV_ID``), for ``b3py sweep``:
a trial is ``episodes`` episodes, and its one score, ``return``, is the frozen greedy tree's
exact expected return after them (sampled where the environment has no transition table:
docs/gym.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from b3py.base.errors import ScenarioError
from b3py.core.node import BaseNode
from b3py.runs.gym.envs import EnvSpec
from b3py.runs.scenarios.base import Scenario

#: the tree b3py ships for an environment (by the id's name; FrozenLake's 8×8 map and rainy
#: Taxi too)
SHIPPED = {"Taxi": "taxi-maxq.json", "TaxiRainy": "taxi-maxq-rainy.json",
           "FrozenLake8x8": "frozenlake8x8.json", "FrozenLake": "frozenlake.json",
           "CliffWalking": "cliffwalking.json", "Blackjack": "blackjack.json"}


def shipped_tree(env: str) -> Path | None:
    from b3py.runs.trees import tree_path
    spec = EnvSpec.parse(env)
    base = spec.env_id.split("-")[0]
    if base == "FrozenLake" and spec.kwargs.get("map_name") == "8x8":
        base = "FrozenLake8x8"
    if base == "Taxi" and spec.kwargs.get("is_rainy") is True:
        base = "TaxiRainy"
    name = SHIPPED.get(base)
    if name is None:  # (an id Gymnasium does not know is that error, not "no tree shipped")
        spec.make().close()
        return None
    return tree_path(name)


class GymScenario(Scenario):
    """``gym:ENV_ID[,key=value...]``; its one behaviour is the greedy tree's exact return."""

    behaviours = ("return",)

    def __init__(self, env: str, from_file: bool = False) -> None:
        if from_file and ":" in EnvSpec.parse(env).env_id:
            # (Gymnasium imports the module of a "module:Env-v0" id: a data file names no code)
            raise ScenarioError(f"gym:{env}: a data file may name only registered environment "
                                "ids, not module:Env ones; give it with --scenario instead")
        self.env = env
        self.name = f"gym:{env}"

    def nodes(self) -> list[type[BaseNode]]:
        from b3py.runs.gym.nodes import NODES
        return list(NODES)

    def tree_path(self) -> Path | None:
        return shipped_tree(self.env)

    def reset(self, seed: Any = None) -> Any:
        """The world ``b3py tick`` ticks: the environment made and reset with ``seed`` (an
        integer, the environment's own seed), its observation's parts shown; an episode's end
        resets it again (``GymWorld.after_tick``)."""
        from b3py.runs.gym.envs import Layout
        from b3py.runs.gym.world import GymWorld
        if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
            raise ScenarioError(f"{self.name}: the environment's seed is an integer, got "
                                f"{seed!r}")
        env = EnvSpec.parse(self.env).make()
        world = GymWorld(Layout(EnvSpec.parse(self.env), env), env)
        world.reset(seed)
        world.episodes = 0
        return world

    def make_world(self, rng: Any) -> Any:
        raise ScenarioError(f"{self.name}: a gym scenario runs in its own trials (b3py trials "
                            "--scenario gym:..., or a sweep), not as a fire-style world")
