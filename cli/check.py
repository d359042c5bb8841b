"""Checking and drawing files: ``validate``, ``show``, ``nodes``, ``upgrade``."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

import b3py
from b3py.base.errors import B3Error, ConfigError

from .common import (
    _limit,
    _not_b3py_file,
    _own_file,
    _registry,
    _v2_classes,
    _warnings,
    _with_scenario,
    _writable_file,
    compat_option,
    declared_option,
    max_nodes_option,
    nodes_option,
    palette_option,
    tree_option,
)


@click.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@nodes_option
@declared_option
@compat_option
@click.option("--strict", is_flag=True, help="Exit 1 when there are warnings (and no errors).")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text",
              show_default=True)
@max_nodes_option
@palette_option
@click.option("--scenario", metavar="NAME",
              help="Register a scenario's node classes too (fire-1, fire-2, gym:ENV_ID, "
              "module:Class): its trees' own leaves, as trials and tick register them.")
def validate(files: tuple[str, ...], nodes: tuple[str, ...], declared: bool, compat: str | None,
             strict: bool, fmt: str, max_nodes: int | None, palette: str | None,
             scenario: str | None) -> None:
    """Check editor files against the schemas and the node registry (Behavior3 v2 trees against
    their node palette; b3py's own Q-table, report, experiment and sweep files against theirs).

    Prints every problem as FILE:/json/pointer: message. Exit 0 when clean, 1 with warnings
    under --strict, 2 on errors.

    Examples: b3py validate trees/*.json --declared
              b3py validate trees/taxi-maxq.json --scenario gym:Taxi-v4
    """
    reg = _registry(nodes)
    if scenario:
        _with_scenario(reg, scenario)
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
            from b3py.base.errors import summarize
            for line in summarize([*errors, *warnings]):
                click.echo(line)
            if not errors:
                click.echo(f"{f}: ok ({kind}{f', {len(warnings)} warning(s)' if warnings else ''})")
    if fmt == "json":
        click.echo(json.dumps(rows, indent=2, ensure_ascii=False))
    elif len(files) > 1 or all_errors or all_warnings:
        from b3py.base.errors import count_line
        click.echo(count_line(len(all_errors), len(all_warnings), len(files)))
    if all_errors:
        sys.exit(2)
    if all_warnings and strict:
        sys.exit(1)

def _v2_side_file(path: str) -> tuple[list, list, str] | None:
    """A Behavior3 v2 node palette (*.b3-setting) or workspace (*.b3-workspace), checked
    against its schema; None for anything else."""
    if not path.endswith((".b3-setting", ".b3-workspace")):
        return None  # (the v2 line is not imported for a classic file)
    from b3py.base.errors import LoadError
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
    from b3py.base import schemas
    from b3py.base.errors import Problem
    from b3py.learning import qtable
    own = _own_file(path)
    if own is None:
        return None
    kind, data = own
    if kind == "b3py-trace":
        return _trace_problems(path), [], "b3py trace"
    if kind == "sweep-file":
        from b3py.runs import sweep
        _, _, warnings, probs = sweep.check_file(path)
        return probs, warnings, "sweep file"
    if kind == "experiment":
        from b3py.runs import experiment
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
    if kind == "b3py-gym-report":
        return list(schemas.check(data, "gym-report.schema.json", path)), [], "b3py gym report"
    return list(schemas.check(data, "report.schema.json", path)), [], "b3py report"

def _trace_problems(path: str) -> list:
    """Every line of a trace against the trace schema, as ``b3py view`` checks them (the first
    must be its header); at most about 50 problems."""
    from b3py.base.errors import Problem
    from b3py.traces.trace import line_problems
    probs: list = []
    try:
        fh = open(path, encoding="utf-8")  # noqa: SIM115
    except OSError as e:
        return [Problem(path, "", f"cannot read: {e.strerror or e}")]
    with fh:
        for i, line in enumerate(fh, 1):
            probs += line_problems(line, f"{path} line {i}", i == 1)
            if len(probs) > 50:
                break
    return probs


def _experiment_problems(cfg: dict, path: Path) -> list:
    """An experiment file against what it names: the scenario, the tree, the overrides."""
    from b3py.base.errors import LoadError, Problem
    from b3py.runs import scenarios
    from b3py.runs import trials as tr
    try:
        scn = scenarios.make(cfg["scenario"], allow_import=False)
    except B3Error as e:
        return [Problem(str(path), "/scenario", str(e))]
    from b3py.runs.experiment import out_problem
    out = [p for p in [out_problem(path, cfg.get("out"))] if p]
    tree = b3py.scenarios.resolve_tree(cfg.get("tree"), path.resolve().parent, cfg["scenario"])
    try:
        doc = b3py.loader.read_document(tree, lenient=True)
    except LoadError as e:
        return [*out, Problem(str(path), "/tree", f"{tree}: {e.problems[0].message}")]
    return out + list(tr.override_problems(doc.data, cfg.get("overrides") or {},
                                           tr._registry(scn), str(path)))

@click.command()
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
    from b3py.classic.display import dot, render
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
    from b3py.base.errors import summarize
    from b3py.v2.display import render as render_v2
    if fmt == "dot":
        raise click.UsageError("--format dot draws classic trees; a v2 tree is drawn as text")
    proj = v2.open_tree(file, palette, data=data, nodes=_v2_classes(nodes) or None)
    for line in summarize(proj.problems):
        click.echo(line, err=True)
    tf = proj.tree.main
    title = f"{tf.data.get('name') or Path(file).stem}  (Behavior3 v2, {tf.generation})"
    click.echo(render_v2(proj.tree.root, title, ascii_only), nl=False)

@click.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False),
              help="Write here (default: print the JSON).")
def upgrade(file: str, out: str | None) -> None:
    """Rewrite an editor 0.1.x tree as an editor 0.3.0 tree export: node parameters move into
    properties (behavior3js 0.2+ and the 0.3.0 editor read only properties).

    Example: b3py upgrade old-tree.json -o tree.json
    """
    from b3py.base.atomic import write_json
    from b3py.classic.upgrade import upgrade as up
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

@click.command("nodes")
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
    from b3py.classic.writer import EDITOR_BUILTINS, custom_node_entry
    reg = _registry(nodes)
    if name is not None:
        cls = reg.get(name)
        if cls is None:
            hint = reg.suggest(name)
            raise click.UsageError(f"no node named {name!r}" + (
                f"; did you mean {' or '.join(map(repr, hint))}?" if hint else ""))
        click.echo(f"{name}  ({cls.category}, {'built-in' if cls.builtin else 'custom'})")
        doc = " ".join((cls.__doc__ or "").split()).replace("``", "")  # (reST literals, plain)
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

def _nodes_v2(nodes: tuple[str, ...]) -> None:
    from b3py.v2.palette import builtin_palette
    entries = [d.raw for d in builtin_palette().defs.values()]
    for name, cls in _v2_classes(nodes).items():
        entries = [e for e in entries if e["name"] != name]
        entries.append(cls.descriptor())
    click.echo(json.dumps(entries, indent=2, ensure_ascii=False))
