"""What every trace shares, classic or v2: the tracer the drivers report to, the format's name
and version, and how values become JSON."""

from __future__ import annotations

import json
from typing import Any


class Tracer:
    """Collects events (the traced drivers append to ``events`` directly); ``tree.trace(tracer)``
    attaches it, ``tree.trace(None)`` detaches."""

    #: events kept per tick; past it a tick's trace is cut (``dropped`` counts the rest), so a
    #: long loop inside one tick cannot fill memory or write a line of hundreds of megabytes
    MAX_EVENTS = 200_000
    #: a traced tick's node-execution budget is at most this (traced ticks are ~3× slower)
    MAX_BUDGET = 500_000

    def __init__(self, max_events: int | None = None) -> None:
        self.events: list[list] = []
        self.decisions: list[dict] = []
        self.max_events = self.MAX_EVENTS if max_events is None else max_events
        self.max_budget = self.MAX_BUDGET
        self.updates: list[dict] = []
        self.last_updates: list[dict] = []
        self.dropped = 0
        self.logs: list[dict] = []  # (v2 trees) the context's log lines this tick

    def decision(self, node_id: str, info: dict) -> None:
        if len(self.decisions) >= self.max_events:
            self.dropped += 1
            return
        self.decisions.append({"node": node_id, **info})

    def update(self, node_id: str, info: dict) -> None:
        """A learning node changed a Q-value: state, choice, target, old and new value."""
        if len(self.updates) >= self.max_events:
            self.dropped += 1
            return
        self.updates.append({"node": node_id, **info})

    def take(self) -> tuple[list[list], list[dict]]:
        ev, dec = self.events[:], self.decisions  # the drivers append to ``events`` itself
        self.events.clear()
        self.decisions = []
        self.last_updates, self.updates = self.updates, []
        self.last_dropped, self.dropped = self.dropped, 0
        return ev, dec


FORMAT = "b3py-trace"
VERSION = 2


def jsonable(v: Any) -> Any:
    """A value as JSON, or a marker for what JSON cannot hold."""
    from b3py.learning.nodes import plain
    v = plain(v) if isinstance(v, tuple) else v
    try:
        json.dumps(v, allow_nan=False)
        return v
    except (TypeError, ValueError):
        return {"$unjsonable": type(v).__name__, "repr": repr(v)[:80]}


def _same(a: Any, b: Any) -> bool:
    try:
        return a is b or (type(a) is type(b) and bool(a == b))
    except Exception:
        return False


def _default(v: Any) -> Any:
    return jsonable(v)
