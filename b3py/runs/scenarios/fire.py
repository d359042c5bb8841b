"""The paper's fire-control world (Pereira & Engel), scenarios 1 and 2 (``fire-1``, ``fire-2``).

Description
    An agent moves from room to room. A new room holds a victim with probability 0.5 and a fire
    with probability 0.5, of type 1, 2 or 3 (uniform); in scenario 2 a fire also has an intensity
    1, 2 or 3. Each trial draws, once, a hidden bijection from fire types to extinguishers
    A, B, C. The expert order is: room lost → change room; victim → save victim; fire → use an
    extinguisher; otherwise → change room.

Observations (target attributes read by conditions and learning-node states)
    ``has_victim``, ``has_fire`` (both false once the room is lost), ``fire_type`` (0 without a
    fire), ``intensity``.

Actions (target methods called by the tree's nodes)
    ``save_victim()``: FAILURE without a victim; scenario 1 SUCCESS at once, scenario 2 after
    ``max(1, intensity)`` ticks (RUNNING before). ``extinguisher_ready()``: the precondition of
    using one (a fire, no victim, room not lost). ``use_extinguisher(x)``: the wrong x loses the
    room (FAILURE); the right one puts the fire out (scenario 2: lowers the intensity by one per
    tick, RUNNING until 0). ``change_room()``: always SUCCESS, draws a new room.

Rewards (one channel per learning node, read with ``reward_extinguisher()`` and
``reward_composite()``)
    Extinguisher: +10 when put out (scenario 2: ``10/intensity`` per right tick), −10 when wrong.
    Composite (scenario 2): save victim −10 without a victim, −1 per RUNNING tick, +10 saved; use
    extinguisher −10 when not ready, −1 per RUNNING tick, +10 put out, 0 when the inner node
    chose wrong; change room +10 at the right moment (nothing left or room lost), else −10.

Episode end
    A trial is a fixed number of ticks (400 in the paper's setting); there is no terminal state.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from b3py.core.node import Action, Condition
from b3py.core.status import FAILURE, RUNNING, SUCCESS
from b3py.runs.scenarios.base import Scenario

SAVE, EXTINGUISH, CHANGE = "save victim", "use extinguisher", "change room"
EXTINGUISHERS = ("A", "B", "C")


class FireWorld:
    """One trial's world. Attributes are the perceptions; methods are the actions."""

    def __init__(self, variant: int, rng: np.random.Generator):
        self.variant = variant
        self.rng = rng
        perm = rng.permutation(3)
        self.right = {t + 1: EXTINGUISHERS[int(perm[t])] for t in range(3)}
        self.r_ext = 0.0
        self.r_comp = 0.0
        self.first: str | None = None
        self.expected: str | None = None
        self._new_room()

    def _new_room(self) -> None:
        rng = self.rng
        self.victim = bool(rng.random() < 0.5)
        self.fire = bool(rng.random() < 0.5)
        self.type = int(rng.integers(1, 4)) if self.fire else 0
        self.heat = (int(rng.integers(1, 4)) if self.variant == 2 else 1) if self.fire else 0
        self.lost = False
        self.saving = 0

    # ---- perceptions ------------------------------------------------------------------
    @property
    def has_victim(self) -> bool:
        return self.victim and not self.lost

    @property
    def has_fire(self) -> bool:
        return self.fire and not self.lost

    @property
    def fire_type(self) -> int:
        return self.type if self.has_fire else 0

    @property
    def intensity(self) -> int:
        return self.heat if self.has_fire else 0

    # ---- the trial loop ---------------------------------------------------------------
    def begin_tick(self) -> None:
        self.first = None
        if self.lost:
            self.expected = CHANGE
        elif self.victim:
            self.expected = SAVE
        elif self.fire:
            self.expected = EXTINGUISH
        else:
            self.expected = CHANGE

    def _mark(self, b: str) -> None:
        if self.first is None:
            self.first = b

    # ---- actions ----------------------------------------------------------------------
    def save_victim(self) -> Any:
        self._mark(SAVE)
        if not self.has_victim:
            self.r_comp -= 10
            return FAILURE
        self.saving += 1
        if self.saving < max(1, self.intensity):  # scenario 1 fires have intensity 1: instant
            self.r_comp -= 1
            return RUNNING
        self.victim = False
        self.saving = 0
        self.r_comp += 10
        return SUCCESS

    def _can_extinguish(self) -> bool:
        """A fire, no victim, room not lost; a failed attempt costs the composite 10."""
        ok = self.has_fire and not self.victim
        if not ok:
            self.r_comp -= 10
        return ok

    def extinguisher_ready(self) -> bool:
        self._mark(EXTINGUISH)
        return self._can_extinguish()

    def use_extinguisher(self, x: str) -> Any:
        self._mark(EXTINGUISH)
        if not self._can_extinguish():
            return FAILURE
        if x != self.right[self.type]:
            self.lost = True
            self.r_ext -= 10
            return FAILURE  # the composite's channel gets 0: the mistake is the inner node's
        # one tick per intensity level (scenario 1 fires have intensity 1): 10/intensity each
        self.r_ext += 10 / self.heat
        self.heat -= 1
        if self.heat > 0:
            self.r_comp -= 1
            return RUNNING
        self.fire = False
        self.type = 0
        self.r_comp += 10
        return SUCCESS

    def change_room(self) -> Any:
        self._mark(CHANGE)
        right = self.lost or (not self.victim and not self.fire)
        self.r_comp += 10 if right else -10
        self._new_room()
        return SUCCESS

    # ---- reward channels --------------------------------------------------------------
    def reward_extinguisher(self) -> float:
        r, self.r_ext = self.r_ext, 0.0
        return r

    def reward_composite(self) -> float:
        r, self.r_comp = self.r_comp, 0.0
        return r


_CODE = {SAVE: 0, EXTINGUISH: 1, CHANGE: 2}  # a behaviour's number in FireWorlds' arrays
_S, _F, _R = int(SUCCESS), int(FAILURE), int(RUNNING)  # (plain ints: numpy reads them fast)


class FireWorlds:
    """N trials' worlds at once (``b3py trials --batch``): FireWorld's state in arrays, its
    perceptions as arrays, its actions as methods of an index array. Trial i draws from its
    own generator, through ``Streams``, exactly what ``FireWorld(variant, rngs[i])`` draws."""

    def __init__(self, variant: int, rngs: list[np.random.Generator]):
        from b3py.batch.streams import Streams
        self.variant = variant
        n = len(rngs)
        right = [[""] + [EXTINGUISHERS[int(p[t])] for t in range(3)]
                 for p in (rng.permutation(3) for rng in rngs)]
        self.right = np.array(right, "<U1")  # right[i, fire type]
        self.streams = Streams(rngs)
        self.victim = np.zeros(n, bool)
        self.fire = np.zeros(n, bool)
        self.type = np.zeros(n, np.int64)
        self.heat = np.zeros(n, np.int64)
        self.lost = np.zeros(n, bool)
        self.saving = np.zeros(n, np.int64)
        self.r_ext = np.zeros(n)
        self.r_comp = np.zeros(n)
        self.first = np.full(n, -1, np.int8)
        self.expected = np.full(n, -1, np.int8)
        self._all = np.arange(n)
        self._new_room(self._all)

    def _new_room(self, a: np.ndarray) -> None:
        st = self.streams
        self.victim[a] = st.random(a) < 0.5
        fire = st.random(a) < 0.5
        self.fire[a] = fire
        self.type[a] = 0
        self.heat[a] = 0
        f = a[fire]
        if len(f):
            self.type[f] = st.integers(f, 3) + 1
            self.heat[f] = st.integers(f, 3) + 1 if self.variant == 2 else 1
        self.lost[a] = False
        self.saving[a] = 0

    # ---- perceptions (every trial's) ---------------------------------------------------------
    @property
    def has_victim(self) -> np.ndarray:
        return self.victim & ~self.lost

    @property
    def has_fire(self) -> np.ndarray:
        return self.fire & ~self.lost

    @property
    def fire_type(self) -> np.ndarray:
        return np.where(self.has_fire, self.type, 0)

    @property
    def intensity(self) -> np.ndarray:
        return np.where(self.has_fire, self.heat, 0)

    # ---- the trial loop ------------------------------------------------------------------
    def begin_tick(self) -> None:
        self.first.fill(-1)
        self.expected[:] = np.where(self.lost, 2, np.where(self.victim, 0,
                                                           np.where(self.fire, 1, 2)))

    def _mark(self, a: np.ndarray, b: int) -> None:
        first = self.first
        first[a[first.take(a) < 0]] = b

    # ---- actions (of the trials in ``a``) -------------------------------------------------
    def save_victim(self, a: np.ndarray) -> np.ndarray:
        self._mark(a, 0)
        out = np.full(len(a), _F, np.int8)
        has = self.victim.take(a) & ~self.lost.take(a)
        no = a[~has]
        self.r_comp[no] -= 10
        pos = has.nonzero()[0]
        if len(pos):
            v = a.take(pos)
            saving = self.saving.take(v) + 1
            heat = np.where(self.fire.take(v), self.heat.take(v), 0)  # (not lost: has victim)
            going = saving < np.maximum(1, heat)
            self.saving[v] = np.where(going, saving, 0)
            self.r_comp[v] += np.where(going, -1.0, 10.0)
            self.victim[v[~going]] = False
            out[pos] = np.where(going, _R, _S)
        return out

    def _can_extinguish(self, a: np.ndarray) -> np.ndarray:
        ok = self.fire.take(a) & ~self.lost.take(a) & ~self.victim.take(a)
        self.r_comp[a[~ok]] -= 10
        return ok

    def extinguisher_ready(self, a: np.ndarray) -> np.ndarray:
        self._mark(a, 1)
        return self._can_extinguish(a)

    def use_extinguisher(self, a: np.ndarray, x: np.ndarray) -> np.ndarray:
        self._mark(a, 1)
        out = np.full(len(a), _F, np.int8)
        ok = self._can_extinguish(a)
        pos = ok.nonzero()[0]
        if not len(pos):
            return out
        f = a.take(pos)
        wrong = x.take(pos) != self.right[f, self.type.take(f)]
        w = f[wrong]
        self.lost[w] = True
        self.r_ext[w] -= 10
        pos, f = pos[~wrong], f[~wrong]
        heat = self.heat.take(f)
        self.r_ext[f] += 10 / heat
        heat = heat - 1
        self.heat[f] = heat
        going = heat > 0
        self.r_comp[f] += np.where(going, -1.0, 10.0)
        out_ = f[~going]
        self.fire[out_] = False
        self.type[out_] = 0
        out[pos] = np.where(going, _R, _S)
        return out

    def change_room(self, a: np.ndarray) -> np.ndarray:
        self._mark(a, 2)
        right = self.lost.take(a) | (~self.victim.take(a) & ~self.fire.take(a))
        self.r_comp[a] += np.where(right, 10.0, -10.0)
        self._new_room(a)
        return np.full(len(a), _S, np.int8)

    # ---- reward channels (read and reset for the trials in ``a``) --------------------------
    def reward_extinguisher(self, a: np.ndarray) -> np.ndarray:
        r = self.r_ext.take(a)
        self.r_ext[a] = 0.0
        return r

    def reward_composite(self, a: np.ndarray) -> np.ndarray:
        r = self.r_comp.take(a)
        self.r_comp[a] = 0.0
        return r

    def trial(self, i: int) -> FireWorld:
        """Trial i's world as a FireWorld (its generator where its draws left it)."""
        w = FireWorld.__new__(FireWorld)
        w.variant = self.variant
        w.rng = self.streams.generator(i)
        w.right = {t: str(self.right[i, t]) for t in (1, 2, 3)}
        w.r_ext, w.r_comp = float(self.r_ext[i]), float(self.r_comp[i])
        names = (SAVE, EXTINGUISH, CHANGE)
        w.first = names[self.first[i]] if self.first[i] >= 0 else None
        w.expected = names[self.expected[i]] if self.expected[i] >= 0 else None
        w.victim, w.fire = bool(self.victim[i]), bool(self.fire[i])
        w.type, w.heat = int(self.type[i]), int(self.heat[i])
        w.lost, w.saving = bool(self.lost[i]), int(self.saving[i])
        return w


class HasVictim(Condition):
    """SUCCESS when the room has a victim (and is not lost)."""

    title = "Has victim?"

    def tick(self, tick: Any) -> Any:
        return SUCCESS if tick.target.has_victim else FAILURE

    def tick_batch(self, tick: Any) -> Any:
        from b3py.batch import status
        return status(tick.target.has_victim.take(tick.agents))


class HasFire(Condition):
    """SUCCESS when the room is on fire (and is not lost)."""

    title = "Has fire?"

    def tick(self, tick: Any) -> Any:
        return SUCCESS if tick.target.has_fire else FAILURE

    def tick_batch(self, tick: Any) -> Any:
        from b3py.batch import status
        return status(tick.target.has_fire.take(tick.agents))


class SaveVictim(Action):
    """Carries the victim out (scenario 2: over several ticks)."""

    title = "Save victim"

    def tick(self, tick: Any) -> Any:
        return tick.target.save_victim()

    def tick_batch(self, tick: Any) -> Any:
        return tick.target.save_victim(tick.agents)


class ChangeRoom(Action):
    """Moves to a new room."""

    title = "Change room"

    def tick(self, tick: Any) -> Any:
        return tick.target.change_room()

    def tick_batch(self, tick: Any) -> Any:
        return tick.target.change_room(tick.agents)


class FireScenario(Scenario):
    """Scenario 1 (only the extinguisher learns) or 2 (a learning composite over behaviours)."""

    behaviours = (SAVE, EXTINGUISH, CHANGE)

    def __init__(self, variant: int):
        self.variant = variant
        self.name = f"fire-{variant}"
        self.default_tree = f"fire-scenario-{variant}.json"
        self._behaviours: dict[Any, dict[str, str | None]] = {}  # node -> choice -> behaviour
        self._arrays: dict[tuple[str, Any], np.ndarray] = {}  # (what, node) -> score_batch's
        self.paper_table = ({SAVE: 1.0, EXTINGUISH: 1.0, CHANGE: 1.0} if variant == 1 else
                            {SAVE: 0.974, EXTINGUISH: 0.991, CHANGE: 0.991})

    def nodes(self) -> list[type]:
        return [HasVictim, HasFire, SaveVictim, ChangeRoom]

    def make_world(self, rng: np.random.Generator) -> FireWorld:
        return FireWorld(self.variant, rng)

    def make_batch_world(self, rngs: list[np.random.Generator]) -> FireWorlds:
        return FireWorlds(self.variant, rngs)

    def trial_world(self, world: FireWorlds, i: int) -> FireWorld:
        return world.trial(i)

    def score_batch(self, world: FireWorlds, node: Any, agents: np.ndarray, states: list,
                    choices: np.ndarray) -> np.ndarray | None:
        kind = type(node).name
        if kind == "LearningAction":
            names = self._arrays.get(("names", node))
            if names is None:
                names = self._arrays["names", node] = np.array(node.choices)
            t = states[0] if states else np.zeros(len(agents), np.int64)
            t = np.where((t >= 1) & (t <= 3), t, 0)  # (right.get(t): no extinguisher is right)
            return names.take(choices) == world.right[agents, t]
        if kind == "LearningComposite":
            per = self._codes_of(node)
            return per.take(choices) == world.expected.take(agents)
        return None

    def _codes_of(self, node: Any) -> np.ndarray:
        """The behaviour number each of a learning composite's choices stands for (-2: none)."""
        got = self._arrays.get(("codes", node))
        if got is None:
            got = np.array([_CODE.get(self.behaviour_of(c), -2) for c in node.children], np.int8)
            self._arrays["codes", node] = got
        return got

    @staticmethod
    def behaviour_of(node: Any) -> str | None:
        name = type(node).name
        if name == "SaveVictim":
            return SAVE
        if name == "ChangeRoom":
            return CHANGE
        if name == "LearningAction" and "target.use_extinguisher" == getattr(node, "perform", ""):
            return EXTINGUISH
        return None

    def score(self, world: FireWorld, node: Any, info: dict) -> bool | None:
        kind = type(node).name
        if kind == "LearningAction":
            st = info["state"]
            return info["choice"] == world.right.get(st[0] if st else 0)
        if kind == "LearningComposite":
            # the behaviour each choice stands for, looked up once per node and choice
            per = self._behaviours.get(node)
            if per is None:
                per = self._behaviours[node] = {}
            choice = info["choice"]
            if choice not in per:
                per[choice] = self.behaviour_of(node.children[node.choices.index(choice)])
            return per[choice] == world.expected
        return None

    def policy_ok(self, tree: Any, world: FireWorld) -> dict[str, bool]:
        from b3py.learning.nodes import labels, learning_nodes
        out = {}
        nodes = learning_nodes(tree)
        for n, label in zip(nodes, labels(nodes)):
            if type(n).name == "LearningAction":
                out[label] = all(_greedy(n, _TYPES[t]) == world.right[t] for t in (1, 2, 3))
            else:
                out[label] = all(
                    g is not None and self.behaviour_of(n.children[n.choices.index(g)]) == b
                    for s, b in _EXPERT for g in [_greedy(n, s)])
        return out


def _greedy(node: Any, key: tuple) -> str | None:
    """The greedy choice in the state ``key`` (a Q-table key), or None when several choices tie
    (nothing learned)."""
    q = node.values(key)
    best = max(q)
    ties = [i for i, v in enumerate(q) if v == best]
    return node.choices[ties[0]] if len(ties) == 1 else None


def _keys() -> tuple[dict[int, tuple], tuple[tuple[tuple, str], ...]]:
    from b3py.learning.nodes import state_key
    types = {t: state_key((t,)) for t in (1, 2, 3)}
    expert = ((state_key((True, True)), SAVE), (state_key((True, False)), SAVE),
              (state_key((False, True)), EXTINGUISH), (state_key((False, False)), CHANGE))
    return types, expert


#: the Q-table keys policy_ok reads: the extinguisher's fire types, the composite's expert
#: behaviour per (has victim, has fire)
_TYPES, _EXPERT = _keys()
