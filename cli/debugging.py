"""``tick --debug``: a run under the live debugger (``b3py.debug``, ``docs/debugger.md``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click

from b3py.base.errors import ConfigError

from .common import _show_warnings


def _start(tree: Any, bb: Any, port: int, breakpoints: str | None, file: str,
           rerun: Callable) -> Any:
    import b3py.debug
    try:
        s = b3py.debug.attach(tree, bb, port=port, breakpoints=breakpoints,
                              paused=breakpoints is None, rerun=rerun, file=file,
                              name=str(getattr(tree, "title", None) or getattr(tree, "name", "")
                                       or "agent"))
    except OSError as e:
        raise ConfigError(f"--debug {port}: cannot listen on 127.0.0.1:{port}: "
                          f"{e.strerror or e}") from None
    got = s.debugger.server.server_address[1]
    click.echo(f"debugger: http://127.0.0.1:{got}/ — "
               + ("paused before the first node" if breakpoints is None else
                  f"{len(s.debugger.breakpoints)} breakpoint(s) from {breakpoints}")
               + "; the run ends when you continue past its last tick", err=True)
    return s


def _end(s: Any, trace_path: str | None) -> None:
    s.finish()
    if trace_path:
        from b3py.base.atomic import write_text
        write_text(trace_path, "\n".join(s.lines) + "\n")
    s.debugger.close()


def debug_classic(first: tuple, again: Callable[[], tuple], ticks: int,
                  clock_step: int | None, file: str, port: int, breakpoints: str | None,
                  trace_path: str | None, tick_classic: Callable) -> None:
    """Tick ``first`` (tree, target, world, blackboard, clock) under the debugger; ``again()``
    makes the same run anew (the what-if's)."""
    from b3py.debug import Session
    tree, target, world, bb, now = first

    def rerun(changes: list[dict]) -> list[str]:
        t, tg, w, b, n = again()
        r = Session(t, b, changes=changes, file=file)
        report = getattr(w, "after_tick", None)  # (a gym world: its episodes end and reset)
        for _ in range(ticks):
            if clock_step is not None:
                n[0] += clock_step
            if w is not None:
                w.begin_tick()
            r.tick(tg)
            if report is not None:
                report(r, b)
        r.debugger.detach(r)
        return list(r.lines)

    s = _start(tree, bb, port, breakpoints, file, rerun)
    try:
        tick_classic(tree, ticks, target, bb, world, None, None, file, clock_step, now,
                     ticker=s.tick, closer=s)
        _end(s, trace_path)
    finally:
        s.debugger.close()


def debug_v2(tree: Any, new_tree: Callable[[], Any], ticks: int, dt: float, file: str,
             port: int, breakpoints: str | None, trace_path: str | None,
             v2_ticks: Callable) -> None:
    """A v2 tree under the debugger; ``new_tree()`` loads it anew (the what-if's)."""
    from b3py.debug import Session

    def rerun(changes: list[dict]) -> list[str]:
        t = new_tree()
        r = Session(t, changes=changes, file=file)
        for _ in range(ticks):
            r.tick()
            t.context.update(dt)
        r.debugger.detach(r)
        return list(r.lines)

    s = _start(tree, None, port, breakpoints, file, rerun)
    try:
        v2_ticks(tree, ticks, dt, None, ticker=s.tick)
        _end(s, trace_path)
    finally:
        s.debugger.close()


def _debug_trial(run: Callable[[Callable], Any], file: str, port: int,
                 breakpoints: str | None) -> Any:
    """``run(ticker)`` runs a trial whose tree is ticked by the session ``ticker(tree, bb)``
    makes: once under the debugger, and again (no server) for each what-if. Its result."""
    from b3py.debug import Session
    made: dict[str, Any] = {}

    def rerun(changes: list[dict]) -> list[str]:
        box: dict[str, Any] = {}

        def ticker(tree: Any, bb: Any) -> Any:
            box["s"] = Session(tree, bb, changes=changes, file=file)
            return box["s"]
        run(ticker)
        box["s"].debugger.detach(box["s"])
        return list(box["s"].lines)

    def ticker(tree: Any, bb: Any) -> Any:
        made["s"] = _start(tree, bb, port, breakpoints, file, rerun)
        return made["s"]
    try:
        out = run(ticker)
        made["s"].finish()
    finally:
        if "s" in made:
            made["s"].debugger.close()
    return out


def debug_trial(settings: Any, data: Any, index: int, port: int,
                breakpoints: str | None) -> None:
    """Learning trial ``index`` of an experiment under the debugger (the report's trial,
    decision for decision, until a change is made); what-if runs the trial again."""
    from b3py.runs import trials as tr
    args = tr._args(settings, data, index, "learning")
    out = _debug_trial(lambda ticker: tr.run_trial(*args, ticker=ticker), settings.tree, port,
                       breakpoints)
    acc = ", ".join(f"{k} {v:.3f}" for k, v in out["accuracy"].items() if v is not None)
    click.echo(f"trial {index} ({settings.iterations} iterations, seed {settings.seed}): "
               f"accuracy {acc or 'n/a'}")


def debug_gym_trial(settings: Any, index: int, port: int, breakpoints: str | None) -> None:
    """Trial ``index`` of a gym scenario under the debugger: its learning episodes, each
    episode's end a closed line; what-if runs the trial again."""
    from b3py.runs.gym import training
    data, warnings = training.prepare(settings)
    _show_warnings(warnings)
    out = _debug_trial(lambda ticker: training.run_trial(settings, index, data, ticker=ticker),
                       settings.tree, port, breakpoints)

    def shown(x: Any) -> str:
        return "n/a" if x is None else f"{x:.4f}"
    click.echo(f"trial {index} ({settings.episodes} episodes, seed {settings.seed}): greedy "
               f"return {shown(out['tree']['final'])}, optimum {shown(out['optimum'])}")
