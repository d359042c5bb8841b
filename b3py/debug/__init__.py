"""The live debugger (``docs/debugger.md``): pause a tree at breakpoints, step it, force a
node's result, edit its blackboard, look at a learning node's Q-values, and make the run again
with a change ("what if") beside the recorded one.

    import b3py.debug
    s = b3py.debug.attach(tree, blackboard, port=8766)   # the page: http://127.0.0.1:8766/
    for frame in game:
        s.tick(world)                                      # instead of tree.tick(world, bb)

A run made again with the changes a session recorded (``s.changes``) gives the same trace:
``b3py.debug.Session(tree, blackboard, changes=s.changes)``, ticked the same way.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from b3py.debug.engine import Breakpoint, DebugError, Debugger, Session, check_change


def attach(tree: Any, blackboard: Any = None, *, port: int = 8766, name: str | None = None,
           breakpoints: str | Path | list[dict] | None = None, paused: bool = False,
           rerun: Callable[[list[dict]], list[str]] | None = None,
           file: str | None = None) -> Session:
    """Serve the debugger on 127.0.0.1:``port`` (0: a free one) and attach one agent; tick it
    with the session's ``tick``. ``breakpoints``: a file or a list of breakpoint objects, set
    before the first tick; ``paused``: pause before the first node; ``rerun(changes)``: the
    trace lines of the run made again with those changes (what the what-if needs).
    More agents: ``session.debugger.attach(...)``."""
    from b3py.debug.breakpoints import check_breakpoint, read
    from b3py.debug.server import serve
    d = Debugger()
    s = d.attach(tree, blackboard, name=name, rerun=rerun, file=file)
    try:
        if isinstance(breakpoints, (str, Path)):
            d.breakpoints = read(breakpoints, s.nodes)
        elif breakpoints:
            d.breakpoints = [Breakpoint(check_breakpoint(b, s.nodes, f"/breakpoints/{i}"))
                             for i, b in enumerate(breakpoints)]
        if paused:
            s.mode = "node"
        serve(d, port)
    except BaseException:
        d.close()  # (the tree gets its own drivers back)
        raise
    return s


def replay(tree: Any, blackboard: Any, changes: list[dict], ticks: int,
           target: Any = None, step: Callable[[int], Any] | None = None,
           file: str | None = None) -> list[str]:
    """The trace lines of ``ticks`` ticks with ``changes`` applied where they were made (no
    server, no pause): what an injected fault does, from Python. ``step(i)``, if given, is
    called before tick i (advance a world or a clock) and its result is the tick's target."""
    s = Session(tree, blackboard, changes=changes, file=file)
    try:
        for i in range(1, ticks + 1):
            s.tick(step(i) if step is not None else target)
    finally:
        s.debugger.detach(s)
    return list(s.lines)


__all__ = ["attach", "replay", "Debugger", "Session", "Breakpoint", "DebugError",
           "check_change"]
