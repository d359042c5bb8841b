"""Tracing: per tick, the status and every node's enter/open/tick/close/exit, as JSON lines.

The same format is produced from behavior3js by the oracle tests, so traces compare directly.
Tracing is off unless a tracer is attached; the untraced driver has no tracing code in it.
"""

from __future__ import annotations

import json
from typing import IO, Any

from .status import status_name


class Tracer:
    """Collects events; ``tree.trace(tracer)`` attaches it, ``tree.trace(None)`` detaches."""

    #: events kept per tick; past it a tick's trace is cut (``dropped`` counts the rest), so a
    #: long loop inside one tick cannot fill memory or write a line of hundreds of megabytes
    MAX_EVENTS = 200_000
    #: a traced tick's node-execution budget is at most this (tracing is ~10× slower)
    MAX_BUDGET = 500_000

    def __init__(self, max_events: int | None = None) -> None:
        self.events: list[list] = []
        self.decisions: list[dict] = []
        self.max_events = self.MAX_EVENTS if max_events is None else max_events
        self.max_budget = self.MAX_BUDGET
        self.dropped = 0

    def event(self, kind: str, node_id: str, status: Any = None) -> None:
        if len(self.events) >= self.max_events:
            self.dropped += 1
            return
        if kind == "tick":
            self.events.append([kind, node_id, status_name(status)])
        else:
            self.events.append([kind, node_id])

    def decision(self, node_id: str, info: dict) -> None:
        if len(self.decisions) >= self.max_events:
            self.dropped += 1
            return
        self.decisions.append({"node": node_id, **info})

    def take(self) -> tuple[list[list], list[dict]]:
        ev, dec = self.events, self.decisions
        self.events, self.decisions = [], []
        self.last_dropped, self.dropped = self.dropped, 0
        return ev, dec


class TraceWriter:
    """Writes one JSON object per tick: ``{"tick", "status", "events", "decisions"?}``."""

    def __init__(self, fh: IO[str]):
        self.fh = fh

    def write(self, tick_no: int, status: Any, tracer: Tracer) -> None:
        events, decisions = tracer.take()
        rec: dict[str, Any] = {"tick": tick_no, "status": status_name(status), "events": events}
        if decisions:
            rec["decisions"] = decisions
        if getattr(tracer, "last_dropped", 0):
            rec["dropped"] = tracer.last_dropped  # events past Tracer.max_events, not written
        self.fh.write(json.dumps(rec, ensure_ascii=False) + "\n")
