"""The target a tree ticks against in a Gymnasium environment: the observation's parts as
attributes, ``step(action)`` as the one thing that moves the environment, reward channels.

One tick is one environment step: a tick that tries a second step is an error naming it. The
step's reward goes to every reward channel: ``target.reward`` and any ``target.reward_<name>``
(each read returns what came since that channel's last read, or since the world began at its
first read, then resets it), so two learning nodes never take each other's reward.
"""

from __future__ import annotations

import keyword
from typing import Any

from b3py.base.errors import TreeError
from b3py.core.status import SUCCESS
from b3py.runs.gym.envs import Layout

_PUTTERS: dict[tuple[str, ...], Any] = {}


def _putter(parts: tuple[str, ...]) -> Any:
    """``put(world, values)``: the observation's parts set as attributes, one generated
    assignment (the parts are identifiers: the layout's names or obs0, obs1 ...)."""
    f = _PUTTERS.get(parts)
    if f is None:
        if not all(p.isidentifier() and not keyword.iskeyword(p) for p in parts):
            raise ValueError(f"observation parts must be identifiers, got {parts!r}")
        ns: dict[str, Any] = {}
        exec(f"def put(w, v):\n    {', '.join('w.' + p for p in parts)}, = v",  # noqa: S102
             ns)
        f = _PUTTERS[parts] = ns["put"]
    return f


def _short(v: Any) -> str:
    """A number as a reader wants it in a line of ticks: 4 significant digits for a float."""
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, tuple):
        return "(" + ", ".join(map(_short, v)) + ")"
    return repr(v)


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
        self._put = _putter(layout.parts)  # (sets the parts: no __dict__, see __b3py_source__)
        self._nones = (None,) * len(layout.parts)
        self._decode = layout.decode
        self._index = layout.index  # action name -> number
        self._max_steps = layout.max_steps

    # ---- the loop's side ----------------------------------------------------------------
    def show(self, observation: Any) -> None:
        """Set the observation the tree sees (its parts become attributes)."""
        self.observation = observation
        self._put(self, self._decode(observation))

    def show_terminal(self) -> None:
        """The episode terminated: every part reads None, a state no node decides in, so a
        learning node's last update bootstraps from its initial value q0 (0: nothing)."""
        self._put(self, self._nones)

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
            shown = "" if hasattr(obs, "shape") else repr(obs)  # (an array: its parts say it)
            if self._parts != ("obs",):  # (the named parts a tree reads, e.g. Taxi's four)
                parts = ", ".join(f"{k} {_short(v)}" for k, v in zip(self._parts,
                                                                    self._decode(obs)))
                shown = f"{shown} ({parts})" if shown else parts
            elif not shown:
                shown = _short(self._decode(obs)[0])
            out.append(f"  {self._layout.actions[self.chosen]} → {shown}, "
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
            self._put(self, self._decode(obs))  # (show)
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

    def channel(self, name: str) -> Any:
        """The reader of the reward channel ``reward_<name>`` (what a tree reads as
        ``target.reward_<name>``; from Python, ``world.reward_<name>`` once a tree or this
        made it)."""
        attr = f"reward_{name}"
        if not attr[7:].isidentifier():
            raise TreeError(f"a reward channel is named reward_<identifier>, got {attr!r}")
        type(self).__b3py_source__(attr)
        return getattr(self, attr)

    @classmethod
    def __b3py_source__(cls, name: str) -> None:
        """A tree reads ``target.<name>`` (``b3py.learning.sources``, when it binds its
        sources): a reward channel ``reward_<name>`` is made on first use, as an attribute of
        the class (no ``__getattr__``: on CPython 3.11 a class with one reads every attribute
        of its instances the slow way, which cost a step about 1 µs)."""
        if name.startswith("reward_") and name[7:].isidentifier() and name not in cls.__dict__:
            setattr(cls, name, _Channel(name))


class _Channel:
    """``target.reward_<name>``: the reward since this channel's last read (then 0), or since
    the world began at its first read. Read once on a world, its reader is kept as the world's
    own attribute (found directly from then on)."""

    __slots__ = ("name",)

    def __init__(self, name: str) -> None:
        self.name = name

    def __get__(self, world: Any, owner: Any = None) -> Any:
        if world is None:
            return self
        name = self.name
        chan = world._chan
        chan.setdefault(name, world._total)

        def read() -> float:
            r, chan[name] = chan[name], 0.0
            return r
        setattr(world, name, read)
        return read
