"""Built-in decorators: Inverter, Limiter, MaxTime, Repeater, RepeatUntilFailure, RepeatUntilSuccess.

Every decorator returns ERROR when it has no child. In the default mode the Limiter really
limits (fix D of semantics.md) and bad parameters are load errors (fix E); in
``compat="behavior3js"`` mode the reference's parameter coercions are reproduced.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

from b3py.core.node import Decorator
from b3py.core.properties import Int, Number, Prop
from b3py.core.status import ERROR, FAILURE, SUCCESS, Status

if TYPE_CHECKING:
    from b3py.core.tick import Tick


def _js_falsy(v: Any) -> bool:
    return v is None or v is False or v == "" or (isinstance(v, (int, float)) and v == 0)


def _obligatory(p: Prop, raw: Any, compat: bool, node: str, expected: str) -> Any:
    """Fix E: behavior3js throws a bare string for a falsy parameter; b3py reports it with the
    same words. compat mode only checks the type (the reference accepts any truthy value)."""
    if _js_falsy(raw):
        raise ValueError(f"{p.key} parameter in {node} decorator is an obligatory parameter"
                         f" ({expected}, got {raw!r})")
    return p.type.convert(raw) if compat else p.convert(raw)


class Inverter(Decorator):
    """SUCCESS↔FAILURE; RUNNING and ERROR pass through."""

    builtin = True

    def tick(self, tick: Tick) -> Status:
        ex = self._child_exec
        if ex is None:
            return ERROR
        s = ex(tick)
        if s == SUCCESS:
            return FAILURE
        if s == FAILURE:
            return SUCCESS
        return s


class Limiter(Decorator):
    """Lets its child complete at most ``maxLoop`` times, then returns FAILURE without ticking it.

    The count survives activations (in behavior3js it is reset on every open, so it never limits;
    ``compat="behavior3js"`` keeps that).
    """

    builtin = True
    title = "Limit <maxLoop> Activations"
    props = (Prop("maxLoop", Int(), 1, "completed activations allowed", min=1),)
    maxLoop: int

    def _convert(self, p: Prop, raw: Any, compat: bool) -> Any:
        # compat: a negative maxLoop loads (and always fails) in the reference
        return _obligatory(p, raw, compat, "Limiter", "a number ≥ 1")

    def open(self, tick: Tick) -> None:
        mem = tick.memory(self)
        if self._compat or "i" not in mem:
            mem["i"] = 0

    def tick(self, tick: Tick) -> Status:
        ex = self._child_exec
        if ex is None:
            return ERROR
        mem = tick.memory(self)
        i = mem.get("i", 0)
        if i < self.maxLoop:
            s = ex(tick)
            if s == SUCCESS or s == FAILURE:
                mem["i"] = i + 1
            return s
        return FAILURE


class MaxTime(Decorator):
    """FAILURE once its child has been running longer than ``maxTime`` ms (tree clock)."""

    builtin = True
    title = "Max <maxTime>ms"
    props = (Prop("maxTime", Number(), 0, "milliseconds", min=0, min_exclusive=True),)
    maxTime: float

    def _convert(self, p: Prop, raw: Any, compat: bool) -> Any:
        return _obligatory(p, raw, compat, "MaxTime", "milliseconds > 0")

    def open(self, tick: Tick) -> None:
        tick.memory(self)["startTime"] = tick.tree.clock()

    def tick(self, tick: Tick) -> Status:
        ex = self._child_exec
        if ex is None:
            return ERROR
        now = tick.tree.clock()
        s = ex(tick)
        if now - tick.memory(self)["startTime"] > self.maxTime:
            return FAILURE
        return s


def _exhausted(tick: Tick, node: Decorator) -> Status:
    """The tick's node-execution budget is used up: this loop (and every enclosing one) ends."""
    if tick.exhausted is None:
        tick.exhausted = node
    return ERROR


class _Repeat(Decorator):
    props = (Prop("maxLoop", Int(), -1, "repetitions (-1: forever)", min=-1),)
    maxLoop: int
    _cost = 1  # nodes in the child's subtree: what one iteration may execute (set by the tree)

    def _convert(self, p: Prop, raw: Any, compat: bool) -> Any:
        if compat:
            return -1 if _js_falsy(raw) else Int().convert(raw)  # JS22: maxLoop || -1
        v = p.convert(raw)
        if v == 0:
            raise ValueError("must be -1 (forever) or ≥ 1, got 0")
        return v

    def open(self, tick: Tick) -> None:
        tick.memory(self)["i"] = 0


class Repeater(_Repeat):
    """Repeats its child inside one tick until ``maxLoop`` completions; RUNNING/ERROR leave."""

    builtin = True
    title = "Repeat <maxLoop>x"

    def tick(self, tick: Tick) -> Status:
        ex = self._child_exec
        if ex is None:
            return ERROR
        mem = tick.memory(self)
        i = mem.get("i", 0)
        n = self.maxLoop
        s = SUCCESS
        cost = self._cost
        while n < 0 or i < n:
            s = ex(tick)
            if s == SUCCESS or s == FAILURE:
                i += 1
                b = tick.budget - cost  # the tick's node-execution budget (tree.tick_budget)
                tick.budget = b
                if b <= 0:
                    s = _exhausted(tick, self)
                    break
            else:
                break
        mem["i"] = i
        return s


class _RepeatUntil(_Repeat):
    again: ClassVar[int]  # the child status that repeats

    def tick(self, tick: Tick) -> Status:
        ex = self._child_exec
        if ex is None:
            return ERROR
        mem = tick.memory(self)
        i = mem.get("i", 0)
        n = self.maxLoop
        again = self.again
        s = ERROR
        cost = self._cost
        while n < 0 or i < n:
            s = ex(tick)
            if s == again:
                i += 1
                b = tick.budget - cost  # the tick's node-execution budget (tree.tick_budget)
                tick.budget = b
                if b <= 0:
                    s = _exhausted(tick, self)
                    break
            else:
                break
        mem["i"] = i
        return s


class RepeatUntilFailure(_RepeatUntil):
    """Repeats while its child succeeds; returns the first other status (or SUCCESS when done)."""

    builtin = True
    title = "Repeat Until Failure"
    again = SUCCESS


class RepeatUntilSuccess(_RepeatUntil):
    """Repeats while its child fails; returns the first other status (or FAILURE when done)."""

    builtin = True
    title = "Repeat Until Success"
    again = FAILURE


__all__ = ["Inverter", "Limiter", "MaxTime", "Repeater", "RepeatUntilFailure",
           "RepeatUntilSuccess"]
