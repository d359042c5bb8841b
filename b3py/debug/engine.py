"""The debugger's engine: pause points around every node, breakpoints, forced results, edits,
and the record of every change so that a run can be made again, exactly, with or without one.

A debugged tree runs traced (``Tree.trace``) with each node's own work wrapped: the classic
node's ``tick`` hook, the v2 node's ``on_tick``, a learning node's ``decide``. Each wrapper is a
*point* (before the node's work, after it, and a learning node's decision) where the engine
applies what was asked for (a change made at this point of this tick in an earlier run), checks
the breakpoints, and pauses if one holds: the ticking thread then waits until a command lets it
go on. Nothing of this is on the tree when no debugger is attached: detaching restores the
drivers the tree had.

Points are numbered within a tick (1, 2, ...): a change is kept as (tick, point), which is where
it is applied again when the run is made anew (``Session(changes=...)``): the same seeded run
with the same changes gives the same trace.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable
from typing import Any

from b3py.base.errors import ConfigError
from b3py.traces.events import Tracer, jsonable

#: the statuses a forced result may take (the trace's names)
STATUS_NAMES = ("SUCCESS", "FAILURE", "RUNNING", "ERROR")
#: the kinds of change a session records and a new run applies
CHANGE_KINDS = ("force", "unforce", "set", "choose")


class DebugError(ConfigError):
    """A command the debugger cannot carry out (it names what was expected)."""


# ---- trees of either line ---------------------------------------------------------------
class _Adapter:
    """What the engine needs of a tree of one line: ``hook`` is the node method that does the
    node's work (its first argument the tick, or the v2 tree), wrapped between two points."""

    hook = ""
    tree: Any

    def nodes(self) -> list:
        return list(self.tree.nodes())

    def wrap(self, node: Any, point: Callable) -> None:
        real = getattr(node, self.hook)

        def work(ctx: Any, *rest: Any) -> Any:  # the node's work, between its points
            forced = point(node, "before", None, ctx)
            s = real(ctx, *rest) if forced is None else forced
            return point(node, "after", s, ctx)
        setattr(node, self.hook, work)

    def unwrap(self, node: Any) -> None:
        node.__dict__.pop(self.hook, None)

    def retrace(self, tracer: Any) -> None:
        self.tree.trace(tracer)


class _Classic(_Adapter):
    """A classic tree and one agent's blackboard."""

    kind, hook = "classic", "tick"

    def __init__(self, tree: Any, blackboard: Any) -> None:
        from b3py.core.blackboard import Blackboard
        self.tree = tree
        self.blackboard = blackboard if blackboard is not None else Blackboard()

    @staticmethod
    def status_in(name: str) -> Any:
        from b3py.core.status import Status
        return Status[name]

    @staticmethod
    def status_out(s: Any) -> str:
        from b3py.core.status import status_name
        return status_name(s)

    def tick(self, target: Any) -> Any:
        return self.tree.tick(target, self.blackboard)

    def writer(self, out: Any, file: str | None) -> Any:
        from b3py.traces.trace import TraceWriter
        return TraceWriter(out, self.tree, self.blackboard, file)

    def path(self, ctx: Any) -> list[str]:
        if ctx is not None:
            return [n.id for n in ctx._stack]
        return [n.id for n in self.tree.memory(self.blackboard).open_nodes]

    def values(self) -> list[dict]:
        from b3py.traces.trace import _snapshot
        rows = []
        for (scope, _tid, nid, key), v in _snapshot(self.blackboard).items():
            if _tid not in (None, self.tree.id):
                continue
            row = {"scope": scope, "key": key, "value": jsonable(v)}
            if nid is not None:
                row["node"] = nid
            rows.append(row)
        return rows

    def get(self, scope: str, key: str, node: str | None) -> Any:
        bb, tid = self.blackboard, self.tree.id
        if scope == "global":
            return bb.get(key)
        return bb.get(key, tid, node if scope == "node" else None)

    def set(self, scope: str, key: str, value: Any, node: str | None) -> None:
        bb, tid = self.blackboard, self.tree.id
        if scope == "global":
            bb.set(key, value)
        else:
            bb.set(key, value, tid, node if scope == "node" else None)

    def observe(self, node: Any, ctx: Any) -> tuple:
        return node.observe(ctx)


class _V2(_Adapter):
    """A Behavior3 v2 tree (one agent: its own stack and blackboard)."""

    kind, hook = "v2", "on_tick"

    def __init__(self, tree: Any) -> None:
        self.tree = tree

    @staticmethod
    def status_in(name: str) -> str:
        return name.lower()  # (1.3.0's statuses: success, failure, running, error)

    @staticmethod
    def status_out(s: Any) -> str:
        return "ERROR" if s in ("error", "interrupted") else str(s).upper()

    def tick(self, target: Any) -> Any:
        return self.tree.tick()

    def writer(self, out: Any, file: str | None) -> Any:
        from b3py.traces.v2 import V2TraceWriter
        return V2TraceWriter(out, self.tree, file)

    def path(self, ctx: Any) -> list[str]:
        return [n.id for n in self.tree.stack.nodes]

    def values(self) -> list[dict]:
        from b3py.traces.v2 import _variables
        return [{"scope": "tree", "key": k, "value": jsonable(v)}
                for k, v in _variables(self.tree).items()]

    def get(self, scope: str, key: str, node: str | None) -> Any:
        return self.tree.blackboard.get(key)

    def set(self, scope: str, key: str, value: Any, node: str | None) -> None:
        if scope != "tree":
            raise DebugError(f"scope {scope!r}: a v2 tree's variables are in its one blackboard "
                             "(scope 'tree')")
        self.tree.blackboard.set(key, value)

    def observe(self, node: Any, ctx: Any) -> tuple:
        return node.observe_v2(self.tree)


def _adapter(tree: Any, blackboard: Any) -> Any:
    from b3py.v2.runtime import Tree as V2Tree
    if isinstance(tree, V2Tree):
        if blackboard is not None:
            raise DebugError("a v2 tree has its own blackboard: attach it without one")
        return _V2(tree)
    return _Classic(tree, blackboard)


class _Lines(list):
    """Trace lines kept in memory: the trace writers write here as to a file."""

    def write(self, text: str) -> None:
        for ln in text.split("\n"):
            if ln:
                self.append(ln)

    def close(self) -> None:  # (file-like)
        pass


class _DebugTracer(Tracer):
    """The tracer of a debugged tree: a learning node's decision is a point too."""

    def __init__(self, engine: Debugger) -> None:
        super().__init__()
        self.engine = engine

    def decision(self, node_id: str, info: dict) -> None:
        super().decision(node_id, info)
        s = self.engine._current
        if s is not None:
            s._decision(node_id, info)


# ---- breakpoints --------------------------------------------------------------------------
_OPS: dict[str, Callable[[Any, Any], bool]] = {
    "==": lambda a, b: a == b, "!=": lambda a, b: a != b,
    "<": lambda a, b: a < b, "<=": lambda a, b: a <= b,
    ">": lambda a, b: a > b, ">=": lambda a, b: a >= b,
}


class Breakpoint:
    """Where to pause: at a node (before its work, or after it, optionally only when it
    returns a status), when a learning node explores, when a blackboard condition becomes
    true, or at a tick; each optionally for one agent and from one tick on."""

    def __init__(self, spec: dict) -> None:
        self.spec = dict(spec)
        self.node: str | None = spec.get("node")
        self.status: str | None = spec.get("status")
        self.when: str = spec.get("when") or ("after" if self.status else "before")
        self.explore = bool(spec.get("explore"))
        self.tick: int | None = spec.get("tick")
        self.agent: str | None = spec.get("agent")
        self.cond: dict | None = spec.get("blackboard")
        self._held: dict[str, bool] = {}  # per agent: the condition held at the last point

    def hits(self, s: Session, node: Any, when: str, value: Any) -> str | None:
        """Why ``s`` pauses at this point, or None."""
        if self.agent is not None and self.agent != s.name:
            return None
        if self.tick is not None and s.tick_no < self.tick:
            return None
        if self.explore:
            if when == "decision" and value.get("explored") and self.node in (None, node.id):
                return f"{_label(node)} explored: it chose {value.get('choice')}"
            return None
        if self.cond is not None:
            if when != "before":
                return None
            c = self.cond
            try:
                now = s._a.get(c.get("scope", "global"), c["key"], c.get("node"))
                ok = bool(_OPS[c.get("op", "==")](now, c.get("value")))
            except TypeError:
                ok = False
            was = self._held.get(s.name, False)
            self._held[s.name] = ok
            if ok and not was:
                return (f"blackboard {c['key']} {c.get('op', '==')} "
                        f"{json.dumps(c.get('value'))} (it is {json.dumps(jsonable(now))})")
            return None
        if self.node is None:  # a tick breakpoint: the first point of that tick
            if s.hit == 1 and self.tick == s.tick_no:
                return f"tick {s.tick_no}"
            return None
        if node.id != self.node or when != self.when:
            return None
        if when == "after" and self.status is not None and s._a.status_out(value) != self.status:
            return None
        return (f"{when} {_label(node)}" + (f" (it returned {self.status})"
                                            if self.status else ""))


def title_of(node: Any) -> str:
    """A node's title as its editor shows it (a v2 node's ``desc``, else its name)."""
    t = getattr(node, "title", None)
    if not t:
        cfg = getattr(node, "cfg", None)
        t = (cfg.get("desc") if isinstance(cfg, dict) else None) or getattr(node, "name", "")
    return str(t)


def _label(node: Any) -> str:
    return f"{title_of(node)} [{node.id}]"


# ---- one agent ----------------------------------------------------------------------------
class Session:
    """One agent of a tree under the debugger: tick it with ``session.tick(target)`` instead of
    ``tree.tick(target, blackboard)``. Made without a debugger (``Session(tree, changes=...)``)
    it pauses nowhere and applies the recorded ``changes``: the run made again."""

    def __init__(self, tree: Any, blackboard: Any = None, *, name: str | None = None,
                 file: str | None = None, changes: list[dict] | None = None,
                 rerun: Callable[[list[dict]], list[str]] | None = None,
                 debugger: Debugger | None = None) -> None:
        self.debugger = debugger if debugger is not None else Debugger()
        self.name = name or f"agent {len(self.debugger.sessions) + 1}"
        if self.name in self.debugger.sessions:
            raise DebugError(f"an agent named {self.name!r} is attached already")
        self._a = _adapter(tree, blackboard)
        self.tree = tree
        self.blackboard = getattr(self._a, "blackboard", None)
        self.kind = self._a.kind
        self.file = file
        self.rerun = rerun
        self.nodes = {n.id: n for n in self._a.nodes()}
        #: changes to apply again, by (tick, point); those made here are added to ``changes``
        self._todo: dict[tuple[int, int], list[dict]] = {}
        for c in changes or ():
            check_change(c, self)
            self._todo.setdefault((c["tick"], c["at"]), []).append(dict(c))
        self.changes: list[dict] = []
        self.forced: dict[str, dict] = {}  # node id -> {"status", "always"}
        self._choose: dict[str, int] = {}  # node id -> the choice its next decision takes
        self.tick_no = 0
        self.hit = 0
        self.lines = _Lines()
        self.paused: dict | None = None
        self.finished = False
        self.mode = "run"  # "run", "node" (pause at the next point), "tick" (at the next tick)
        self.whatifs: list[dict] = []
        self._ctx: Any = None
        self._ticking = False  # a tick is under way (in the ticking thread)
        self._forced_now: list[dict] = []
        self.debugger._attach(self)
        self._writer = self._a.writer(self.lines, file)

    # ---- ticking ------------------------------------------------------------------------
    def tick(self, target: Any = None) -> Any:
        """Tick the agent once (pausing where the debugger says); the status, as the tree's."""
        d = self.debugger
        self.tick_no += 1
        self.hit = 0
        if self.mode == "tick":
            self.mode = "node"
        d._current = self
        self._ticking = True
        try:
            s = self._a.tick(target)
        finally:
            d._current = None
            self._ctx = None
            self._ticking = False
        self._writer.write(self.tick_no, s, d.tracer_of(self))
        if self._forced_now:
            last = json.loads(self.lines[-1])
            last["forced"] = self._forced_now
            self.lines[-1] = json.dumps(last, ensure_ascii=False, separators=(",", ":"))
            self._forced_now = []
        d._changed()
        return s

    def close(self, target: Any = None, blackboard: Any = None) -> None:
        """Close what the agent left open (a classic tree: ``tree.close``, e.g. at an episode's
        end), recorded as the trace's closed line; a drop-in for ``tree.close(target, bb)``."""
        if self.kind != "classic":
            raise DebugError("close: a v2 tree has no close (interrupt it)")
        self.tree.close(target, self.blackboard)
        self._writer.write(self.tick_no, None, self.debugger.tracer_of(self), closed=True)
        self.debugger._changed()

    def finish(self, wait: bool = True) -> None:
        """The run is over: with a client attached, pause at its end (the page can still look
        back and ask what-if questions) until told to go on."""
        self.finished = True
        if wait and self.debugger.server is not None:
            self._pause({"when": "end", "reason": "the run is over", "tick": self.tick_no})
        self.debugger._changed()

    # ---- points -------------------------------------------------------------------------
    def _point(self, node: Any, when: str, value: Any, ctx: Any) -> Any:
        self.hit += 1
        self._ctx = ctx
        if self._todo:
            todo = self._todo.pop((self.tick_no, self.hit), None)
            if todo:
                for c in todo:
                    self._apply(c, record=True)
        d = self.debugger
        why = None
        if d.breakpoints or self.mode == "node":
            for bp in d.breakpoints:
                why = bp.hits(self, node, when, value)
                if why:
                    break
            if why is None and self.mode == "node":
                why = "a step"
            if why:
                info = {"tick": self.tick_no, "point": self.hit, "node": node.id,
                        "when": when, "reason": why}
                if when == "after":
                    info["status"] = self._a.status_out(value)
                self._pause(info)
        f = self.forced.get(node.id)
        if f is None:
            return value
        if not f["always"]:
            del self.forced[node.id]
        self._forced_now.append({"node": node.id, "status": f["status"], "when": when})
        return self._a.status_in(f["status"])

    def _decision(self, node_id: str, info: dict) -> None:
        node = self.nodes.get(node_id)
        if node is None:
            return
        self.hit += 1
        if self._todo:
            todo = self._todo.pop((self.tick_no, self.hit), None)
            if todo:
                for c in todo:
                    self._apply(c, record=True)
        for bp in self.debugger.breakpoints:
            why = bp.hits(self, node, "decision", info)
            if why:
                self._pause({"tick": self.tick_no, "point": self.hit, "node": node_id,
                             "when": "decision", "reason": why, "decision": jsonable(info)})
                break

    def _decided(self, node: Any, a: int) -> int:
        """A learning node's choice, or the one it was told to take."""
        b = self._choose.pop(node.id, None)
        if b is None:
            return a
        decs = self.debugger.tracer_of(self).decisions
        if decs and decs[-1].get("node") == node.id:
            decs[-1]["choice"] = node.choices[b]
            decs[-1]["forced"] = True
        return b

    # ---- pausing ------------------------------------------------------------------------
    def _pause(self, info: dict) -> None:
        d = self.debugger
        if d.server is None and not d.pause_offline:
            return  # nobody to let it go on
        with d._cond:
            self.paused = info
            self.mode = "run"
            d._version += 1
            d._cond.notify_all()
            while self.paused is not None and not d._closed:
                d._cond.wait(0.5)

    def resume(self, how: str = "continue") -> None:
        """Go on: ``continue`` (to the next breakpoint), ``step`` (to the next point: before
        or after a node, or a decision), ``tick`` (to the first point of the next tick)."""
        if how not in ("continue", "step", "tick"):
            raise DebugError(f"resume {how!r}: expected continue, step or tick")
        if self.paused is None:
            raise DebugError(f"{self.name} is not paused")
        self.mode = {"continue": "run", "step": "node", "tick": "tick"}[how]
        self.paused = None

    # ---- changes ------------------------------------------------------------------------
    def change(self, c: dict) -> dict:
        """Apply a change now (the agent is paused, or has not started): force or unforce a
        node's result, set a blackboard value, choose a learning node's next choice. It is
        recorded at the current point, where a new run applies it again."""
        if self.paused is None and self.tick_no > 0 and not self.finished:
            raise DebugError(f"{self.name} is running: pause it before changing anything "
                             "(a change while it runs would land at no reproducible point)")
        c = dict(c)
        if self.tick_no == 0 or self.finished or (self.paused or {}).get("when") == "end":
            c["tick"], c["at"] = self.tick_no + 1, 1  # at the first point of the next tick
            check_change(c, self)
            self._todo.setdefault((c["tick"], c["at"]), []).append(c)
            return c
        c["tick"], c["at"] = self.tick_no, self.hit
        check_change(c, self)
        self._apply(c, record=True)
        return c

    def _apply(self, c: dict, record: bool) -> None:
        kind = c["kind"]
        if kind == "force":
            self.forced[c["node"]] = {"status": c["status"], "always": bool(c.get("always"))}
        elif kind == "unforce":
            self.forced.pop(c["node"], None)
        elif kind == "set":
            self._a.set(c.get("scope", "global"), c["key"], c.get("value"), c.get("node"))
        else:  # choose
            node = self.nodes[c["node"]]
            self._choose[c["node"]] = _choice_index(node, c["choice"])
        if record:
            self.changes.append(c)

    # ---- what the page shows -------------------------------------------------------------
    def state(self) -> dict:
        """What the page shows. While the agent runs (in another thread) only what it does not
        change under the reader: its blackboard is read when it is paused or done."""
        d = self.debugger
        ctx = self._ctx if self.paused is not None else None
        tracer = d.tracer_of(self)
        running = self.paused is None and self._ticking
        out: dict[str, Any] = {
            "agent": self.name, "kind": self.kind, "tick": self.tick_no,
            "ticks": len(self.lines) - 1, "paused": self.paused, "finished": self.finished,
            "path": self._a.path(ctx) if self.paused and self.paused.get("when") != "end"
            else [], "blackboard": None if running else _read(self._a.values),
            "forced": _items(self.forced), "changes": list(self.changes),
            "whatifs": len(self.whatifs), "breakpoints": [b.spec for b in d.breakpoints]}
        if self.paused is not None and self.paused.get("when") != "end":
            out["events"] = list(tracer.events)
            out["decisions"] = jsonable(list(tracer.decisions))
        return out

    def qvalues(self, node_id: str) -> dict:
        """A learning node's Q-values in the state it sees now (nothing is added to its table)."""
        node = self._learning(node_id)
        if self.paused is None or self._ctx is None:
            raise DebugError(f"{self.name} is not paused inside a tick: the state a learning "
                             "node sees is read from the tick")
        from b3py.learning.nodes import plain
        s = self._a.observe(node, self._ctx)
        row = node.q.get(s)
        q = list(row) if row is not None else [float(node.q0)] * len(node.choices)
        return {"node": node_id, "state": jsonable(plain(s)), "choices": list(node.choices),
                "q": q, "seen": row is not None, "epsilon": node.current_epsilon()}

    def _learning(self, node_id: str) -> Any:
        node = self.nodes.get(node_id)
        if node is None or not hasattr(node, "decide"):
            raise DebugError(f"node {node_id!r}: expected a learning node of {self.name}")
        return node

    # ---- what if ------------------------------------------------------------------------
    def whatif(self, changes: list[dict]) -> dict:
        """Make the run again from the start with ``changes`` (each at its tick and point, or
        at the first point of its tick), beside the run made again with the recorded changes
        only; the first tick where the two differ."""
        if self.rerun is None:
            raise DebugError(f"{self.name} was attached without a way to run it again "
                             "(attach(..., rerun=...)): no what-if")
        new = []
        for c in changes:
            c = dict(c)
            c.setdefault("at", 1)
            check_change(c, self)
            new.append(c)
        if not new:
            raise DebugError("what-if: expected at least one change")
        start = min(c["tick"] for c in new)
        base = list(self.rerun(list(self.changes)))
        other = list(self.rerun([c for c in self.changes if c["tick"] < start] + new))
        recorded = list(self.lines)
        n = len(recorded)
        first = None
        for i in range(1, max(len(base), len(other))):
            a = base[i] if i < len(base) else None
            b = other[i] if i < len(other) else None
            if a is None or b is None or json.loads(a) != json.loads(b):
                first = i
                break
        w = {"index": len(self.whatifs), "changes": new, "from": start, "first_difference": first,
             "reproduces": [json.loads(x) for x in base[1:n]] == [json.loads(x)
                                                                  for x in recorded[1:n]],
             "statuses": [[json.loads(a)["status"] if a else None,
                           json.loads(b)["status"] if b else None]
                          for a, b in _pairs(base[1:], other[1:])]}
        if first is not None:
            w["recorded_line"] = json.loads(base[first]) if first < len(base) else None
            w["whatif_line"] = json.loads(other[first]) if first < len(other) else None
        self.whatifs.append({"summary": w, "base": base, "new": other})
        return w


def _read(make: Callable[[], Any]) -> Any:
    """``make()``, again if the agent's thread changed a dict's size under it (between ticks
    the user's own code may touch the blackboard); None if it keeps changing."""
    for _ in range(10):
        try:
            return make()
        except RuntimeError:
            continue
    return None


def _items(forced: dict) -> list[dict]:
    """The forced results, read while the ticking thread may take a "once" one away."""
    return _read(lambda: [{"node": k, **v} for k, v in list(forced.items())]) or []


def _pairs(a: list, b: list) -> list:
    return [(a[i] if i < len(a) else None, b[i] if i < len(b) else None)
            for i in range(max(len(a), len(b)))]


def _choice_index(node: Any, choice: Any) -> int:
    choices = list(node.choices)
    if type(choice) is int and 0 <= choice < len(choices):
        return choice
    if choice in choices:
        return choices.index(choice)
    raise DebugError(f"choice {choice!r}: expected one of {choices} (or an index)")


def check_change(c: Any, s: Session) -> None:
    """A change as the debugger records and applies it, or a DebugError saying what is wrong."""
    if not isinstance(c, dict):
        raise DebugError(f"a change must be an object, got {type(c).__name__}")
    kind = c.get("kind")
    if kind not in CHANGE_KINDS:
        raise DebugError(f"change kind {kind!r}: expected one of {', '.join(CHANGE_KINDS)}")
    for k in ("tick", "at"):
        v = c.get(k)
        if type(v) is not int or v < 1:
            raise DebugError(f"change {k} {v!r}: expected a whole number from 1 on")
    if kind in ("force", "unforce", "choose") and c.get("node") not in s.nodes:
        raise DebugError(f"change node {c.get('node')!r}: no such node in {s.name}'s tree")
    if kind == "force" and c.get("status") not in STATUS_NAMES:
        raise DebugError(f"force status {c.get('status')!r}: expected one of "
                         f"{', '.join(STATUS_NAMES)}")
    if kind == "set":
        if not isinstance(c.get("key"), str) or not c["key"]:
            raise DebugError("set: expected a key (a non-empty string)")
        scope = c.get("scope", "global" if s.kind == "classic" else "tree")
        if scope not in ("global", "tree", "node"):
            raise DebugError(f"set scope {scope!r}: expected global, tree or node")
        if scope == "node" and c.get("node") not in s.nodes:
            raise DebugError(f"set node {c.get('node')!r}: a node-scope key needs a node of the "
                             "tree")
        c.setdefault("scope", scope)
        try:
            json.dumps(c.get("value"), allow_nan=False)
        except (TypeError, ValueError):
            raise DebugError("set value: expected a JSON value") from None
    if kind == "choose":
        _choice_index(s._learning(c["node"]), c.get("choice"))


# ---- the debugger ---------------------------------------------------------------------------
class Debugger:
    """Agents, breakpoints and the server the page and scripts talk to."""

    def __init__(self, breakpoints: list[Breakpoint] | None = None) -> None:
        self.sessions: dict[str, Session] = {}
        self.breakpoints: list[Breakpoint] = list(breakpoints or [])
        self.server: Any = None
        self.pause_offline = False  # (tests) pause even with no server
        self._cond = threading.Condition()
        self._version = 0
        self._closed = False
        self._current: Session | None = None
        self._trees: dict[int, dict] = {}  # id(tree) -> {"tracer", "sessions", "previous"}

    def attach(self, tree: Any, blackboard: Any = None, *, name: str | None = None,
               file: str | None = None, rerun: Callable[[list[dict]], list[str]] | None = None,
               changes: list[dict] | None = None) -> Session:
        """Put one agent under the debugger (several agents of one tree: one call each)."""
        return Session(tree, blackboard, name=name, file=file, rerun=rerun, changes=changes,
                       debugger=self)

    def _attach(self, s: Session) -> None:
        key = id(s.tree)
        w = self._trees.get(key)
        if w is None:
            w = self._trees[key] = {"tracer": _DebugTracer(self), "sessions": [],
                                    "previous": s.tree.tracer, "tree": s.tree}
            for n in s._a.nodes():
                s._a.wrap(n, self._point)
                if hasattr(n, "decide") and hasattr(n, "choices"):
                    self._wrap_decide(n)
            s._a.retrace(w["tracer"])
        w["sessions"].append(s)
        self.sessions[s.name] = s
        self._changed()

    def _point(self, node: Any, when: str, value: Any, ctx: Any) -> Any:
        s = self._current
        if s is None:  # an agent of a debugged tree ticked outside its session
            if when == "before":
                return None
            return value
        return s._point(node, when, value, ctx)

    def _wrap_decide(self, node: Any) -> None:
        real = node.decide

        def decide(t: Any, s: tuple, allowed: Any = None) -> int:
            a = real(t, s) if allowed is None else real(t, s, allowed)  # (allowed: a mask's)
            cur = self._current
            return a if cur is None else cur._decided(node, a)
        node.decide = decide

    def tracer_of(self, s: Session) -> Tracer:
        return self._trees[id(s.tree)]["tracer"]

    def detach(self, s: Session) -> None:
        """Take an agent from the debugger; the last agent of a tree gives the tree back its
        own drivers (and the tracer it had)."""
        self.sessions.pop(s.name, None)
        w = self._trees.get(id(s.tree))
        if w is None:
            return
        w["sessions"].remove(s)
        if not w["sessions"]:
            for n in s._a.nodes():
                s._a.unwrap(n)
                n.__dict__.pop("decide", None)
            s._a.retrace(w["previous"])
            del self._trees[id(s.tree)]
        self._changed()

    def _changed(self) -> None:
        with self._cond:
            self._version += 1
            self._cond.notify_all()

    def wait(self, since: int, timeout: float) -> int:
        """Block until something changed after version ``since`` (or ``timeout``)."""
        with self._cond:
            if self._version <= since:
                self._cond.wait(timeout)
            return self._version

    def close(self) -> None:
        """Let every paused agent go, stop the server, detach every agent."""
        with self._cond:
            self._closed = True
            for s in self.sessions.values():
                s.paused = None
            self._version += 1  # (a long poll in flight answers now, not at its timeout)
            self._cond.notify_all()
        if self.server is not None:
            self.server.shutdown()
            self.server.drain()  # (the answer to the command that ended the run, say)
            self.server.server_close()
            self.server = None
        for s in list(self.sessions.values()):
            self.detach(s)

    def __enter__(self) -> Debugger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["Debugger", "Session", "Breakpoint", "DebugError", "check_change"]
