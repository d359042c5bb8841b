"""``tick``: tick a classic tree against a world, a target or nothing; a v2 tree with v2's semantics."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

import b3py
from b3py.base.errors import B3Error, ConfigError

from .common import (
    _limit,
    _not_b3py_file,
    _registry,
    _v2_classes,
    _warnings,
    _with_scenario,
    _writable_file,
    compat_option,
    debug_options,
    declared_option,
    max_nodes_option,
    nodes_option,
    palette_option,
    tick_budget_option,
    tree_option,
)


def _save_qtables(tree: Any, qtables: str | None, v2: bool = False) -> None:
    """The tree's Q-tables saved after the last tick (``--qtables``, or its nodes' own files),
    each file said; with --qtables and no learning node, that is said instead of nothing."""
    from b3py.learning import qtable
    if qtables and not qtable._learners(tree):
        click.echo(f"no Q-table written to {qtables}: the tree has no learning node", err=True)
        return
    if v2:
        if qtables:
            b3py.qtable.save(tree, qtables)
            click.echo(f"saved Q-tables to {qtables}")
        return
    for p in b3py.qtable.save_all(tree, qtables):
        click.echo(f"saved Q-tables to {p}")


def _json_object(path: str, what: str) -> dict:
    from b3py.base.errors import LoadError
    try:
        data, _ = b3py.loader.read_source(Path(path))
    except LoadError as e:
        raise ConfigError("\n".join(str(p) for p in e.problems)) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:/: {what} must be a JSON object, got {type(data).__name__}")
    return data

@click.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option("--ticks", "-n", type=click.IntRange(min=1), default=1, show_default=True)
@click.option("--scenario", help="Tick against a scenario's world (fire-1, fire-2, "
              "gym:ENV_ID[,key=value...], module:Class): one episode step per tick. FILE "
              "defaults to the scenario's shipped tree.")
@click.option("--target", "target_file", type=click.Path(dir_okay=False), metavar="FILE.json",
              help="A JSON object given to the nodes as tick.target.")
@click.option("--blackboard", "bb_file", type=click.Path(dir_okay=False), metavar="FILE.json",
              help="A JSON object of initial global blackboard keys.")
@click.option("--trace", "trace_path", type=click.Path(dir_okay=False),
              help="Write a JSON-lines trace: per tick the status and every node's "
              "enter/open/tick/close/exit (and learning decisions).")
@click.option("--clock-step", type=click.IntRange(min=0), default=None, metavar="MS",
              help="Use a simulated clock advancing MS milliseconds per tick (default: real time).")
@click.option("--dt", type=click.FloatRange(min=0), default=0.5, show_default=True,
              metavar="SECONDS", help="Behavior3 v2 trees: logical seconds the context advances "
              "after each tick (timers fire then).")
@palette_option
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the learning nodes (and of the scenario's world).")
@click.option("--qtables", type=click.Path(dir_okay=False), default=None,
              help="Q-table file: loaded if it exists, saved after the last tick (default: the "
              "tree's qtable property; nodes with their own qtable property use theirs).")
@debug_options("Run the ticks under the live debugger, paused before the first node unless "
               "--breakpoints")
@tick_budget_option
@max_nodes_option
@tree_option
@nodes_option
@declared_option
@compat_option
def tick(file: str | None, ticks: int, scenario: str | None, target_file: str | None,
         bb_file: str | None, trace_path: str | None, clock_step: int | None, seed: int,
         qtables: str | None, tick_budget: int | None, max_nodes: int | None,
         tree_name: str | None, nodes: tuple[str, ...], declared: bool,
         compat: str | None, dt: float, palette: str | None, debug_port: int | None = None,
         breakpoints: str | None = None) -> None:
    """Tick a tree: against a scenario's world, a JSON target, or nothing (leaves are built-ins,
    registered classes or --declared stand-ins).

    Examples:

      b3py tick --scenario fire-2 --ticks 20

      b3py tick tree.json --ticks 5 --target world.json --blackboard keys.json

      b3py tick tree.json --ticks 5 --declared --clock-step 100 --trace out.jsonl

      b3py tick v2-tree.json --ticks 10 --dt 0.5   (a Behavior3 v2 tree: v2 semantics)

      b3py tick --scenario fire-2 --ticks 50 --debug   (the live debugger on :8766)

    A Behavior3 v2 tree takes --ticks, --blackboard, --dt, --palette, --seed, --qtables, --nodes,
    --declared, --trace, --tick-budget, --max-nodes, --debug and --breakpoints; the other options
    are for classic trees (given with a v2 tree: an error).
    """
    from b3py.traces.trace import Tracer
    if scenario and target_file:
        raise click.UsageError("give --scenario or --target, not both")
    if trace_path:
        _writable_file(trace_path, "--trace")
    if qtables:
        _writable_file(qtables, "--qtables")
    reg = _registry(nodes)
    new_world: Any = None
    if scenario:  # (a fire scenario, gym:ENV_ID or the user's own: a world from its seed)
        scn = _with_scenario(reg, scenario)
        if file is None:
            p = scn.tree_path()
            if p is None:
                raise ConfigError(f"b3py ships no tree for {scenario}: give one (b3py tick "
                                  f"TREE --scenario {scenario})")
            file = str(p)

        def new_world() -> Any:
            return scn.reset(seed)
    world = new_world() if new_world is not None else None
    if file is None:
        raise click.UsageError("give FILE (or --scenario NAME to tick its shipped tree)")
    _not_b3py_file(file, "tick")
    target: Any = _json_object(target_file, "--target") if target_file else world
    init = _json_object(bb_file, "--blackboard") if bb_file else {}
    if breakpoints and debug_port is None:
        raise click.UsageError("--breakpoints is for a debugged run: give --debug too")

    def new_tree(now: list) -> Any:
        clock = None
        if clock_step is not None:
            def clock() -> int:
                return now[0]
        tree = b3py.load(file, reg, tree=tree_name, compat=compat, clock=clock,
                         declared=declared, seed=seed, qtables=qtables, warn=False,
                         **_limit(max_nodes))
        if tick_budget is not None:
            tree.tick_budget = tick_budget
        return tree

    def new_blackboard() -> Any:
        bb = b3py.Blackboard()
        for k, v in init.items():
            bb.set(k, v)
        return bb
    now = [0]
    try:
        tree = new_tree(now)
    except b3py.loader.V2TreeFile as e:  # v2 semantics, from the same parse
        _refuse_for_v2(("scenario", "target_file", "clock_step", "tree_name", "compat"), file)
        _tick_v2(file, ticks, dt, seed, bb_file, nodes, palette, declared, e.data, qtables,
                 tick_budget, max_nodes, trace_path, debug_port, breakpoints)
        return
    _warnings(tree)
    bb = new_blackboard()
    if debug_port is not None:
        from .debugging import debug_classic

        def again() -> tuple:
            t = [0]
            w = new_world() if new_world is not None else None
            tt = _json_object(target_file, "--target") if target_file else w
            return new_tree(t), tt, w, new_blackboard(), t
        debug_classic((tree, target, world, bb, now), again, ticks, clock_step, file,
                      debug_port, breakpoints, trace_path, _tick_classic)
        _save_qtables(tree, qtables)
        return
    tracer = Tracer() if trace_path else None
    if tracer:
        tree.trace(tracer)
    try:
        fh = open(trace_path, "w", encoding="utf-8") if trace_path else None  # noqa: SIM115
    except OSError as e:
        raise ConfigError(f"--trace {trace_path}: cannot write: {e.strerror or e}") from None
    try:
        _tick_classic(tree, ticks, target, bb, world, fh, tracer, file, clock_step, now)
    except BrokenPipeError:
        raise
    except OSError as e:  # (node code's own errors are TreeErrors): the trace file's
        if not trace_path:
            raise
        from b3py.base.errors import WriteError
        raise WriteError(trace_path, e, stream=True) from None
    _save_qtables(tree, qtables)

def _tick_classic(tree: Any, ticks: int, target: Any, bb: Any, world: Any, fh: Any,
                  tracer: Any, file: str, clock_step: int | None, now: list,
                  ticker: Any = None, closer: Any = None) -> None:
    """``ticker(target)``: how a tick is made (a debugger's session), else ``tree.tick``;
    ``closer``: what closes the tree at an episode's end (the session), else the tree."""
    from b3py.core.status import status_name
    from b3py.traces.trace import TraceWriter
    try:
        writer = TraceWriter(fh, tree, bb, file) if fh else None
        for i in range(1, ticks + 1):
            if clock_step is not None:
                now[0] += clock_step
            if world is not None:
                world.begin_tick()
            try:
                s = tree.tick(target, bb) if ticker is None else ticker(target)
            except B3Error as e:
                raise b3py.TreeError(f"tick {i}: {e}") from None
            except Exception as e:  # node code is the user's: report it, no traceback
                why = "" if target is not None else (
                    " (the command ticks with no target: give --scenario or --target FILE.json, "
                    "or --declared stand-ins for nodes that read tick.target)")
                from b3py.core.node import where_raised
                raise b3py.TreeError(f"tick {i}: a node raised {type(e).__name__}: {e}"
                                     f"{where_raised(e)}{why}"
                                     ) from None
            click.echo(f"tick {i}: {status_name(s)}")
            report = getattr(world, "after_tick", None)
            if report is not None:  # a gym environment: the step, and the episode's end
                for line in report(closer or tree, bb):
                    click.echo(line)
            if tree.exhausted:
                click.echo(f"tick {i}: {tree.exhausted}", err=True)
            if writer and tracer:
                writer.write(i, s, tracer)
    finally:
        if fh:
            fh.close()

def _refuse_for_v2(names: tuple[str, ...], file: str) -> None:
    """Options given on the command line that a Behavior3 v2 tree has no use for are an error
    naming them (ignoring them would leave the user believing they took effect)."""
    ctx = click.get_current_context()
    given = [p.opts[0] for p in ctx.command.params if p.name in names and
             ctx.get_parameter_source(p.name) not in (None, click.core.ParameterSource.DEFAULT)]
    if given:
        used = [p.opts[0] for p in ctx.command.params
                if isinstance(p, click.Option) and p.name not in names and p.opts[0] != "--help"]
        raise click.UsageError(
            f"{file} is a Behavior3 v2 tree: {', '.join(given)} "
            f"{'does' if len(given) == 1 else 'do'} not apply to v2 trees, which run with v2's "
            f"own semantics (for them: {', '.join(used)})")

def _tick_v2(file: str, ticks: int, dt: float, seed: int, bb_file: str | None,
             nodes: tuple[str, ...], palette: str | None, declared: bool = False,
             data: Any = None, qtables: str | None = None,
             tick_budget: int | None = None, max_nodes: int | None = None,
             trace_path: str | None = None, debug_port: int | None = None,
             breakpoints: str | None = None) -> None:
    """Tick a v2 tree with v2's semantics: one line per tick (status, running node, stack).
    ``qtables``: the learning nodes' file, loaded if it exists and saved after the last tick."""
    from b3py import v2
    from b3py.base.errors import summarize
    classes = _v2_classes(nodes)

    def new_tree() -> Any:
        tree = v2.load(file, palette=palette, nodes=classes or None, seed=seed,
                       declared=declared, data=data, tick_budget=tick_budget,
                       max_nodes=max_nodes)
        if bb_file:
            for k, v in _json_object(bb_file, "--blackboard").items():
                tree.blackboard.set(k, v)
        if qtables and Path(qtables).exists():
            b3py.qtable.load(tree, qtables)
        return tree
    tree = new_tree()
    for line in summarize(tree.warnings):
        click.echo(line, err=True)
    if debug_port is not None:
        from .debugging import debug_v2
        debug_v2(tree, new_tree, ticks, dt, file, debug_port, breakpoints, trace_path,
                 _v2_ticks)
    else:
        recorder = None
        if trace_path:
            recorder = b3py.record(tree, trace_path, file=file)
            try:
                recorder.__enter__()
            except OSError as e:
                raise ConfigError(f"--trace {trace_path}: cannot write: {e.strerror or e}") \
                    from None
        try:
            _v2_ticks(tree, ticks, dt, recorder)
        finally:
            if recorder is not None:
                recorder.__exit__(None, None, None)
    _save_qtables(tree, qtables, v2=True)

def _v2_ticks(tree: Any, ticks: int, dt: float, recorder: Any, ticker: Any = None) -> None:
    """``ticker()``: how a tick is made (a debugger's session), else the recorder or the tree."""
    from b3py.base.errors import WriteError
    for i in range(1, ticks + 1):
        try:
            st = ticker() if ticker is not None else \
                recorder.tick() if recorder is not None else tree.tick()
        except OSError as e:
            if recorder is None or isinstance(e, BrokenPipeError):
                raise
            raise WriteError(recorder.path, e, stream=True) from None
        node = tree.running_node
        click.echo(f"tick {i}: {st}" + (f"  running {node.name}#{node.id}" if node and
                                         st == "running" else "") +
                   f"  stack {len(tree.stack)}  t={tree.context.time:g}")
        if tree.exhausted:
            click.echo(f"tick {i}: {tree.exhausted}", err=True)
        tree.context.update(dt)
