"""What every command shares: the common options, the registry of node classes, the
error handling (a b3py error is its message and exit code, never a traceback), file checks."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import click

import b3py
from b3py.base.errors import B3Error, ConfigError

SEEDS = "Same seed, same result, whatever --jobs is."

def _registry(nodes: tuple[str, ...], plugins: bool = True) -> b3py.Registry:
    reg = b3py.Registry()
    if plugins:
        reg.add_entry_points()
    for spec in nodes:
        reg.add_module_attr(spec)
    return reg

def _with_scenario(reg: b3py.Registry, scenario: str) -> Any:
    """The scenario ``scenario`` made, its node classes added to ``reg`` (the leaves of its
    trees, as every command that names a scenario registers them)."""
    from b3py.runs import scenarios
    scn = scenarios.make(scenario)
    reg.add_from(scn.nodes())
    return scn

nodes_option = click.option("--nodes", "nodes", multiple=True, metavar="MODULE[:ATTR]",
                            help="Register custom node classes: MODULE:ATTR names a class, list, "
                            "dict or Registry; a module or ./file.py alone gives its NODES, else "
                            "every node class it defines. Repeatable. Plugins of the b3py.nodes "
                            "entry-point group load too.")

declared_option = click.option("--declared", is_flag=True,
                               help="Accept the file's custom_nodes declarations as stand-ins for "
                               "classes that are not registered (actions and conditions succeed, "
                               "composites run as Sequence, decorators pass through).")

tree_option = click.option("--tree", "tree_name", metavar="ID|TITLE",
                           help="For a project file: the tree to use (default: its selectedTree).")

max_nodes_option = click.option(
    "--max-nodes", type=click.IntRange(min=1), default=None, metavar="N",
    help="Most nodes a tree may have with its subtrees expanded [default: 1,000,000].")

tick_budget_option = click.option(
    "--tick-budget", type=click.IntRange(min=1), default=None, metavar="N",
    help="Node executions the looping decorators may spend in one tick before it ends with ERROR "
    "[default: the tree's tickBudget property, else 5,000,000].")

palette_option = click.option(
    "--palette", type=click.Path(dir_okay=False), default=None, metavar="FILE",
    help="Behavior3 v2 trees: the node palette (node-config.b3-setting) [default: the one beside "
    "the tree's workspace, as the editors find it].")

def debug_options(what: str) -> Any:
    """``--debug [PORT]`` and ``--breakpoints FILE`` (docs/debugger.md); ``what``: the help's
    first words, what runs under the debugger."""
    def add(f: Any) -> Any:
        f = click.option("--breakpoints", type=click.Path(dir_okay=False), default=None,
                         metavar="FILE", help="With --debug: breakpoints (JSON or YAML) set "
                         "before the first tick.")(f)
        return click.option("--debug", "debug_port", type=click.IntRange(0, 65535),
                            is_flag=False, flag_value=8766, default=None, metavar="[PORT]",
                            help=f"{what}: its page on http://127.0.0.1:PORT/ [8766].")(f)
    return add

compat_option = click.option("--compat", type=click.Choice(["behavior3js"]), default=None,
                             help="Reproduce behavior3js 0.2.2's quirks exactly.")

def _limit(max_nodes: int | None) -> dict:
    return {} if max_nodes is None else {"max_nodes": max_nodes}

def _warnings(tree: Any) -> None:
    """Print a loaded tree's warnings (grouped) to stderr: every command shows them."""
    _show_warnings(getattr(tree, "warnings", None) or [])

def _show_warnings(warnings: list) -> None:
    """Print load warnings (grouped) to stderr."""
    from b3py.base.errors import summarize
    for line in summarize(warnings):
        click.echo(line, err=True)

def _writable_file(path: str, what: str) -> Path:
    """Check, before any work starts, that ``path`` can be written (its folder exists or can be
    made, and is writable); ConfigError (exit 2) naming the path otherwise."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{what} {path}: is a directory, expected a file path")
    from b3py.runs.outdir import writable_dir
    writable_dir(p.parent if str(p.parent) else Path("."), what, path)
    return p

class B3ClickError(click.ClickException):
    """A b3py error shown the click way: its own message and exit code, no traceback."""

    def __init__(self, err: B3Error):
        super().__init__(err.show())
        self.exit_code = err.exit_code

    def show(self, file: Any = None) -> None:
        click.echo(self.message, err=True)

class Group(click.Group):
    def invoke(self, ctx: click.Context) -> Any:
        from b3py.base.errors import AUDIENCE
        token = AUDIENCE.set("cli")  # hints name options, not Python arguments
        try:
            return super().invoke(ctx)
        except B3Error as e:
            raise B3ClickError(e) from None
        except BrokenPipeError:
            _quiet_stdout()
            raise click.exceptions.Exit(0) from None
        except OSError as e:  # a full disk, a vanished folder: one line naming the file
            from b3py.base.errors import WriteError
            where = f"{e.filename}: " if e.filename else ""
            raise B3ClickError(WriteError(e.filename, e) if e.filename else
                               B3Error(f"{where}{e.strerror or e}")) from None
        finally:
            AUDIENCE.reset(token)

def _quiet_stdout() -> None:
    """The reader of stdout went away (``| head``): send the rest nowhere, exit quietly."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass

_OWN_KINDS = {"b3py-trace": ("a b3py trace", "b3py view FILE (b3py validate FILE checks it)"),
              "b3py-qtable": ("a b3py Q-table file", "b3py qtable show FILE"),
              "b3py-report": ("a b3py trials report", "read report.md beside it, or b3py validate "
                              "FILE"),
              "b3py-gym-report": ("a b3py trials report of a gym scenario", "read report.md "
                                  "beside it, or b3py validate FILE"),
              "experiment": ("a b3py experiment file", "b3py trials FILE (b3py validate FILE "
                             "checks it)"),
              "sweep-file": ("a b3py sweep file", "b3py sweep FILE (b3py validate FILE checks "
                             "it)"),
              "b3py-sweep": ("a b3py sweep result", "read sweep.md beside it; b3py sweep --report "
                             "DIR writes it again")}

def _not_b3py_file(path: str, command: str) -> None:
    """Editor-file commands given one of b3py's own files: say what it is and what reads it."""
    kind = _own_kind(path)
    if kind is not None:
        what, use = _OWN_KINDS[kind]
        raise ConfigError(f"{path}: this is {what}, not a Behavior3 tree; `b3py {command}` "
                          f"reads editor trees. Use: {use}")

def _own_file(path: str) -> tuple[str, Any] | None:
    """(kind, parsed data) of one of b3py's own files, from its name or its ``format``: a trace
    (``.jsonl``), an experiment (YAML: not parsed here), a Q-table or a report; else None."""
    if path.endswith(".jsonl"):
        return "b3py-trace", None
    if path.endswith((".yaml", ".yml")):
        from b3py.runs import experiment
        try:
            data, _ = experiment.read(path)
        except B3Error:
            data = None
        return ("sweep-file" if isinstance(data, dict) and "space" in data else "experiment",
                None)
    try:
        data, _ = b3py.loader.read_source(path)
    except B3Error:
        return None
    if isinstance(data, dict) and data.get("format") in ("b3py-qtable", "b3py-report",
                                                         "b3py-gym-report", "b3py-sweep"):
        return data["format"], data
    return None

def _own_kind(path: str) -> str | None:
    own = _own_file(path)
    return None if own is None else own[0]

def _v2_classes(nodes: tuple[str, ...]) -> dict:
    """V2Node classes named by --nodes and by b3py.nodes plugins (the same registry)."""
    return _registry(nodes).v2_classes()

def _write_report(od: Any, out_dir: Any, finished: bool, write: Any) -> tuple[Any, list, bool]:
    """A trials run's report written as a unit (``write()`` -> (report, files), then the output
    folder finished; a Ctrl-C meanwhile waits until every file is in place): (report, files,
    whether a Ctrl-C came meanwhile). A run interrupted before any trial ``finished`` writes
    nothing and exits 130."""
    if not finished:
        click.echo(f"interrupted before the first trial finished: nothing written ({out_dir} "
                   "is as it was)", err=True)
        sys.exit(130)
    with _DeferInterrupt() as late:
        rep, written = write()
        od.finish(written)
    return rep, written, late.hit


class _DeferInterrupt:
    """Ctrl-C while the report is written waits until every file of it is in place."""

    def __enter__(self) -> _DeferInterrupt:
        import signal
        self.hit = False
        try:
            self.old = signal.signal(signal.SIGINT, self._note)
        except ValueError:  # not the main thread
            self.old = None
        return self

    def _note(self, *_: object) -> None:
        self.hit = True

    def __exit__(self, *exc: object) -> None:
        import signal
        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
