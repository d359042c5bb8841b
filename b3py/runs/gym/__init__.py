"""Gymnasium environments as b3py scenarios (the ``gym`` extra): trials scored exactly against
the environment's transition table, flat Q-learning beside them, and ``Agent``, a tree as a
policy in the user's own loop. See docs/gym.md."""

from __future__ import annotations

from b3py.runs.gym.agent import Agent
from b3py.runs.gym.envs import EnvSpec, Layout
from b3py.runs.gym.training import GymSettings, load, run
from b3py.runs.gym.world import GymWorld

__all__ = ["Agent", "EnvSpec", "GymSettings", "GymWorld", "Layout", "load", "run"]
