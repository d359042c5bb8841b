"""The node classes gym trees use beside the built-ins and the learning nodes: one environment
step by name, a test of an observation part, and Taxi's places."""

from __future__ import annotations

from typing import Any

from b3py.core.node import Action, Condition
from b3py.core.properties import Json, Prop, String
from b3py.core.status import FAILURE, SUCCESS
from b3py.runs.gym.envs import TAXI_PLACES


class Step(Action):
    """Carries one named action out: one environment step (``target.step``). SUCCESS."""

    title = "<action>"
    props = (Prop("action", String(), "", "the action's name (Taxi: pickup, dropoff...)"),)
    action: str

    def tick(self, tick: Any) -> Any:
        return tick.target.step(self.action)


class ObsIs(Condition):
    """SUCCESS when the observation part ``part`` equals ``value`` (Taxi: passenger 4 means
    the passenger is in the taxi)."""

    title = "<part> is <value>?"
    props = (Prop("part", String(), "obs", "an observation part (target.<part>)"),
             Prop("value", Json(), 0, "the value it is compared with"))
    part: str
    value: Any

    def tick(self, tick: Any) -> Any:
        return SUCCESS if getattr(tick.target, self.part) == self.value else FAILURE


class TaxiAt(Condition):
    """SUCCESS when the taxi is at ``place``: R, G, Y, B, or where the passenger waits
    (``passenger``, FAILURE once they are in the taxi) or their ``destination``."""

    title = "Taxi at <place>?"
    props = (Prop("place", String(), "passenger", "R, G, Y, B, passenger or destination"),)
    place: str
    _LOCS = ((0, 0), (0, 4), (4, 0), (4, 3))  # Taxi's R, G, Y, B (the environment's locs)

    def check(self, compat: bool) -> list[tuple[str, str]]:
        if self.place not in (*TAXI_PLACES, "passenger", "destination"):
            return [("place", f"expected R, G, Y, B, passenger or destination, got "
                              f"{self.place!r}")]
        return []

    def tick(self, tick: Any) -> Any:
        t = tick.target
        if t.taxi_row is None:  # (the terminal state)
            return FAILURE
        p = self.place
        if p == "passenger":
            i = t.passenger
            if i >= 4:
                return FAILURE
        elif p == "destination":
            i = t.destination
        else:
            i = TAXI_PLACES.index(p)
        return SUCCESS if (t.taxi_row, t.taxi_col) == self._LOCS[i] else FAILURE


NODES = [Step, ObsIs, TaxiAt]
