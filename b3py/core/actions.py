"""Built-in actions: Succeeder, Failer, Runner, Error, Wait."""

from __future__ import annotations

from typing import TYPE_CHECKING

from b3py.core.node import Action
from b3py.core.properties import Number, Prop
from b3py.core.status import ERROR, FAILURE, RUNNING, SUCCESS, Status

if TYPE_CHECKING:
    from b3py.core.tick import Tick


class Succeeder(Action):
    """Always SUCCESS."""

    builtin = True

    def tick(self, tick: Tick) -> Status:
        return SUCCESS


class Failer(Action):
    """Always FAILURE."""

    builtin = True

    def tick(self, tick: Tick) -> Status:
        return FAILURE


class Runner(Action):
    """Always RUNNING."""

    builtin = True

    def tick(self, tick: Tick) -> Status:
        return RUNNING


class Error(Action):
    """Always ERROR."""

    builtin = True

    def tick(self, tick: Tick) -> Status:
        return ERROR


class Wait(Action):
    """RUNNING until more than ``milliseconds`` have passed on the tree clock since it opened."""

    builtin = True
    title = "Wait <milliseconds>ms"
    props = (Prop("milliseconds", Number(), 0, "how long to wait", min=0),)
    milliseconds: float

    def open(self, tick: Tick) -> None:
        tick.memory(self)["startTime"] = tick.tree.clock()

    def tick(self, tick: Tick) -> Status:
        if tick.tree.clock() - tick.memory(self)["startTime"] > self.milliseconds:
            return SUCCESS
        return RUNNING
