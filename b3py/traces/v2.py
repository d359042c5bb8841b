"""Traces of Behavior3 v2 trees, in b3py's trace format (``schemas/trace.schema.json``), so
``b3py view`` replays them as it replays classic traces.

The header describes the tree as built (node ids as the build numbers them, the ``desc`` as the
title, the arguments as properties) with ``"semantics": "v2"``. A tick line has a ``["tick", id,
STATUS]`` event for each node that finished or yielded in the tick (v2 has no open or close
hooks: a running node stays on the stack and is resumed), statuses in capitals as in classic
traces, ``open``: the stack after the tick, outermost first; ``blackboard``: the variables the
tick set or changed (the runtime's own temp and private variables left out; a removed one has
the value null); ``logs``: the context's log lines; and the learning nodes' decisions and
updates.
"""

from __future__ import annotations

from typing import IO, Any

from b3py.traces.events import FORMAT, VERSION, Tracer, _default, _same, jsonable
from b3py.v2.runtime import PREFIX_PRIVATE, PREFIX_TEMP, Tree

_CATEGORY = {"Composite": "composite", "Decorator": "decorator", "Condition": "condition",
             "Action": "action"}


def describe(tree: Tree, file: str | None = None) -> dict:
    """The header line of a v2 tree's trace: enough to draw the tree."""
    from b3py._version import __version__
    from b3py.v2.learning import _V2Learner
    nodes = []
    for n in tree.nodes():
        e: dict[str, Any] = {"id": n.id, "name": n.name or type(n).__name__,
                             "title": str(n.cfg.get("desc") or n.name or type(n).__name__),
                             "category": _CATEGORY.get(n.type, "action"),
                             "children": [k.id for k in n.children_nodes],
                             "properties": jsonable(dict(n.cfg.get("args") or {}))}
        if isinstance(n, _V2Learner):
            e["learning"] = True
            e["choices"] = list(n.choices)
        nodes.append(e)
    return {"format": FORMAT, "version": VERSION, "b3py": __version__, "file": file,
            "semantics": "v2",
            "tree": {"id": tree.name, "title": tree.name, "root": tree.root.id, "nodes": nodes}}


def _variables(tree: Tree) -> dict[str, Any]:
    return {k: v for k, v in tree.blackboard.values.items()
            if not k.startswith((PREFIX_TEMP, PREFIX_PRIVATE))}


class V2TraceWriter:
    """Writes the header, then one JSON line per tick of a v2 tree."""

    def __init__(self, fh: IO[str], tree: Tree, file: str | None = None):
        import json
        self.fh = fh
        self.tree = tree
        self._before = {k: _copy(v) for k, v in _variables(tree).items()}
        fh.write(json.dumps(describe(tree, file), ensure_ascii=False, separators=(",", ":"))
                 + "\n")

    def write(self, tick_no: int, status: str, tracer: Tracer) -> None:
        import json
        events, decisions = tracer.take()
        logs, tracer.logs[:] = list(tracer.logs), []
        tree = self.tree
        shown = "ERROR" if status in ("error", "interrupted") else status.upper()
        rec: dict[str, Any] = {"tick": tick_no, "status": shown, "events": events,
                               "open": [n.id for n in tree.stack.nodes]}
        now = _variables(tree)
        changes = [{"scope": "tree", "key": k, "value": jsonable(v)} for k, v in now.items()
                   if k not in self._before or not _same(self._before[k], v)]
        changes += [{"scope": "tree", "key": k, "value": None} for k in self._before
                    if k not in now]
        if changes:
            rec["blackboard"] = changes
        self._before = {k: _copy(v) for k, v in now.items()}
        if decisions:
            rec["decisions"] = decisions
        if tracer.last_updates:
            rec["updates"] = tracer.last_updates
        if getattr(tracer, "last_dropped", 0):
            rec["dropped"] = tracer.last_dropped
        if logs:
            rec["logs"] = logs
        if tree.exhausted:
            rec["error"] = tree.exhausted
        elif status == "interrupted":
            rec["error"] = "the tree was interrupted (a node threw: see the logs)"
        self.fh.write(json.dumps(rec, ensure_ascii=False, default=_default,
                                 separators=(",", ":")) + "\n")


def _copy(v: Any) -> Any:
    import copy
    return copy.deepcopy(v) if isinstance(v, (dict, list)) else v
