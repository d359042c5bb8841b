"""``b3py``: validate, show and tick Behavior3 trees; run learning trials; inspect Q-tables."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import click

import b3py
from b3py.errors import B3Error, ConfigError

SEEDS = "Same seed, same result, whatever --jobs is."


def _registry(nodes: tuple[str, ...], plugins: bool = True) -> b3py.Registry:
    reg = b3py.Registry()
    if plugins:
        reg.add_entry_points()
    for spec in nodes:
        reg.add_module_attr(spec)
    return reg


nodes_option = click.option("--nodes", "nodes", multiple=True, metavar="MODULE:ATTR",
                            help="Register custom node classes (a class, list, dict or Registry); "
                            "repeatable. Plugins of the b3py.nodes entry-point group load too.")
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
compat_option = click.option("--compat", type=click.Choice(["behavior3js"]), default=None,
                             help="Reproduce behavior3js 0.2.2's quirks exactly.")


def _limit(max_nodes: int | None) -> dict:
    return {} if max_nodes is None else {"max_nodes": max_nodes}


def _warnings(tree: Any) -> None:
    """Print a loaded tree's warnings (grouped) to stderr: every command shows them."""
    from b3py.errors import summarize
    ws = getattr(tree, "warnings", None) or []
    for line in summarize(ws):
        click.echo(line, err=True)


def _writable_file(path: str, what: str) -> Path:
    """Check, before any work starts, that ``path`` can be written (its folder exists or can be
    made, and is writable); ConfigError (exit 2) naming the path otherwise."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{what} {path}: is a directory, expected a file path")
    from b3py.outdir import writable_dir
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
        from b3py.errors import AUDIENCE
        token = AUDIENCE.set("cli")  # hints name options, not Python arguments
        try:
            return super().invoke(ctx)
        except B3Error as e:
            raise B3ClickError(e) from None
        except BrokenPipeError:
            _quiet_stdout()
            raise click.exceptions.Exit(0) from None
        except OSError as e:  # a full disk, a vanished folder: one line naming the file
            from b3py.errors import WriteError
            where = f"{e.filename}: " if e.filename else ""
            raise B3ClickError(WriteError(e.filename, e) if e.filename else
                               B3Error(f"{where}{e.strerror or e}")) from None
        finally:
            AUDIENCE.reset(token)


def _quiet_stdout() -> None:
    """The reader of stdout went away (``| head``): send the rest nowhere, exit quietly."""
    import os
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


@click.group(cls=Group,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(b3py.__version__, prog_name="b3py")
def cli() -> None:
    """Behavior3 behavior trees with learning nodes.

    Load trees made in the Behavior3 editor, check them, draw them, tick them, and run the
    paper's learning experiments on them.
    """


# ---- validate -----------------------------------------------------------------------------
@cli.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@nodes_option
@declared_option
@compat_option
@click.option("--strict", is_flag=True, help="Exit 1 when there are warnings (and no errors).")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text",
              show_default=True)
@max_nodes_option
@palette_option
def validate(files: tuple[str, ...], nodes: tuple[str, ...], declared: bool, compat: str | None,
             strict: bool, fmt: str, max_nodes: int | None, palette: str | None) -> None:
    """Check editor files against the schemas and the node registry (Behavior3 v2 trees against
    their node palette; b3py's own Q-table, report, experiment and sweep files against theirs).

    Prints every problem as FILE:/json/pointer: message. Exit 0 when clean, 1 with warnings
    under --strict, 2 on errors.

    Example: b3py validate trees/*.json --declared
    """
    reg = _registry(nodes)
    all_errors, all_warnings, rows = [], [], []
    for f in files:
        own = _b3py_file(f) or _v2_side_file(f)
        if own is not None:
            errors, warnings, kind = own
        else:
            errors, warnings, kind = b3py.validate(f, reg, compat=compat, declared=declared,
                                                   palette=palette, **_limit(max_nodes))
        all_errors += errors
        all_warnings += warnings
        rows.append({"file": f, "format": kind, "errors": [e.to_json() for e in errors],
                     "warnings": [w.to_json() for w in warnings]})
        if fmt == "text":
            from b3py.errors import summarize
            for line in summarize([*errors, *warnings]):
                click.echo(line)
            if not errors:
                click.echo(f"{f}: ok ({kind}{f', {len(warnings)} warning(s)' if warnings else ''})")
    if fmt == "json":
        click.echo(json.dumps(rows, indent=2, ensure_ascii=False))
    elif len(files) > 1 or all_errors or all_warnings:
        from b3py.errors import count_line
        click.echo(count_line(len(all_errors), len(all_warnings), len(files)))
    if all_errors:
        sys.exit(2)
    if all_warnings and strict:
        sys.exit(1)


def _v2_side_file(path: str) -> tuple[list, list, str] | None:
    """A Behavior3 v2 node palette (*.b3-setting) or workspace (*.b3-workspace), checked
    against its schema; None for anything else."""
    from b3py.errors import LoadError
    from b3py.v2 import palette as vp
    try:
        if path.endswith(".b3-setting"):
            pal = vp.read_palette(path)
            return [], pal.warnings, f"Behavior3 v2 node palette, {len(pal.defs)} nodes"
        if path.endswith(".b3-workspace"):
            vp.read_workspace(path)
            return [], [], "Behavior3 v2 workspace"
    except LoadError as e:
        return e.problems, [], "Behavior3 v2 file"
    return None


def _b3py_file(path: str) -> tuple[list, list, str] | None:
    """b3py's own formats (traces, Q-tables, reports, experiment YAML), each checked as the
    command that reads it checks it; None for anything else (an editor file)."""
    from b3py import qtable, schemas
    from b3py.errors import Problem
    own = _own_file(path)
    if own is None:
        return None
    kind, data = own
    if kind == "b3py-trace":
        return _trace_problems(path), [], "b3py trace"
    if kind == "sweep-file":
        from b3py import sweep
        _, _, warnings, probs = sweep.check_file(path)
        return probs, warnings, "sweep file"
    if kind == "experiment":
        from b3py import experiment
        try:
            data, warnings = experiment.read(path)
        except ConfigError as e:
            return [Problem(path, "", str(e).removeprefix(f"{path}: "))], [], "experiment"
        probs = list(schemas.check(data, "experiment.schema.json", path))
        if not probs and isinstance(data, dict):
            probs = _experiment_problems(data, Path(path))
        return probs, warnings, "experiment"
    if kind == "b3py-qtable":
        return qtable.check(data, path), [], "b3py Q-table"
    if kind == "b3py-sweep":
        return list(schemas.check(data, "sweep-result.schema.json", path)), [], "b3py sweep result"
    return list(schemas.check(data, "report.schema.json", path)), [], "b3py report"


def _trace_problems(path: str) -> list:
    """Every line of a trace against the trace schema; the first must be its header."""
    from b3py import schemas
    from b3py.errors import LoadError, Problem
    probs: list = []
    try:
        fh = open(path, encoding="utf-8")  # noqa: SIM115
    except OSError as e:
        return [Problem(path, "", f"cannot read: {e.strerror or e}")]
    with fh:
        for i, line in enumerate(fh, 1):
            try:
                rec = b3py.loader.parse_json(line, f"{path} line {i}")
            except LoadError as e:
                probs += e.problems
                continue
            if i == 1 and not (isinstance(rec, dict) and rec.get("format") == "b3py-trace"):
                probs.append(Problem(f"{path} line 1", "", "a trace starts with its header "
                                     "({\"format\": \"b3py-trace\", ...}); this is an older trace "
                                     "or not a trace"))
            probs += schemas.check(rec, "trace.schema.json", f"{path} line {i}")
            if len(probs) > 50:
                break
    return probs


def _experiment_problems(cfg: dict, path: Path) -> list:
    """An experiment file against what it names: the scenario, the tree, the overrides."""
    from b3py import scenarios
    from b3py import trials as tr
    from b3py.errors import LoadError, Problem
    try:
        scn = scenarios.make(cfg["scenario"], allow_import=False)
    except B3Error as e:
        return [Problem(str(path), "/scenario", str(e))]
    from b3py.experiment import out_problem
    out = [p for p in [out_problem(path, cfg.get("out"))] if p]
    tree = b3py.trees.resolve_tree(cfg.get("tree"), path.resolve().parent, cfg["scenario"])
    try:
        doc = b3py.loader.read_document(tree, lenient=True)
    except LoadError as e:
        return [*out, Problem(str(path), "/tree", f"{tree}: {e.problems[0].message}")]
    return out + list(tr.override_problems(doc.data, cfg.get("overrides") or {},
                                           tr._registry(scn), str(path)))


# ---- show ---------------------------------------------------------------------------------
@cli.command()
@click.argument("file", type=click.Path(dir_okay=False))
@tree_option
@nodes_option
@click.option("--format", "fmt", type=click.Choice(["text", "dot"]), default="text",
              show_default=True)
@click.option("--ascii", "ascii_only", is_flag=True, help="Draw with ASCII characters only.")
@max_nodes_option
@palette_option
def show(file: str, tree_name: str | None, nodes: tuple[str, ...], fmt: str,
         ascii_only: bool, max_nodes: int | None, palette: str | None) -> None:
    """Draw a tree: titles with <key> templates filled in, names, key properties; subtrees are
    expanded and learning nodes marked ◆. Declared custom nodes need no classes here.

    Example: b3py show trees/fire-scenario-2.json
    """
    from b3py.display import dot, render
    _not_b3py_file(file, "show")
    try:
        tree = b3py.load(file, _registry(nodes), tree=tree_name, declared=True, draw=True,
                         qtables=False, warn=False, **_limit(max_nodes))
    except b3py.loader.V2TreeFile as e:
        _show_v2(file, palette, fmt, ascii_only, e.data, nodes)
        return
    _warnings(tree)
    click.echo(dot(tree) if fmt == "dot" else render(tree, ascii_only), nl=False)


def _show_v2(file: str, palette: str | None, fmt: str, ascii_only: bool, data: Any,
             nodes: tuple[str, ...] = ()) -> None:
    from b3py import v2
    from b3py.errors import summarize
    from b3py.v2.display import render as render_v2
    if fmt == "dot":
        raise click.UsageError("--format dot draws classic trees; a v2 tree is drawn as text")
    proj = v2.open_tree(file, palette, data=data, nodes=_v2_classes(nodes) or None)
    for line in summarize(proj.problems):
        click.echo(line, err=True)
    tf = proj.tree.main
    title = f"{tf.data.get('name') or Path(file).stem}  (Behavior3 v2, {tf.generation})"
    click.echo(render_v2(proj.tree.root, title, ascii_only), nl=False)


_OWN_KINDS = {"b3py-trace": ("a b3py trace", "b3py view FILE (b3py validate FILE checks it)"),
              "b3py-qtable": ("a b3py Q-table file", "b3py qtable show FILE"),
              "b3py-report": ("a b3py trials report", "read report.md beside it, or b3py validate "
                              "FILE"),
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
        from b3py import experiment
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
                                                         "b3py-sweep"):
        return data["format"], data
    return None


def _own_kind(path: str) -> str | None:
    own = _own_file(path)
    return None if own is None else own[0]


# ---- view ---------------------------------------------------------------------------------
@cli.command()
@click.argument("trace", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False),
              help="The page to write [default: TRACE with .html].")
@click.option("--serve", is_flag=True, help="Serve the page on 127.0.0.1 instead and follow the "
              "trace while it is still being written (a live view).")
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="With --serve (0: any free port).")
def view(trace: str, out: str | None, serve: bool, port: int) -> None:
    """Write a self-contained HTML page that replays a trace: the tree, a tick slider with
    play/step (← → space Home End), node colours per tick, open nodes, the blackboard, learning
    decisions, breakpoints. No network: open it from file://.

    Example: b3py tick --scenario fire-2 -n 200 --trace run.jsonl && b3py view run.jsonl
    """
    from b3py.atomic import write_text
    from b3py.viewer import page, read_trace
    if serve:
        from b3py.viewer import serve as run_server
        try:
            run_server(trace, port, lambda p: click.echo(f"serving http://127.0.0.1:{p}/ "
                                                          "(Ctrl-C stops)", err=True))
        except OSError as e:
            raise ConfigError(f"--port {port}: cannot listen on 127.0.0.1 ({e.strerror or e})") \
                from None
        return
    target = Path(out) if out else Path(trace).with_suffix(".html")
    _writable_file(str(target), "--output")
    lines = read_trace(trace)
    if lines.warning:
        click.echo(f"warning: {lines.warning}", err=True)
    write_text(target, page(lines.lines))
    click.echo(f"wrote {target}")


# ---- upgrade ------------------------------------------------------------------------------
@cli.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False),
              help="Write here (default: print the JSON).")
def upgrade(file: str, out: str | None) -> None:
    """Rewrite an editor 0.1.x tree as an editor 0.3.0 tree export: node parameters move into
    properties (behavior3js 0.2+ and the 0.3.0 editor read only properties).

    Example: b3py upgrade old-tree.json -o tree.json
    """
    from b3py.atomic import write_json
    from b3py.upgrade import upgrade as up
    if out:
        _writable_file(out, "--output")
    data, notes = up(file)
    if out:
        write_json(out, data)
        for n in notes:
            click.echo(n, err=True)
        click.echo(f"wrote {out} (editor {data['version']} tree)", err=True)
    else:
        click.echo(json.dumps(data, indent=2, ensure_ascii=False))


# ---- nodes --------------------------------------------------------------------------------
@cli.command("nodes")
@click.argument("name", required=False)
@nodes_option
@click.option("--format", "fmt", type=click.Choice(["table", "editor", "v2"]), default="table",
              show_default=True, help="editor: the node list JSON the Behavior3 editor imports "
              "(Import > Nodes), with every property and its default.")
@click.option("--all", "include_builtins", is_flag=True,
              help="With --format editor: also list the editor's own built-ins.")
def nodes_cmd(name: str | None, nodes: tuple[str, ...], fmt: str, include_builtins: bool) -> None:
    """List the node registry (built-ins, plugins and --nodes classes), or describe NAME.

    Examples: b3py nodes LearningAction · b3py nodes --format editor > b3py-nodes.json ·
    b3py nodes --format v2 > node-config.b3-setting (the Behavior3 v2 palette: behavior3
    1.3.0's built-ins, b3py's v2 learning nodes, and the V2Node classes --nodes names)
    """
    if fmt == "v2":
        _nodes_v2(nodes)
        return
    from b3py.writer import EDITOR_BUILTINS, custom_node_entry
    reg = _registry(nodes)
    if name is not None:
        cls = reg.get(name)
        if cls is None:
            hint = reg.suggest(name)
            raise click.UsageError(f"no node named {name!r}" + (
                f"; did you mean {' or '.join(map(repr, hint))}?" if hint else ""))
        click.echo(f"{name}  ({cls.category}, {'built-in' if cls.builtin else 'custom'})")
        doc = " ".join((cls.__doc__ or "").split())
        if doc:
            click.echo(f"  {doc}")
        if cls.title:
            click.echo(f"  default title: {cls.title}")
        for p in cls.props:
            click.echo(f"  {p.key} = {json.dumps(p.default)}  ({p.describe()})" +
                       (f": {p.doc}" if p.doc else ""))
        return
    if fmt == "editor":
        out = [custom_node_entry(n, c) for n, c in reg.items()
               if include_builtins or n not in EDITOR_BUILTINS]
        click.echo(json.dumps(out, indent=2, ensure_ascii=False))
        return
    rows = []
    for n, c in reg.items():
        props = ", ".join(f"{p.key}={p.default!r}" for p in c.props)
        rows.append((n, c.category, "built-in" if c.builtin else "custom", props))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    for r in rows:
        click.echo(f"{r[0]:<{w0}}  {r[1]:<{w1}}  {r[2]:<8}  {r[3]}")


def _v2_classes(nodes: tuple[str, ...]) -> dict:
    """V2Node classes named by --nodes and by b3py.nodes plugins (the same registry)."""
    return _registry(nodes).v2_classes()


def _nodes_v2(nodes: tuple[str, ...]) -> None:
    from b3py.v2.palette import builtin_palette
    entries = [d.raw for d in builtin_palette().defs.values()]
    for name, cls in _v2_classes(nodes).items():
        entries = [e for e in entries if e["name"] != name]
        entries.append(cls.descriptor())
    click.echo(json.dumps(entries, indent=2, ensure_ascii=False))


# ---- tick ---------------------------------------------------------------------------------
def _json_object(path: str, what: str) -> dict:
    from b3py.errors import LoadError
    try:
        data, _ = b3py.loader.read_source(Path(path))
    except LoadError as e:
        raise ConfigError("\n".join(str(p) for p in e.problems)) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:/: {what} must be a JSON object, got {type(data).__name__}")
    return data


@cli.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False))
@click.option("--ticks", "-n", type=click.IntRange(min=1), default=1, show_default=True)
@click.option("--scenario", help="Tick against a scenario's world (fire-1, fire-2, module:Class): "
              "one episode step per tick. FILE defaults to the scenario's shipped tree.")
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
         compat: str | None, dt: float, palette: str | None) -> None:
    """Tick a tree: against a scenario's world, a JSON target, or nothing (leaves are built-ins,
    registered classes or --declared stand-ins).

    Examples:

      b3py tick --scenario fire-2 --ticks 20

      b3py tick tree.json --ticks 5 --target world.json --blackboard keys.json

      b3py tick tree.json --ticks 5 --declared --clock-step 100 --trace out.jsonl

      b3py tick v2-tree.json --ticks 10 --dt 0.5   (a Behavior3 v2 tree: v2 semantics)

    A Behavior3 v2 tree takes --ticks, --blackboard, --dt, --palette, --seed, --qtables, --nodes,
    --declared, --trace, --tick-budget and --max-nodes; the other options are for classic trees (given
    with a v2 tree: an error).
    """
    from b3py.trace import Tracer
    if scenario and target_file:
        raise click.UsageError("give --scenario or --target, not both")
    if trace_path:
        _writable_file(trace_path, "--trace")
    if qtables:
        _writable_file(qtables, "--qtables")
    reg = _registry(nodes)
    world = None
    if scenario:
        from b3py import scenarios
        scn = scenarios.make(scenario)
        reg.add_from(scn.nodes())
        if file is None:
            p = scn.tree_path()
            if p is None:
                raise ConfigError(f"scenario {scenario!r} ships no tree: give FILE")
            file = str(p)
        world = scn.reset(seed)
    if file is None:
        raise click.UsageError("give FILE (or --scenario NAME to tick its shipped tree)")
    _not_b3py_file(file, "tick")
    target: Any = _json_object(target_file, "--target") if target_file else world
    init = _json_object(bb_file, "--blackboard") if bb_file else {}
    clock = None
    now = [0]
    if clock_step is not None:
        def clock() -> int:
            return now[0]
    try:
        tree = b3py.load(file, reg, tree=tree_name, compat=compat, clock=clock,
                         declared=declared, seed=seed, qtables=qtables, warn=False,
                         **_limit(max_nodes))
    except b3py.loader.V2TreeFile as e:  # v2 semantics, from the same parse
        _refuse_for_v2(("scenario", "target_file", "clock_step", "tree_name", "compat"), file)
        _tick_v2(file, ticks, dt, seed, bb_file, nodes, palette, declared, e.data, qtables,
                 tick_budget, max_nodes, trace_path)
        return
    _warnings(tree)
    if tick_budget is not None:
        tree.tick_budget = tick_budget
    tracer = Tracer() if trace_path else None
    if tracer:
        tree.trace(tracer)
    bb = b3py.Blackboard()
    for k, v in init.items():
        bb.set(k, v)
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
        from b3py.errors import WriteError
        raise WriteError(trace_path, e, stream=True) from None
    for p in b3py.qtable.save_all(tree, qtables):
        click.echo(f"saved Q-tables to {p}")


def _tick_classic(tree: Any, ticks: int, target: Any, bb: Any, world: Any, fh: Any,
                  tracer: Any, file: str, clock_step: int | None, now: list) -> None:
    from b3py.status import status_name
    from b3py.trace import TraceWriter
    try:
        writer = TraceWriter(fh, tree, bb, file) if fh else None
        for i in range(1, ticks + 1):
            if clock_step is not None:
                now[0] += clock_step
            if world is not None:
                world.begin_tick()
            try:
                s = tree.tick(target, bb)
            except B3Error as e:
                raise b3py.TreeError(f"tick {i}: {e}") from None
            except Exception as e:  # node code is the user's: report it, no traceback
                why = "" if target is not None else (
                    " (the command ticks with no target: give --scenario or --target FILE.json, "
                    "or --declared stand-ins for nodes that read tick.target)")
                raise b3py.TreeError(f"tick {i}: a node raised {type(e).__name__}: {e}{why}"
                                     ) from None
            click.echo(f"tick {i}: {status_name(s)}")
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
             trace_path: str | None = None) -> None:
    """Tick a v2 tree with v2's semantics: one line per tick (status, running node, stack).
    ``qtables``: the learning nodes' file, loaded if it exists and saved after the last tick."""
    from b3py import v2
    from b3py.errors import summarize
    classes = _v2_classes(nodes)
    tree = v2.load(file, palette=palette, nodes=classes or None, seed=seed, declared=declared,
                   data=data, tick_budget=tick_budget, max_nodes=max_nodes)
    for line in summarize(tree.warnings):
        click.echo(line, err=True)
    if bb_file:
        for k, v in _json_object(bb_file, "--blackboard").items():
            tree.blackboard.set(k, v)
    if qtables and Path(qtables).exists():
        b3py.qtable.load(tree, qtables)
    recorder = None
    if trace_path:
        recorder = b3py.record(tree, trace_path, file=file)
        try:
            recorder.__enter__()
        except OSError as e:
            raise ConfigError(f"--trace {trace_path}: cannot write: {e.strerror or e}") from None
    try:
        _v2_ticks(tree, ticks, dt, recorder)
    finally:
        if recorder is not None:
            recorder.__exit__(None, None, None)
    if qtables:
        b3py.qtable.save(tree, qtables)
        click.echo(f"saved Q-tables to {qtables}")


def _v2_ticks(tree: Any, ticks: int, dt: float, recorder: Any) -> None:
    from b3py.errors import WriteError
    for i in range(1, ticks + 1):
        try:
            st = recorder.tick() if recorder is not None else tree.tick()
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


# ---- trials -------------------------------------------------------------------------------
def _experiment(path: Path) -> dict:
    from b3py import experiment, schemas
    data, warnings = experiment.read(path)
    for w in warnings:
        click.echo(str(w), err=True)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of settings (scenario: fire-2, ...)")
    if "space" in data:
        raise ConfigError(f"{path}: this is a sweep file (it has a search space): run it with "
                          f"`b3py sweep {path}`")
    probs = list(schemas.check(data, "experiment.schema.json", str(path)))
    if not probs:
        from b3py.experiment import out_problem
        probs = [p for p in [out_problem(path, data.get("out"))] if p]
    if probs:
        raise ConfigError("\n".join(str(p) for p in probs))
    return data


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


class _Progress:
    """Progress of a run on stderr: click's bar on a terminal, else a plain line now and then
    (every 10 % or 15 s), so batch logs show the run is alive."""

    def __init__(self, total: int, quiet: bool):
        import time
        self.total, self.done, self.quiet = total, 0, quiet
        self.tty = sys.stderr.isatty()
        self.bar: Any = None
        self.last = time.monotonic()
        self.step = max(1, total // 10)

    def __enter__(self) -> _Progress:
        if not self.quiet and self.tty:
            self.bar = click.progressbar(length=self.total, label="trials", file=sys.stderr)
            self.bar.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)

    def __call__(self, n: int) -> None:
        import time
        self.done += n
        if self.quiet:
            return
        if n == 0:  # the run started: a log, and a script waiting for it, see it
            if self.bar is None:
                click.echo(f"trials: 0/{self.total} started", err=True)
            return
        if self.bar is not None:
            self.bar.update(n)
            return
        now = time.monotonic()
        if self.done % self.step == 0 or self.done == self.total or now - self.last > 15:
            self.last = now
            click.echo(f"trials: {self.done}/{self.total} done", err=True)


@cli.command()
@click.argument("source", required=False, metavar="[TREE|EXPERIMENT.yaml]")
@click.option("--scenario", help="fire-1, fire-2, or module:Class of your own.")
@click.option("--trials", type=click.IntRange(min=1), help="[default: 30]")
@click.option("--iterations", type=click.IntRange(min=1), help="Ticks per trial [default: 400].")
@click.option("--seed", type=click.IntRange(min=0), help="[default: 0] " + SEEDS)
@click.option("--out", type=click.Path(file_okay=False), help="Report folder [default: out/SCENARIO]; "
              "it holds exactly this run afterwards (b3py replaces only its own files).")
@click.option("--force", is_flag=True, help="Write into a non-empty folder b3py did not write.")
@click.option("--baseline", type=click.Choice(["random"]), help="Also run the random baseline.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), help="Worker processes [default: 1].")
@click.option("--cluster", metavar="ADDRESS", help="Run the trials on a Dask distributed "
              "scheduler (tcp://host:8786); needs b3py[sweep]. " + SEEDS)
@click.option("--no-plot", is_flag=True, help="Skip curves.png/svg (batch jobs, sweeps).")
@click.option("--trace-trial", type=click.IntRange(min=0), default=None, metavar="N",
              help="Also write the trace of learning trial N (trace-trial-NNN.jsonl): the same "
              "trial as in the report, every hook call, status, blackboard change, decision and "
              "update.")
@click.option("--quiet", "-q", is_flag=True, help="No progress on stderr.")
@tick_budget_option
@max_nodes_option
@tree_option
@nodes_option
@declared_option
def trials(source: str | None, scenario: str | None, trials: int | None, iterations: int | None,
           seed: int | None, out: str | None, force: bool, baseline: str | None,
           jobs: int | None, cluster: str | None, no_plot: bool, trace_trial: int | None,
           quiet: bool,
           tick_budget: int | None,
           max_nodes: int | None, tree_name: str | None, nodes: tuple[str, ...],
           declared: bool) -> None:
    """Run trials of a scenario on a tree and write an accuracy report.

    Writes report.json, report.md, curves.csv, curves.png/svg (with the plot extra) and the
    final Q-tables into --out, and prints the table. Ctrl-C stops and keeps finished trials.

    Examples:

      b3py trials --scenario fire-2 --baseline random

      b3py trials trees/fire-scenario-2.json --scenario fire-2 --trials 30 --seed 0 --out out

      b3py trials trees/experiment-fire-2.yaml
    """
    from b3py import report, scenarios
    from b3py import trials as tr
    from b3py.outdir import OutputDir
    cfg: dict[str, Any] = {}
    base = Path.cwd()
    tree = source
    experiment = None
    if source and source.endswith((".yaml", ".yml")):
        cfg = _experiment(Path(source))
        base = Path(source).resolve().parent
        tree = cfg.get("tree")
        experiment = source
    elif source:
        _not_b3py_file(source, "trials")
    from_file = not scenario and bool(cfg.get("scenario"))
    scenario = scenario or cfg.get("scenario")
    if not scenario:
        raise click.UsageError("give --scenario (fire-1, fire-2, or module:Class)")
    try:
        scenarios.make(scenario, allow_import=not from_file)
    except B3Error as e:
        raise ConfigError(f"{source}:/scenario: {e}" if from_file else str(e)) from None
    settings = tr.Settings(
        tree=b3py.trees.resolve_tree(tree, base, scenario), scenario=scenario,
        trials=trials or cfg.get("trials", 30), iterations=iterations or cfg.get("iterations", 400),
        seed=seed if seed is not None else cfg.get("seed", 0), jobs=jobs or cfg.get("jobs", 1),
        baseline=baseline or cfg.get("baseline"), overrides=cfg.get("overrides") or {},
        tree_name=tree_name or cfg.get("tree_name"), experiment=experiment, nodes=nodes,
        declared=declared, tick_budget=tick_budget, max_nodes=max_nodes, cluster=cluster)
    out_dir = Path(os.path.normpath(out or (base / cfg["out"] if "out" in cfg else
                                        Path("out") / scenario)))
    if trace_trial is not None and trace_trial >= settings.trials:
        raise click.BadParameter(f"{trace_trial} is not a trial of this run (0 to "
                                 f"{settings.trials - 1})", param_hint="--trace-trial")
    prepared = tr.prepare(settings)  # every check before the first trial, once
    warnings = prepared[1]
    from b3py.errors import summarize
    for line in summarize(warnings):
        click.echo(line, err=True)
    from b3py.pool import Pool
    with Pool.open(settings.jobs, settings.cluster) as pool, OutputDir(out_dir, force) as od:
        total = settings.trials * (2 if settings.baseline else 1)
        with _Progress(total, quiet) as progress:
            result = tr.run(settings, progress, prepared, pool)
        if result["interrupted"] and not any(r["arm"] == "learning" for r in result["results"]):
            click.echo(f"interrupted before the first trial finished: nothing written ({out_dir} "
                       "is as it was)", err=True)
            sys.exit(130)
        with _DeferInterrupt() as late:  # the report is written as a unit
            rep, written = report.write(result, out_dir, plots=not no_plot)
            if trace_trial is not None and not result["interrupted"]:
                written.append(tr.trace_trial(settings, trace_trial, out_dir, prepared[0]))
            od.finish(written)
    if late.hit:
        result["interrupted"] = True
    click.echo(report.markdown(rep), nl=False)
    spent = [r for r in result["results"] if r.get("exhausted_ticks")]
    if spent:
        click.echo(f"warning: {sum(r['exhausted_ticks'] for r in spent)} tick(s) in "
                   f"{len(spent)} trial(s) ended with ERROR: {spent[0]['exhausted']}", err=True)
    plots = ", curves.png, curves.svg" if rep["_plots"] else (
        "" if no_plot else " (no plot: pip install 'b3py[plot]')")
    if trace_trial is not None and not result["interrupted"]:
        plots += f", trace-trial-{trace_trial:03d}.jsonl"
    click.echo(f"\nwrote {out_dir}/report.json, report.md, curves.csv{plots}, qtables/"
               f"  ·  {result['cpu_seconds']:.2f} s CPU")
    if result["interrupted"]:
        click.echo("interrupted: the report holds the finished trials only", err=True)
        sys.exit(130)


# ---- build --------------------------------------------------------------------------------
@cli.command()
@click.argument("source", type=click.Path(exists=True), metavar="WORKDIR|WORKSPACE|TREE")
@click.option("-o", "--output", "out", type=click.Path(file_okay=False), required=True,
              help="Folder for the built trees (each at its path relative to the work folder).")
@palette_option
def build(source: str, out: str, palette: str | None) -> None:
    """Build Behavior3 v2 trees as the editors' build does: subtrees inlined, overrides applied,
    argument defaults filled, ids renumbered with the tree's prefix, editor-only keys dropped,
    `export: false` trees skipped.

    Every tree is checked against the palette; every problem of every tree is printed at the
    end. Exit 0 when clean, 2 when any tree has errors (the trees are written either way, as the
    editors write them).

    Example: b3py build sample/workspace.b3-workspace -o build/
    """
    from b3py import v2
    from b3py.atomic import write_text
    from b3py.errors import count_line, summarize
    from b3py.outdir import writable_dir
    from b3py.v2 import build as vb
    from b3py.v2.palette import find_workdir
    src = Path(source)
    if src.is_dir():
        workdir = src
        pal = Path(palette) if palette else (src / v2.palette.PALETTE_NAME
                                             if (src / v2.palette.PALETTE_NAME).is_file() else None)
        trees = vb.tree_files(workdir)
    elif src.suffix == ".b3-workspace":
        workdir = src.resolve().parent
        pal = Path(palette) if palette else (workdir / v2.palette.PALETTE_NAME
                                             if (workdir / v2.palette.PALETTE_NAME).is_file()
                                             else None)
        trees = vb.tree_files(workdir)
    else:
        workdir, found, _ = find_workdir(src)
        pal = Path(palette) if palette else found
        trees = [src]
    out_dir = Path(out)
    writable_dir(out_dir, "--output")
    if out_dir.resolve() == workdir.resolve() or workdir.resolve() in out_dir.resolve().parents:
        trees = [t for t in trees if out_dir.resolve() not in t.resolve().parents]
    errors: list = []
    warnings: list = []
    built = skipped = 0
    for t in trees:
        parse_warnings: list = []
        try:
            data, _ = b3py.loader.read_source(str(t), parse_warnings)
        except B3Error as e:
            errors += getattr(e, "problems", [])
            continue
        if not v2.is_v2(data):
            continue  # not a tree (a palette, a settings file)
        try:
            proj = v2.open_tree(t, pal, workdir=workdir, data=data,
                                parse_warnings=parse_warnings)
        except B3Error as e:
            errors += getattr(e, "problems", [])
            continue
        errors += proj.errors
        warnings += proj.warnings
        tree = vb.build_tree(proj.tree, proj.palette)
        if tree is None:
            skipped += 1
            click.echo(f"skip: {t} (export: false)")
            if len(trees) == 1:
                click.echo(f"{t}: the tree has \"export\": false (a tree in progress, which the "
                           "editors' build skips): nothing written; set export to true to build "
                           "it (`b3py tick` and `validate` take it as it is)", err=True)
            continue
        rel = t.resolve().relative_to(workdir.resolve()) if workdir.resolve() in \
            t.resolve().parents else Path(t.name)
        dest = out_dir / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        write_text(dest, vb.dumps(tree))
        built += 1
        click.echo(f"build: {dest}")
    for line in summarize(list(dict.fromkeys(errors + warnings))):
        click.echo(line, err=True)
    click.echo(f"built {built} tree(s), skipped {skipped}; "
               + count_line(len(set(errors)), len(set(warnings)), built + skipped), err=True)
    if errors:
        sys.exit(2)


# ---- sweep --------------------------------------------------------------------------------
class _SweepProgress:
    """One line per finished point on stderr: its objective, the best so far, points left, ETA."""

    def __init__(self, total: int, done: int, quiet: bool):
        import time
        self.total, self.done, self.quiet = total, done, quiet
        self.start_done, self.t0 = done, time.monotonic()
        self.best: tuple[float, int] | None = None

    def __call__(self, ev: dict) -> None:
        import math
        import time
        self.done += 1
        v = ev["value"]
        if not ev["pruned"] and not math.isnan(v) and (self.best is None or v > self.best[0]):
            self.best = (v, ev["number"])
        if self.quiet:
            return
        rate = (time.monotonic() - self.t0) / max(1, self.done - self.start_done)
        left = max(0, self.total - self.done) * rate
        what = "pruned at" if ev["pruned"] else "objective"
        best = f"best {self.best[0]:.4f} (point {self.best[1]})" if self.best else "no best yet"
        click.echo(f"point {ev['number']}: {what} {v:.4f} · {best} · {self.done}/{self.total} "
                   f"points · ETA {int(left // 60)}:{int(left % 60):02d}", err=True)


@cli.command()
@click.argument("file", required=False, type=click.Path(dir_okay=False), metavar="[SWEEP.yaml]")
@click.option("--out", type=click.Path(file_okay=False),
              help="Output folder, holding the study [default: the file's out, else out/NAME].")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=1, show_default=True,
              help="Local worker processes.")
@click.option("--cluster", metavar="ADDRESS", help="Run the trials on a Dask distributed "
              "scheduler (tcp://host:8786) instead of local processes.")
@click.option("--scenario", metavar="NAME", help="The scenario, overriding the file's: fire-1, "
              "fire-2, or module:Class of your own (importable by every worker).")
@click.option("--trials-per-point", type=click.IntRange(min=1), default=None, metavar="N",
              help="Trials per training seed for each point [default: the file's, else 10].")
@click.option("--storage", metavar="URL", help="Optuna storage: an RDB URL (postgresql://..., "
              "mysql://...) several machines can share [default: sqlite in --out].")
@click.option("--resume", "resume", type=click.Path(file_okay=False), metavar="DIR",
              help="Continue the sweep stored in DIR (no sweep file needed).")
@click.option("--report", "report_only", type=click.Path(file_okay=False), metavar="DIR",
              help="Write the report files of the sweep stored in DIR again; run nothing.")
@click.option("--force", is_flag=True, help="Start in a non-empty folder b3py did not write.")
@click.option("--no-plot", is_flag=True, help="Skip objective.png and params.png.")
@click.option("--quiet", "-q", is_flag=True, help="No progress on stderr.")
@nodes_option
@declared_option
def sweep(file: str | None, out: str | None, jobs: int, cluster: str | None,
          scenario: str | None, trials_per_point: int | None, storage: str | None,
          resume: str | None,
          report_only: str | None, force: bool, no_plot: bool, quiet: bool,
          nodes: tuple[str, ...], declared: bool) -> None:
    """Search learning-node settings (Optuna) by running trials, here or on a Dask cluster.

    Each point (a set of property values by node title) is scored by its trials on the training
    seeds; the best point is then run on held-out seeds against the tree's own settings. Writes
    sweep.json, sweep.md, points.csv, best.yaml (an experiment `b3py trials` runs) and plots into
    --out, with the study (study.db). Killed or stopped, the same command continues where it
    stopped. The same sweep file gives the same result with any --jobs or --cluster.

    Examples:

      b3py sweep trees/fire-2-sweep.yaml --jobs 2

      b3py sweep trees/fire-2-sweep.yaml --cluster tcp://10.0.0.5:8786

      b3py sweep --report out/fire-2-sweep
    """
    from b3py import sweep as sw
    from b3py import sweep_report
    from b3py.outdir import OutputDir
    from b3py.pool import Pool
    given = [x for x in (file, resume, report_only) if x]
    if len(given) != 1:
        raise click.UsageError("give a sweep file, or --resume DIR, or --report DIR (one of them)")
    if file:
        from b3py.trees import tree_path
        if not Path(file).exists() and tree_path(Path(file).name).is_file():
            file = str(tree_path(Path(file).name))  # a sweep file shipped with b3py, by name
        if file.endswith(".json"):
            _not_b3py_file(file, "sweep")
        spec, data, warnings = sw.read_spec(file, trials_per_point, nodes, declared, scenario)
        for w in warnings:
            click.echo(str(w), err=True)
        out_dir = Path(os.path.normpath(out or spec.out or Path("out") / Path(file).stem))
    else:
        out_dir = Path(resume or report_only)
        if out and Path(out) != out_dir:
            raise click.UsageError("--out with --resume/--report: the folder is DIR")
        db = out_dir / sw.DB
        if storage is None and not db.is_file():
            raise ConfigError(f"{out_dir}: no sweep here ({db} does not exist)")
        spec, data = sw.open_study(storage or sw.sqlite_url(out_dir))
        if trials_per_point is not None or scenario is not None:
            raise click.UsageError("--trials-per-point and --scenario change the sweep: not with "
                                   "--resume/--report")
    if report_only:
        with OutputDir(out_dir, force=True) as od:
            s = sw.Sweep(spec, data, storage or sw.sqlite_url(out_dir), lease=False)
            best = s.best()
            result = s.result(s.study.user_attrs.get(f"holdout-{best.number}") if best else None)
            written = sweep_report.write(result, out_dir, plots=not no_plot)
            od.finish(written + [out_dir / sw.DB])
        click.echo(f"wrote {out_dir}/sweep.json, sweep.md, points.csv"
                   f"{', best.yaml' if result['best'] else ''}")
        return
    sw._import_optuna()  # say what to install before any folder is touched
    with Pool.open(jobs, cluster) as pool, OutputDir(out_dir, force) as od:
        url = storage or sw.sqlite_url(out_dir)
        if storage is None:
            od.record([out_dir / sw.DB])  # a rerun after a kill continues in this folder
        s = sw.Sweep(spec, data, url)
        done0 = sum(t.state.is_finished() for t in s.study.get_trials(deepcopy=False))
        progress = _SweepProgress(spec.points, done0, quiet)
        if not quiet:
            click.echo(f"sweep: {spec.points} points ({done0} done), "
                       f"{spec.runs_per_point} trials each, on {pool.where}", err=True)
        try:
            s.search(pool, progress)
            holdout = None
            if not s.interrupted:  # the budget is spent (points, or time): evaluate the best
                best = s.best()
                if not quiet and best is not None and \
                        f"holdout-{best.number}" not in s.study.user_attrs:
                    click.echo(f"held-out evaluation: {len(spec.holdout_seeds)} seeds × "
                               f"{spec.holdout_trials} trials, best point and the tree's own "
                               "settings", err=True)
                holdout = s.holdout(pool)
        finally:
            trouble = s.release()
            if trouble:
                click.echo(f"warning: {trouble}", err=True)
        with _DeferInterrupt() as late:
            result = s.result(holdout)
            written = sweep_report.write(result, out_dir, plots=not no_plot)
            od.finish(written + ([out_dir / sw.DB] if storage is None else []))
    _sweep_summary(result, out_dir)
    if s.interrupted or late.hit:
        click.echo(f"interrupted: {result['points_done']} of {spec.points} points done; the "
                   "study is kept: run the same command again to continue", err=True)
        sys.exit(130)


def _sweep_summary(result: dict, out_dir: Path) -> None:
    best, h = result["best"], result.get("holdout")
    if best is None:
        click.echo("no point finished yet")
    else:
        params = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in best["params"].items())
        click.echo(f"best point {best['number']}: objective {best['value']:.4f} ({params})")
    if h:
        b, t = h["best"], h["tree"]
        click.echo(f"held-out seeds: best {b['mean']:.4f} ± {b['std'] or 0:.4f}, the tree's own "
                   f"settings {t['mean']:.4f} ± {t['std'] or 0:.4f} (mean ± std across seeds)")
    click.echo(f"wrote {out_dir}/sweep.json, sweep.md, points.csv"
               f"{', best.yaml' if best else ''}")


# ---- qtable -------------------------------------------------------------------------------
@cli.group()
def qtable() -> None:
    """Inspect, compare and reset Q-table files."""


def _read_qtable(file: str) -> dict:
    """A Q-table file, or a clear word on what else the file is."""
    from b3py import qtable as qt
    kind = _own_kind(file)
    if kind is not None and kind != "b3py-qtable":
        what, use = _OWN_KINDS[kind]
        raise ConfigError(f"{file}: this is {what}, not a Q-table. Use: {use}")
    if kind is None:
        try:
            data, _ = b3py.loader.read_source(file)
        except B3Error:
            data = None
        if data is not None and b3py.loader.detect(data) is not None:
            raise ConfigError(f"{file}: this is a Behavior3 tree ({b3py.loader.detect(data)}), not "
                              "a Q-table; `b3py show FILE` draws it, and Q-tables are written by "
                              "`b3py tick --qtables` and `b3py trials` (qtables/)")
    return qt.read(file)


@qtable.command("show")
@click.argument("file", type=click.Path(dir_okay=False))
def qtable_show(file: str) -> None:
    """Print each node's table: state × action, the greedy choice marked *.

    Nodes are labelled by title, actions by child title, states by their variables.

    Example: b3py qtable show out/fire-2/qtables/trial-000.json
    """
    from b3py import qtable as qt
    from b3py.display import terminal_safe
    data = _read_qtable(file)
    for nid, entry in data["nodes"].items():
        acts = entry["actions"]
        labels = [terminal_safe(a if len(a) <= 16 else a[:15] + "…")
                  for a in entry.get("labels") or acts]
        n = len(entry["states"])
        click.echo(terminal_safe(qt.node_label(nid, entry)) + f"  {n:,} state{'s' if n != 1 else ''}")
        rows = [(terminal_safe(qt.state_label(entry, st)), best, q) for st, best, q in qt.greedy(entry)]
        width = max([len(r[0]) for r in rows] + [5])
        click.echo("  " + "state".ljust(width) + "".join(f"{a:>17}" for a in labels))
        for label, best, q in rows:
            cells = "".join(f"{_q(v):>16}{'*' if acts[i] == best else ' '}" for i, v in enumerate(q))
            click.echo("  " + label.ljust(width) + cells)
        if not entry["states"]:
            click.echo("  (empty)")


def _q(v: float) -> str:
    return f"{v:.3f}" if abs(v) < 1e12 else f"{v:.3e}"


@qtable.command("diff")
@click.argument("a", type=click.Path(dir_okay=False))
@click.argument("b", type=click.Path(dir_okay=False))
@click.option("--tolerance", type=float, default=1e-9, show_default=True)
def qtable_diff(a: str, b: str, tolerance: float) -> None:
    """Show where two Q-tables differ (values and greedy choices). Exit 1 when they differ.

    Example: b3py qtable diff run1.json run2.json
    """
    from b3py import qtable as qt
    from b3py.display import terminal_safe
    da, db = _read_qtable(a), _read_qtable(b)
    differ = False

    def out(text: str) -> None:
        click.echo(terminal_safe(text))

    for nid in sorted(set(da["nodes"]) | set(db["nodes"])):
        ea, eb = da["nodes"].get(nid), db["nodes"].get(nid)
        label = qt.node_label(nid, ea or eb)
        if ea is None or eb is None:
            out(f"{label}: only in {a if eb is None else b}")
            differ = True
            continue
        if ea["actions"] != eb["actions"]:
            out(f"{label}: actions differ: {ea['actions']} vs {eb['actions']}")
            differ = True
            continue
        names = dict(zip(ea["actions"], ea.get("labels") or ea["actions"]))
        sa = {json.dumps(s["state"]): s for s in ea["states"]}
        sb = {json.dumps(s["state"]): s for s in eb["states"]}
        for st in sorted(set(sa) | set(sb)):
            xa, xb = sa.get(st), sb.get(st)
            slabel = qt.state_label(ea, (xa or xb)["state"])
            if xa is None or xb is None:
                out(f"{label} [{slabel}]: only in {a if xb is None else b}")
                differ = True
                continue
            qa, qb = xa["q"], xb["q"]
            if any(abs(x - y) > tolerance for x, y in zip(qa, qb)):
                ga, gb = ea["actions"][qa.index(max(qa))], eb["actions"][qb.index(max(qb))]
                vals = ", ".join(f"{names[act]} {_q(x)} → {_q(y)}" for act, x, y
                                 in zip(ea["actions"], qa, qb) if abs(x - y) > tolerance)
                out(f"{label} [{slabel}]: {vals}" +
                    (f"  greedy {names[ga]} → {names[gb]}" if ga != gb else ""))
                differ = True
    if not differ:
        click.echo("same")
    sys.exit(1 if differ else 0)


@qtable.command("reset")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--node", "node_id", metavar="ID|PREFIX|TITLE",
              help="Reset only this node's table (its id, an id prefix or its title).")
def qtable_reset(file: str, node_id: str | None) -> None:
    """Empty the tables of a Q-table file (atomic; the tree fingerprint and the file's mode are
    kept).

    Example: b3py qtable reset qtables.json --node "Use extinguisher"
    """
    from b3py import qtable as qt
    data = _read_qtable(file)
    ids = qt.reset(file, node_id)
    click.echo(f"reset {len(ids)} node(s): " + ", ".join(
        f"{data['nodes'][i].get('title') or i} ({i})" for i in ids))


def main() -> None:
    """Entry point: B3Errors print their message and exit with their code, never a traceback;
    a closed pipe (``b3py ... | head``) ends quietly; text the terminal cannot encode is escaped."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")  # type: ignore[union-attr]
        except (AttributeError, ValueError):
            pass
    try:
        rc = cli.main(standalone_mode=False)
        sys.stdout.flush()
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.ClickException as e:
        e.show()
        sys.exit(e.exit_code)
    except (click.Abort, KeyboardInterrupt):
        click.echo("aborted", err=True)
        sys.exit(130)
    except B3Error as e:
        click.echo(e.show(), err=True)
        sys.exit(e.exit_code)
    except BrokenPipeError:
        _quiet_stdout()
        sys.exit(0)
    sys.exit(rc if isinstance(rc, int) else 0)


if __name__ == "__main__":
    main()
