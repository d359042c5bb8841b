"""Tracing: a trace that describes itself, as JSON lines (``schemas/trace.schema.json``).

The first line is a header: the format, b3py's version, the file the tree came from and the
tree as loaded (every node's id, name, title with templates filled, category, children,
properties, editor position; subtree blocks with the tree they expand; learning nodes marked),
so a trace alone is enough to draw the tree. Then one line per tick: the root's status, every
hook call in order (the ``events`` the oracle tests compare with behavior3js), each visited
node's status, the nodes still open after the tick, the blackboard changes the tick made, and
the learning nodes' decisions and updates. Tracing is off unless a tracer is attached; the
untraced drivers have no tracing code in them.
"""

from __future__ import annotations

import json
from typing import IO, Any

from b3py.core.status import status_name
from b3py.traces.events import FORMAT, VERSION, Tracer, _default, _same, jsonable  # noqa: F401


def describe(tree: Any, file: str | None = None) -> dict:
    """The header line: the tree as loaded, enough to draw it."""
    from b3py._version import __version__
    from b3py.core.node import SubTree
    from b3py.learning.nodes import _Learner
    nodes = []
    for n in tree.nodes():
        kids = n.children or ([n.child] if n.child is not None else [])
        e: dict[str, Any] = {"id": n.id, "name": type(n).name, "title": n.display_title(),
                             "category": n.category, "children": [k.id for k in kids],
                             "properties": jsonable(dict(n.properties))}
        if isinstance(n.display, dict):
            e["display"] = {k: n.display[k] for k in ("x", "y") if k in n.display}
        if isinstance(n, SubTree):
            e["subtree"] = n.tree_id
        if isinstance(n, _Learner):
            e["learning"] = True
            e["choices"] = list(n.choices)
        nodes.append(e)
    return {"format": FORMAT, "version": VERSION, "b3py": __version__, "file": file,
            "tree": {"id": tree.file_id or tree.id, "title": tree.title,
                     "root": tree.root.id if tree.root is not None else None, "nodes": nodes}}


def _snapshot(bb: Any) -> dict[tuple, Any]:
    """Every key of a blackboard by (scope, tree, node, key), values as they are now."""
    out: dict[tuple, Any] = {("global", None, None, k): v for k, v in bb._base.items()}
    for tid, mem in bb._trees.items():
        for k, v in mem.values.items():
            out[("tree", tid, None, k)] = v
        for nid, d in mem.nodes.items():
            for k, v in d.items():
                out[("node", tid, nid, k)] = v
        for nid in mem.coded:  # a Mem composite's running child is in its open flag
            v = mem.running_child(nid)
            if v is not None:
                out[("node", tid, nid, "runningChild")] = v
    return out


class TraceWriter:
    """Writes the header (with ``tree``), then one JSON object per tick."""

    def __init__(self, fh: IO[str], tree: Any = None, blackboard: Any = None,
                 file: str | None = None):
        self.fh = fh
        self.tree = tree
        self.bb = blackboard
        self._before = _snapshot(blackboard) if blackboard is not None else {}
        if tree is not None:
            head = json.dumps(describe(tree, file), ensure_ascii=False, separators=(",", ":"))
            fh.write(head + "\n")

    def write(self, tick_no: int, status: Any, tracer: Tracer, closed: bool = False) -> None:
        """One tick's line; ``closed``: the line of ``tree.close`` (the episode's end), with
        the close hooks and the updates of interrupted choices."""
        events, decisions = tracer.take()
        rec: dict[str, Any] = {"tick": tick_no, "status": "CLOSED" if closed else
                               status_name(status), "events": events}
        if closed:
            rec["closed"] = True
        # each visited node's status is its ``tick`` event (["tick", id, status]): not repeated
        if self.tree is not None and self.bb is not None:
            mem = self.tree.memory(self.bb)
            rec["open"] = [n.id for n in mem.open_nodes]
        if self.bb is not None:
            now = _snapshot(self.bb)
            changes = []
            for key, v in now.items():
                if key not in self._before or not _same(self._before[key], v):
                    scope, tid, nid, k = key
                    c: dict[str, Any] = {"scope": scope, "key": k, "value": jsonable(v)}
                    if nid is not None:
                        c["node"] = nid
                    changes.append(c)
            if changes:
                rec["blackboard"] = changes
            self._before = {k: (dict(v) if isinstance(v, dict) else
                                list(v) if isinstance(v, list) else v) for k, v in now.items()}
        if decisions:
            rec["decisions"] = decisions
        if tracer.last_updates:
            rec["updates"] = tracer.last_updates
        if getattr(tracer, "last_dropped", 0):
            rec["dropped"] = tracer.last_dropped  # events past Tracer.max_events, not written
        if self.tree is not None and self.tree.exhausted:
            rec["error"] = self.tree.exhausted
        self.fh.write(json.dumps(rec, ensure_ascii=False, default=_default,
                                 separators=(",", ":")) + "\n")


def _is_v2(tree: Any) -> bool:
    from b3py.v2.runtime import Tree as V2Tree
    return isinstance(tree, V2Tree)


class record:
    """Record a tree's ticks to a trace file: ``with b3py.record(tree, "run.jsonl") as rec:``
    then ``rec.tick(target)`` in the game loop (one blackboard per recorder, or pass yours).
    ``b3py view``-ready traces from an app in two lines."""

    def __init__(self, tree: Any, path: str, blackboard: Any = None, file: str | None = None):
        from b3py.core.blackboard import Blackboard
        self.tree = tree
        self.path = path
        self.blackboard = blackboard if blackboard is not None else Blackboard()
        src = getattr(tree, "source", None)
        self.file = file if file is not None else (getattr(src, "file", None) if src else None)
        self.n = 0

    def __enter__(self) -> record:
        self.tracer = Tracer()
        self._previous = self.tree.tracer
        self.tree.trace(self.tracer)
        self.fh = open(self.path, "w", encoding="utf-8")  # noqa: SIM115
        if _is_v2(self.tree):
            from b3py.traces.v2 import V2TraceWriter
            self.writer: Any = V2TraceWriter(self.fh, self.tree, self.file)
        else:
            self.writer = TraceWriter(self.fh, self.tree, self.blackboard, self.file)
        return self

    def tick(self, target: Any = None) -> Any:
        """One tick, written to the trace. A Behavior3 v2 tree ticks with no target (its
        blackboard is its own); advance its context's time between ticks as usual."""
        self.n += 1
        s = self.tree.tick() if _is_v2(self.tree) else self.tree.tick(target, self.blackboard)
        self.writer.write(self.n, s, self.tracer)
        return s

    def __exit__(self, *exc: object) -> None:
        self.fh.close()
        self.tree.trace(self._previous)


class TraceLines:
    """A trace file read for showing: its complete, checked lines (the header first), and a
    warning when the last line was cut short (a run killed while writing)."""

    def __init__(self, lines: list[str], warning: str | None, error: str | None = None):
        self.lines = lines
        self.warning = warning
        self.error = error  # (strict=False) the first bad line's problem; lines stop before it


def check_lines(text: str, file: str, start: int = 1, header: bool = True,
                strict: bool = True) -> TraceLines:
    """Every line of a trace's ``text`` checked against ``schemas/trace.schema.json`` (line
    ``start`` on; ``header``: the first must be the header): ConfigError naming the first bad
    line by number and what is wrong in it. A last line without its newline that does not parse
    is a cut-off write: dropped, with a warning. ``strict=False``: no exception; the lines stop
    before the first bad one, whose problem is ``.error``."""
    from b3py.base.errors import ConfigError
    raw = text.split("\n")
    cut = raw.pop() if raw else ""  # after the last newline: "" when the file ends with one
    warning = None
    if cut.strip():
        try:
            json.loads(cut)
            raw.append(cut)  # complete, only missing its newline
        except ValueError:
            warning = (f"{file} line {start + len(raw)}: the last line is cut short (a run "
                       f"stopped while writing it?): showing the {max(0, len(raw) - 1):,} "
                       "complete ticks before it")
    good: list[str] = []
    for i, ln in enumerate(raw, start):
        if not ln.strip():
            continue
        why = _line_problem(ln, f"{file} line {i}", header and not good)
        if why is not None:
            if strict:
                raise ConfigError(why)
            return TraceLines(good, warning, why)
        good.append(ln)
    return TraceLines(good, warning)


def line_problems(ln: str, where: str, first: bool) -> list:
    """Every problem of one trace line (``where``: "FILE line N"; ``first``: it must be the
    header), as ``Problem``s: what ``b3py view`` stops at and ``b3py validate`` lists."""
    from b3py.base import schemas
    from b3py.base.errors import LoadError, Problem
    from b3py.base.jsonfile import parse_json
    try:
        rec = parse_json(ln, where)
    except LoadError as e:
        return [Problem(p.file, p.pointer, f"not JSON ({p.message})" if not p.pointer
                        else p.message) for p in e.problems]
    is_head = isinstance(rec, dict) and rec.get("format") == "b3py-trace"
    if first and not is_head:
        return [Problem(where, "", "a trace starts with its header ({\"format\": "
                        "\"b3py-trace\", ...}): this is not a b3py trace, or an older one; write "
                        "one with b3py tick --trace, b3py trials --trace-trial N or b3py.record")]
    if is_head and not first:
        return [Problem(where, "", "a second trace header: one trace per file")]
    return list(schemas.check(rec, "trace.schema.json", where))


def _line_problem(ln: str, where: str, first: bool) -> str | None:
    probs = line_problems(ln, where, first)
    if not probs:
        return None
    p = probs[0]
    more = f" (and {len(probs) - 1} more problem(s) on this line)" if len(probs) > 1 else ""
    return (f"{p.file}: {p.message}" if not p.pointer else f"{p}") + more
