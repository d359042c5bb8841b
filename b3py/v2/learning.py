"""Learning nodes for Behavior3 v2 trees: the same Learning Composite and Learning Action, with
the same update rules (``docs/learning.md``), on the stack-resume driver.

What differs from classic trees is only where the numbers come from and when the node is
called. State and reward are blackboard variables named by the node's input slots
(``input: [reward, state...]``). In a v2 tree a running choice is resumed directly by the tree,
not through its learning node, so the node collects its reward at the end of every tree tick
while its choice is active (a hook the v2 ``Tree`` runs after each tick); the choice is active
exactly while the node's resume state exists, which the driver clears when the node finishes,
is dropped (Race, Timeout, Watchdog) or the tree is interrupted: the last two are rule 4's
interruption.

- **LearningComposite** (a composite): picks one child per activation, ε-greedy on Q(s, child),
  ticks it until it finishes, returns its status.
- **LearningAction** (an action): picks one of ``args.actions``; ``perform(tree, action)`` carries
  it out (default: write the action's name to output slot 0 and succeed; override it in a
  subclass to act over several ticks, returning ``running`` meanwhile).

Q-tables: ``b3py.qtable.save/load`` take a v2 tree (``b3py tick --qtables`` uses them).
Intra-option learning is not available in v2 trees yet (refused at load).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from b3py.core.properties import Names, Prop, String
from b3py.learning.nodes import _COMMON_PROPS, _Learner
from b3py.learning.sources import _scalar
from b3py.v2.palette import EXTRA_ENTRIES
from b3py.v2.runtime import NODE_CLASSES, RUNNING, Tree, V2Error, V2Node

_ARG_TYPES = {"Number": "float", "Boolean": "bool", "Choice": "string", "String": "string",
              "Int": "int", "Names": "string[]"}
# v2 reads state and reward from input slots; a Q-table file is given by the caller
_SKIP = {"state", "reward", "qtable"}


class _Shim:
    tracer = None  # decide() reports to the tick's tracer: an untraced v2 tree has none


_SHIM = _Shim()


class _Choice:
    __slots__ = ("s", "a", "R", "k", "finished")

    def __init__(self, s: tuple, a: int):
        self.s, self.a, self.R, self.k, self.finished = s, a, 0.0, 0, None


class _V2Learner(_Learner):
    """The classic learner's rules (values, ε-greedy decide, α schedules, update) over v2 args."""

    props = tuple(p for p in _COMMON_PROPS if p.key not in _SKIP)
    state: tuple[str, ...] = ()
    reward = ""

    def _init_v2(self) -> None:
        given = self.cfg.get("args") or {}  # (object args reach self.args at tick time only)
        for p in type(self).props:
            raw = given.get(p.key, p.default)
            try:
                setattr(self, p.key, p.convert(raw) if raw is not None else p.default)
            except ValueError as e:
                self.throw(f"args.{p.key}: {e}")
        if getattr(self, "intraOption", False):
            self.throw("intraOption is not available in v2 trees yet")
        self.title = str(self.cfg.get("desc") or self.name)
        self._init_learning()
        self.rng = np.random.default_rng(np.random.SeedSequence(
            self.context.seed_entropy, spawn_key=(int(self.id) if self.id.isdigit() else
                                                  abs(hash(self.id)) % (2 ** 31),)))
        self._choices_by_tree: dict[int, _Choice] = {}
        self._hooked: set[int] = set()

    # state and reward from the input slots: [reward, state...]
    def observe_v2(self, tree: Tree) -> tuple:
        out = []
        for name in self.in_names[1:]:
            v = tree.blackboard.get(name)
            out.append(v if type(v) in (int, str) else _scalar(v))
        return tuple(out)

    def take_reward(self, tree: Tree) -> float:
        name = self.in_names[0] if self.in_names else ""
        v = tree.blackboard.get(name)
        if v:
            tree.blackboard.set(name, 0)  # read once: a reward is credited to one choice
        return float(v or 0.0)

    def mask(self, tree: Tree) -> tuple[int, ...] | None:
        """The choices allowed now: a learning action's ``allowed`` names a blackboard
        variable holding the names of the actions that may be chosen (None: every choice)."""
        var = getattr(self, "allowed", "")
        if not var:
            return None
        return self._allowed_of(tree.blackboard.get(var))

    def _start(self, tree: Tree, allowed: tuple[int, ...] | None = None) -> int:
        if tree.id not in self._hooked:
            tree.after_tick.append(self._after_tree_tick)
            self._hooked.add(tree.id)
        self.take_reward(tree)  # rule 4: what was written before the choice belongs to none
        s = self.observe_v2(tree)
        a = self.decide(tree if tree.tracer is not None else _SHIM, s,  # type: ignore[arg-type]
                        allowed)
        self._choices_by_tree[tree.id] = _Choice(s, a)
        return a

    def _finish(self, tree: Tree, status: str) -> None:
        c = self._choices_by_tree.get(tree.id)
        if c is not None:
            c.finished = status

    def _after_tree_tick(self, tree: Tree) -> None:
        """Rules 2–4 at the end of each tree tick while a choice is active."""
        c = self._choices_by_tree.get(tree.id)
        if c is None:
            return
        if c.finished is not None or tree.resume(self) is not None:
            c.R += (self.gamma ** c.k) * self.take_reward(tree)
            c.k += 1
            if c.finished is None:
                return
            if self.episodic:
                self.update(c.s, c.a, c.R, c.k, None)
            else:  # (the best of what is allowed in the next state: the mask read after it)
                s_next = self.observe_v2(tree)
                self.update(c.s, c.a, c.R, c.k, s_next, self.mask(tree))
        elif c.k > 0:  # interrupted: partial return, never terminal
            s_next = self.observe_v2(tree)
            self.update(c.s, c.a, c.R, c.k, s_next, self.mask(tree))
        del self._choices_by_tree[tree.id]


class LearningComposite(_V2Learner, V2Node):
    name, type, children = "LearningComposite", "Composite", -1
    props = (*_V2Learner.props,)
    episodic = False

    def __init__(self, *a: Any):
        V2Node.__init__(self, *a)
        self._init_v2()
        if not self.kids:
            self.throw("a LearningComposite needs at least one child to choose from")

    @property
    def choices(self) -> tuple[str, ...]:
        return tuple(c.id for c in self.kids)

    def on_tick(self, tree: Tree, status: str) -> str:
        if tree.resume(self) is not None and tree.id in self._choices_by_tree:
            if status == RUNNING:
                self.throw("unexpected status error")
            self._finish(tree, status)
            return status
        a = self._start(tree)
        status = self.kids[a].tick(tree)
        if status == RUNNING:
            return tree.yield_(self, a)
        self._finish(tree, status)
        return status


class LearningAction(_V2Learner, V2Node):
    name, type, children = "LearningAction", "Action", 0
    props = (*_V2Learner.props,
             Prop("allowed", String(), "", "optional: the blackboard variable holding the "
                  "names of the actions that may be chosen now (an action mask); none "
                  "allowed: failure without a decision"))
    episodic = True
    allowed = ""

    def __init__(self, *a: Any):
        V2Node.__init__(self, *a)
        acts = (self.cfg.get("args") or {}).get("actions")
        try:
            self.actions = tuple(Names(min_items=1).convert(acts))
        except ValueError as e:
            raise V2Error(f"{self.tree_name}->{self.name}#{self.id}: args.actions: {e}") from None
        self._init_v2()
        self.episodic = bool((self.cfg.get("args") or {}).get("episodic", True))

    @property
    def choices(self) -> tuple[str, ...]:
        return self.actions

    def perform(self, tree: Tree, action: str) -> str:
        """Carry the action out; the default writes its name to output slot 0 and succeeds.
        Return ``running`` to go on next tick (the same action is performed again)."""
        self.output.append(action)
        return "success"

    def on_tick(self, tree: Tree, status: str) -> str:
        c = self._choices_by_tree.get(tree.id)
        if tree.resume(self) is not None and c is not None:
            a = c.a
        else:
            allowed = self.mask(tree)
            if allowed == ():
                return "failure"  # (no action allowed: no decision)
            a = self._start(tree, allowed)
        st = self.perform(tree, self.actions[a])
        if st == RUNNING:
            return tree.yield_(self, a)
        self._finish(tree, st)
        return st


LEARNING = {"LearningComposite": LearningComposite, "LearningAction": LearningAction}


def palette_entries() -> list[dict]:
    """The v2 palette definitions of the learning nodes (typed args from their Props)."""
    out = []
    for cls in (LearningComposite, LearningAction):
        args = []
        if cls is LearningAction:
            args.append({"name": "actions", "type": "string[]",
                         "desc": "the primitive actions to choose from"})
        for p in cls.props:
            t = _ARG_TYPES.get(type(p.type).__name__, "json")
            entry = {"name": p.key, "type": t + "?", "desc": p.doc}
            if p.default is not None and p.default != "":
                entry["default"] = p.default
            choices = getattr(p.type, "choices", None)
            if choices:
                entry["options"] = [{"source": [{"name": c, "value": c} for c in choices]}]
            args.append(entry)
        if cls is LearningAction:
            args.append({"name": "episodic", "type": "bool?", "default": True,
                         "desc": "one activation is one episode: no bootstrap"})
        out.append({"name": cls.name, "type": cls.type, "children": cls.children,
                    "status": ["success", "failure", "running"] if cls is LearningAction else
                    ["|success", "|failure", "|running"],
                    "desc": "Q-learning over " + ("its children (b3py)" if cls is
                                                  LearningComposite else "actions (b3py)"),
                    "input": ["reward", "state..."],
                    "output": ["action?"] if cls is LearningAction else [],
                    "args": args})
    return out

NODE_CLASSES.update(LEARNING)  # every context knows them (b3py.v2 imports this module)
EXTRA_ENTRIES.append(palette_entries)  # and the built-in palette lists them
