"""The target a tree ticks against in a Gymnasium environment: the observation's parts as
attributes, ``step(action)`` as the one thing that moves the environment, reward channels.

One tick is one environment step: a tick that tries a second step is an error naming it. The
step's reward goes to every reward channel: ``target.reward`` and any ``target.reward_<name>``
(each read returns what came since that channel's last read, or since the world began at its
first read, then resets it), so two learning nodes never take each other's reward.
"""

from __future__ import annotations

from typing import Any

from b3py.base.errors import TreeError
from b3py.core.status import SUCCESS
from b3py.runs.gym.envs import Layout


class GymWorld:
    """The target of one agent in one environment (``env`` None: the caller's own loop steps
    the environment, ``b3py.gym.Agent``; ``step`` then only records the action)."""

    def __init__(self, layout: Layout, env: Any = None) -> None:
        self._layout = layout
        self._env = env
        self._chan: dict[str, float] = {}
        self._box = [0.0]  # the ``reward`` channel
        self._total = 0.0  # every reward so far: what a channel holds at its first read
        self.observation: Any = None
        self.terminated = False
        self.truncated = False
        self.steps = 0  # in this episode
        self.episode_return = 0.0
        self.illegal = 0  # Taxi's -10 steps (an illegal pickup or dropoff) in this trial
        self.chosen: int | None = None  # the action of this tick
        self._taxi = layout.spec.family == "Taxi"  # (its -10 steps are illegal actions)
        self._parts = layout.parts
        self._decode = layout.decode
        self._index = layout.index  # action name -> number
        self._max_steps = layout.max_steps

    # ---- the loop's side ----------------------------------------------------------------
    def show(self, observation: Any) -> None:
        """Set the observation the tree sees (its parts become attributes)."""
        self.observation = observation
        self.__dict__.update(zip(self._parts, self._decode(observation)))

    def show_terminal(self) -> None:
        """The episode terminated: every part reads None, a state no node decides in, so a
        learning node's last update bootstraps from its initial value q0 (0: nothing)."""
        for k in self._layout.parts:
            setattr(self, k, None)

    def reset(self, seed: int | None) -> Any:
        obs, _info = self._env.reset(seed=seed)
        self.terminated = self.truncated = False
        self.steps = 0
        self.episode_return = 0.0
        self.show(obs)
        return obs

    def begin_tick(self) -> None:
        self.chosen = None

    def after_tick(self, tree: Any, blackboard: Any) -> list[str]:
        """What ``b3py tick`` shows after a tick: the step taken, and at an episode's end its
        return (the tree is closed and the environment reset)."""
        out = []
        if self.chosen is not None:
            obs = self.observation
            parts = ""
            if self._parts != ("obs",):  # (the named parts a tree reads, e.g. Taxi's four)
                parts = " (" + ", ".join(f"{k} {v}" for k, v in zip(
                    self._parts, self._decode(obs))) + ")"
            out.append(f"  {self._layout.actions[self.chosen]} → {obs!r}{parts}, "
                       f"return so far {self.episode_return:g}")
        if self.done:
            self.episodes = getattr(self, "episodes", 0) + 1
            how = "terminated" if self.terminated else "truncated"
            out.append(f"  episode {self.episodes} {how} after {self.steps} steps: return "
                       f"{self.episode_return:g}")
            tree.close(self, blackboard)
            self.reset(None)
        return out

    @property
    def done(self) -> bool:
        return self.terminated or self.truncated

    def add_reward(self, r: float) -> None:
        chan = self._chan
        for k in chan:
            chan[k] += r
        self._box[0] += r
        self._total += r

    # ---- the tree's side ----------------------------------------------------------------
    def step(self, action: Any) -> Any:
        """Carry ``action`` (a name) out: one environment step. SUCCESS."""
        if self.chosen is not None:
            raise TreeError(f"the tree tried a second environment step in one tick "
                            f"({self._layout.actions[self.chosen]!r}, then {action!r}): one "
                            "tick is one step")
        a = self._index.get(action) if type(action) is str else None
        if a is None:
            a = self._layout.action(action)  # (a number's name; or an error naming the actions)
        self.chosen = a
        if self._env is None:
            return SUCCESS
        obs, r, term, trunc, _info = self._env.step(a)
        r = float(r)
        self.steps = steps = self.steps + 1
        self.episode_return += r
        if r == -10 and self._taxi:
            self.illegal += 1
        self.terminated = term = bool(term)
        self.truncated = trunc = bool(trunc)
        if not term and not trunc and steps >= self._max_steps:
            self.truncated = True  # (an environment registered without a time limit)
        chan = self._chan  # (add_reward, inline)
        if chan:
            for k in chan:
                chan[k] += r
        self._box[0] += r
        self._total += r
        self.observation = obs
        if term:
            self.show_terminal()
        else:
            self.__dict__.update(zip(self._parts, self._decode(obs)))  # (show)
        return SUCCESS

    @property
    def allowed_actions(self) -> frozenset[str]:
        """The actions the environment's action mask allows in the observation shown (Taxi:
        the moves that do not run into a wall, pickup and dropoff where they are legal), for a
        learning action's ``allowed``."""
        return self._layout.allowed(self.observation)

    def reward(self) -> float:
        """The reward since the last read of this channel (then 0)."""
        box = self._box
        r, box[0] = box[0], 0.0
        return r

    def __getattr__(self, name: str) -> Any:
        if name.startswith("reward_") and name[7:].isidentifier():
            chan = self.__dict__["_chan"]
            chan.setdefault(name, self.__dict__["_total"])

            def read() -> float:
                r, chan[name] = chan[name], 0.0
                return r
            self.__dict__[name] = read  # found directly from now on
            return read
        parts = self.__dict__.get("_layout")
        known = ", ".join(parts.parts) if parts is not None else ""
        raise AttributeError(f"the gym target has no {name!r} (its observation parts: {known};"
                             " reward channels: reward, reward_<name>; action: step; "
                             "allowed_actions)")
