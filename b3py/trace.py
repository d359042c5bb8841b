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

    def __init__(self) -> None:
        self.events: list[list] = []
        self.decisions: list[dict] = []

    def event(self, kind: str, node_id: str, status: Any = None) -> None:
        if kind == "tick":
            self.events.append([kind, node_id, status_name(status)])
        else:
            self.events.append([kind, node_id])

    def decision(self, node_id: str, info: dict) -> None:
        self.decisions.append({"node": node_id, **info})

    def take(self) -> tuple[list[list], list[dict]]:
        ev, dec = self.events, self.decisions
        self.events, self.decisions = [], []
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
        self.fh.write(json.dumps(rec, ensure_ascii=False) + "\n")
