"""Built-in composites: Sequence, Priority, MemSequence, MemPriority (behavior3js) and Parallel."""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from b3py.core.blackboard import WIDE
from b3py.core.node import Composite
from b3py.core.properties import Int, Prop
from b3py.core.status import ERROR, FAILURE, RUNNING, SUCCESS, Status

if TYPE_CHECKING:
    from b3py.core.tick import Tick


class Sequence(Composite):
    """Ticks children in order until one does not succeed; no memory between ticks."""

    builtin = True
    _one_open = True  # (tree._one_path)

    def tick(self, tick: Tick) -> Status:
        for ex in self._execs:
            s = ex(tick)
            if s != SUCCESS:
                return s
        return SUCCESS


class Priority(Composite):
    """Selector: ticks children in order until one does not fail (ERROR stops it too)."""

    builtin = True
    _one_open = True  # (tree._one_path)

    def tick(self, tick: Tick) -> Status:
        for ex in self._execs:
            s = ex(tick)
            if s != FAILURE:
                return s
        return FAILURE


class _Mem(Composite):
    """Resumes from the child that was RUNNING; ``go_on`` is the status that moves on.

    The running child is kept in the agent's open flag of the node (one byte, see
    ``b3py.blackboard``): 1 + its index while the node is open, 0 once it closes. A fresh
    activation (the flag was 0: behavior3js's ``open`` setting ``runningChild`` to 0) therefore
    starts at the first child with nothing to reset. From index ``WIDE`` on the byte holds
    ``WIDE + 1`` and the index is in the node's memory (``runningChild``).
    """

    go_on: ClassVar[int]

    def tick(self, tick: Tick) -> Status:
        flags = tick._flags
        x = self._idx
        i = flags[x] - 1  # the driver set the flag to 1 if the node was not open
        if i < 0:  # (ticked without its driver)
            i = 0
        elif i == WIDE:
            i = tick.memory(self)["runningChild"]
        start = i
        execs = self._execs
        go_on = self.go_on
        n = len(execs)
        while i < n:
            s = execs[i](tick)
            if s != go_on:
                if s == RUNNING and i != start:
                    tick._mem.remember_child(x, self.id, i)
                return s
            i += 1
        return go_on  # type: ignore[return-value]


class MemSequence(_Mem):
    """A Sequence that resumes from the child that was RUNNING."""

    builtin = True
    _one_open = True  # (tree._one_path)
    go_on = SUCCESS


class MemPriority(_Mem):
    """A Priority that resumes from the child that was RUNNING."""

    builtin = True
    _one_open = True  # (tree._one_path)
    go_on = FAILURE


class Parallel(Composite):
    """Ticks every child each tick (the paper's Parallel; not in behavior3js).

    ERROR if any child errs; else SUCCESS once ``minSuccess`` children succeeded (-1: all),
    else FAILURE once ``minFailure`` failed, else RUNNING. Children left open are closed when it
    finishes.
    """

    builtin = True
    props = (
        Prop("minSuccess", Int(), -1, "children that must succeed (-1: all of them)", min=-1),
        Prop("minFailure", Int(), 1, "children whose failure fails the Parallel", min=1),
    )
    minSuccess: int
    minFailure: int

    def tick(self, tick: Tick) -> Status:
        ns = nf = 0
        err = False
        for ex in self._execs:
            s = ex(tick)
            if s == SUCCESS:
                ns += 1
            elif s == FAILURE:
                nf += 1
            elif s != RUNNING:
                err = True
        if err:
            return ERROR
        need = len(self._execs) if self.minSuccess < 0 else self.minSuccess
        if ns >= need:
            return SUCCESS
        if nf >= self.minFailure:
            return FAILURE
        return RUNNING
