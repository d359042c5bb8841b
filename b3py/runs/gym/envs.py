"""Gymnasium environments as b3py sees them: a spec (``Taxi-v4,is_rainy=true``), the names of
an observation's parts and of the actions, and the environment's transition table.

The toy_text environments get named parts and actions, so a tree says ``target.passenger`` and
``action: pickup``; any other environment with a discrete action space gets ``obs`` (or
``obs0``, ``obs1``... for a tuple observation) and actions named ``0``, ``1``...
"""

from __future__ import annotations

import difflib
import json
import re
from dataclasses import dataclass, field
from typing import Any

from b3py.base.errors import ScenarioError, TreeError

#: the environments b3py knows by name: their actions and how an observation splits into parts
FAMILIES: dict[str, dict[str, Any]] = {
    "Taxi": {"actions": ("south", "north", "east", "west", "pickup", "dropoff"),
             "parts": ("taxi_row", "taxi_col", "passenger", "destination")},
    "FrozenLake": {"actions": ("left", "down", "right", "up"), "parts": ("row", "col")},
    "CliffWalking": {"actions": ("up", "right", "down", "left"), "parts": ("row", "col")},
    "Blackjack": {"actions": ("stick", "hit"),
                  "parts": ("player_sum", "dealer_card", "usable_ace")},
}
#: Taxi's landmarks: the passenger's and destination's index names a place (4: in the taxi)
TAXI_PLACES = ("R", "G", "Y", "B")
#: the step cap of an environment registered without a time limit (CliffWalking): a bad policy
#: would otherwise walk forever
DEFAULT_MAX_STEPS = 1000


def _need_gymnasium() -> Any:
    try:
        import gymnasium
    except ImportError:
        raise ScenarioError("the gym scenarios need Gymnasium: pip install 'b3py[gym]'") from None
    return gymnasium


@dataclass
class EnvSpec:
    """``ENV_ID`` with keyword arguments: ``FrozenLake-v1,is_slippery=false,map_name=8x8``."""

    env_id: str
    kwargs: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def parse(cls, text: str) -> EnvSpec:
        env_id, *rest = [p.strip() for p in _split_args(text)]
        if not env_id:
            raise ScenarioError(f"gym:{text}: give an environment id, e.g. gym:Taxi-v4")
        kw: dict[str, Any] = {}
        for item in rest:
            key, eq, raw = item.partition("=")
            if not eq or not key.isidentifier():
                raise ScenarioError(f"gym:{text}: {item!r} is not key=value (e.g. "
                                    "is_slippery=false)")
            try:
                kw[key] = json.loads(raw)
            except ValueError:
                kw[key] = raw  # a plain string (map_name=8x8)
        return cls(env_id, kw)

    def __str__(self) -> str:
        return ",".join([self.env_id, *(f"{k}={json.dumps(v) if not isinstance(v, str) else v}"
                                        for k, v in self.kwargs.items())])

    def checked_kwargs(self, gym: Any) -> dict[str, Any]:
        """The keyword arguments, each checked against the type of its default (the
        environment's constructor, the id's registered kwargs, ``gym.make``'s own): a flag
        takes true or false (JSON's), a number a number, a name a string. Every
        problem in one message; an argument the environment does not take, with the names it
        does take. An id Gymnasium does not know is left to ``make`` (its own message)."""
        import inspect
        try:
            reg = gym.spec(self.env_id)
            from gymnasium.envs.registration import load_env_creator
            creator = load_env_creator(reg.entry_point) if isinstance(reg.entry_point, str) \
                else reg.entry_point
            params = inspect.signature(creator).parameters
        except Exception:  # (an unknown id, an entry point that will not load: make says why)
            return dict(self.kwargs)
        open_ended = any(p.kind is p.VAR_KEYWORD for p in params.values())
        defaults = {k: p.default for k, p in params.items()
                    if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
        defaults.update(reg.kwargs or {})
        defaults.update(max_episode_steps=reg.max_episode_steps, disable_env_checker=False)
        like = {"max_episode_steps": 0}  # (make's own time limit: a whole number, or none)
        out: dict[str, Any] = {}
        problems = []
        for key, value in self.kwargs.items():
            if key not in defaults:
                if open_ended:
                    out[key] = value
                    continue
                takes = sorted(k for k in defaults if k != "render_mode")
                close = difflib.get_close_matches(key, takes, n=1, cutoff=0.6)
                problems.append(f"{self.env_id} takes no argument {key!r}"
                                + (f" (did you mean {close[0]!r}?)" if close else "")
                                + f"; it takes: {', '.join(takes)}")
                continue
            d = defaults[key]
            kind = like.get(key, d)
            if isinstance(kind, bool):
                ok, want = isinstance(value, bool), "true or false"
            elif isinstance(kind, int):
                ok, want = isinstance(value, int) and not isinstance(value, bool), "a whole number"
            elif isinstance(kind, float):
                ok = isinstance(value, (int, float)) and not isinstance(value, bool)
                want = "a number"
            elif isinstance(kind, str):
                ok, want = isinstance(value, str), "a string"
            else:  # (no default, None or a structure: the environment checks it)
                ok, want = True, ""
            if ok:
                out[key] = value
            else:
                problems.append(f"{key} expects {want} (its default: {json.dumps(d)}), "
                                f"got {json.dumps(value)}")
        if problems:
            raise ScenarioError(f"gym:{self}: " + "; ".join(problems))
        return out

    @property
    def family(self) -> str | None:
        base = self.env_id.split("-")[0]
        for name in FAMILIES:
            if base.startswith(name):
                return name
        return None

    def make(self) -> Any:
        """The environment (Gymnasium's ``make``), with a clear error for a bad id or kwarg."""
        gym = _need_gymnasium()
        kwargs = self.checked_kwargs(gym)
        try:
            env = gym.make(self.env_id, **kwargs)
        except gym.error.Error as e:
            known = [k for k in gym.envs.registry if "/" not in k]
            close = difflib.get_close_matches(self.env_id, known, n=3, cutoff=0.6)
            hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
            told = re.sub(r"\s*Did you mean:? [^?]*\?", "", str(e)).rstrip(". ")  # (ours below)
            raise ScenarioError(f"gym:{self}: {told}{hint}") from None
        except TypeError as e:
            raise ScenarioError(f"gym:{self}: {e}") from None
        from gymnasium import spaces
        if not isinstance(env.action_space, spaces.Discrete):
            raise ScenarioError(f"gym:{self}: its action space is {env.action_space}: b3py's "
                                "learning nodes choose among discrete actions")
        return env


def _split_args(text: str) -> list[str]:
    """``ENV_ID,key=value,...`` split at the commas outside JSON brackets and strings (a
    value may be a list: ``desc=["SF","FG"]``)."""
    parts, depth, quoted, start, i = [], 0, False, 0, 0
    while i < len(text):
        c = text[i]
        if quoted:
            if c == "\\":
                i += 1
            elif c == '"':
                quoted = False
        elif c == '"':
            quoted = True
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth = max(0, depth - 1)
        elif c == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
        i += 1
    parts.append(text[start:])
    return parts


class Layout:
    """How one environment's observations and actions are named."""

    def __init__(self, spec: EnvSpec, env: Any) -> None:
        from gymnasium import spaces
        self.spec = spec
        fam = FAMILIES.get(spec.family or "")
        n = int(env.action_space.n)
        self.actions: tuple[str, ...] = fam["actions"] if fam else tuple(str(i) for i in range(n))
        space = env.observation_space
        if fam:
            self.parts: tuple[str, ...] = fam["parts"]
        elif isinstance(space, spaces.Tuple):
            self.parts = tuple(f"obs{i}" for i in range(len(space.spaces)))
        elif _is_vector(space):  # (CartPole's 4 numbers: obs0 ... obs3)
            self.parts = tuple(f"obs{i}" for i in range(space.shape[0]))
        else:
            self.parts = ("obs",)
        self.index = {a: i for i, a in enumerate(self.actions)}
        u = env.unwrapped
        fam_name = spec.family
        if fam_name == "Taxi":
            self.decode = lambda s: tuple(int(x) for x in u.decode(int(s)))
        elif fam_name in ("FrozenLake", "CliffWalking"):
            ncol = int(u.ncol) if fam_name == "FrozenLake" else int(u.shape[1])
            self.decode = lambda s: divmod(int(s), ncol)
        elif fam_name == "Blackjack" or isinstance(space, spaces.Tuple):
            self.decode = lambda s: tuple(int(x) for x in s)
        elif _is_vector(space):
            self.decode = lambda s: tuple(s.tolist())
        elif isinstance(space, (spaces.Box, spaces.MultiDiscrete, spaces.MultiBinary)):
            self.decode = lambda s: (tuple(s.ravel().tolist()),)  # (one hashable part: obs)
        else:
            self.decode = lambda s: (_plain(s),)
        if isinstance(space, (spaces.Discrete, spaces.Tuple)):  # (hashable observations)
            self.decode = _remembered(self.decode)
        limit = env.spec.max_episode_steps if env.spec is not None else None
        self.max_steps: int = int(limit) if limit else DEFAULT_MAX_STEPS
        mask = getattr(u, "action_mask", None)
        self._mask = mask if callable(mask) else None
        #: the names of the actions the environment's action mask allows at an observation
        #: (Taxi's ``action_mask``: the moves that do not run into a wall, a pickup where the
        #: passenger waits, a dropoff with the passenger aboard at a landmark), made once each
        self.allowed = _remembered(self._allowed)

    def _allowed(self, observation: Any) -> frozenset[str]:
        if self._mask is None:
            raise TreeError(f"gym:{self.spec} has no action mask (target.allowed_actions reads "
                            "the environment's action_mask, as Taxi's): leave the learning "
                            "action's allowed empty")
        return frozenset(a for a, ok in zip(self.actions, self._mask(_plain(observation))) if ok)

    def action(self, name: Any) -> int:
        i = self.index.get(str(name))
        if i is None:
            close = difflib.get_close_matches(str(name), self.actions, n=2, cutoff=0.5)
            hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
            raise ScenarioError(f"gym:{self.spec}: no action {name!r}{hint} (its actions: "
                                f"{', '.join(self.actions)})")
        return i


def _remembered(decode: Any) -> Any:
    """``decode`` (a function of an observation) with each observation's result kept once made
    (a discrete environment has a few hundred observations; Taxi's own decode is a Python loop,
    some 2 µs a step)."""
    seen: dict[Any, Any] = {}

    def remembered(s: Any) -> Any:
        try:
            got = seen.get(s)
        except TypeError:  # (an unhashable observation: a tuple holding an array)
            return decode(s)
        if got is None:
            got = decode(s)
            if len(seen) < 1 << 16:
                seen[s] = got
        return got
    return remembered


def _is_vector(space: Any) -> bool:
    """A flat array observation of a few numbers (a Box, MultiDiscrete or MultiBinary of one
    dimension): each number is a part of its own, obs0, obs1, ..."""
    from gymnasium import spaces
    return (isinstance(space, (spaces.Box, spaces.MultiDiscrete, spaces.MultiBinary))
            and len(space.shape) == 1 and 0 < space.shape[0] <= MAX_PARTS)


#: Most numbers of an array observation named one by one (obs0 ... obs63); a larger array is
#: one part, ``obs``, a tuple of its numbers.
MAX_PARTS = 64


def _plain(v: Any) -> Any:
    try:
        return v.item()
    except AttributeError:
        return v


def transitions(env: Any) -> tuple[Any, ...] | None:
    """The environment's own transition table ``env.unwrapped.P`` as flat arrays (state,
    action, probability, next state, reward, terminal) and its start distribution; None when
    it has none (Blackjack)."""
    import numpy as np
    u = env.unwrapped
    P = getattr(u, "P", None)
    isd = getattr(u, "initial_state_distrib", None)
    if P is None or isd is None:
        return None
    rows = [(s, a, p, s2, r, t) for s, acts in P.items() for a, outs in acts.items()
            for p, s2, r, t in outs]
    arr = np.array(rows, dtype=float)
    s, a = arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64)
    return (s, a, arr[:, 2], arr[:, 3].astype(np.int64), arr[:, 4], arr[:, 5] > 0,
            np.asarray(isd, dtype=float), len(P), int(env.action_space.n))
