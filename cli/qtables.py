"""``qtable show|diff|reset``: Q-table files."""

from __future__ import annotations

import json
import sys

import click

import b3py
from b3py.base.errors import B3Error, ConfigError

from .common import (
    _OWN_KINDS,
    _own_kind,
    _registry,
    _with_scenario,
    declared_option,
    nodes_option,
)


@click.group()
def qtable() -> None:
    """Inspect, compare, reset and rebind Q-table files."""

def _read_qtable(file: str) -> dict:
    """A Q-table file, or a clear word on what else the file is."""
    from b3py.learning import qtable as qt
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
    from b3py.classic.display import terminal_safe
    from b3py.learning import qtable as qt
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
    from b3py.classic.display import terminal_safe
    from b3py.learning import qtable as qt
    da, db = _read_qtable(a), _read_qtable(b)
    differ = False

    def out(text: str) -> None:
        click.echo(terminal_safe(text))

    for nid in [*da["nodes"], *(n for n in db["nodes"] if n not in da["nodes"])]:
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
        for st in sorted(set(sa) | set(sb), key=lambda st: qt.state_order(json.loads(st))):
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
    from b3py.learning import qtable as qt
    data = _read_qtable(file)
    ids = qt.reset(file, node_id)
    click.echo(f"reset {len(ids)} node(s): " + ", ".join(
        f"{data['nodes'][i].get('title') or i} ({i})" for i in ids))


@qtable.command("rebind")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--tree", "tree_file", required=True, type=click.Path(dir_okay=False),
              metavar="TREE", help="The edited tree the table is for.")
@click.option("--scenario", metavar="NAME", help="Register a scenario's node classes (fire-1, "
              "fire-2, gym:ENV_ID, module:Class), as trials and tick do.")
@nodes_option
@declared_option
def qtable_rebind(file: str, tree_file: str, scenario: str | None, nodes: tuple[str, ...],
                  declared: bool) -> None:
    """Make a Q-table file fit a tree that was edited since: the tree's fingerprint, the tables
    of its learning nodes that did not change (same id and actions) kept, the others empty,
    the nodes it no longer has dropped (atomic; the file's mode kept).

    Example: b3py qtable rebind qtables.json --tree trees/fire-scenario-2.json --scenario fire-2
    """
    from b3py.learning import qtable as qt
    _read_qtable(file)  # (a readable Q-table file, or its error, before the tree is loaded)
    reg = _registry(nodes)
    if scenario:
        _with_scenario(reg, scenario)
    from b3py import v2
    data, _ = b3py.loader.read_source(tree_file)
    if v2.is_v2(data):  # (a Behavior3 v2 tree's learning nodes keep Q-tables too)
        tree = v2.load(tree_file, nodes=reg, declared=declared, data=data)
    else:
        tree = b3py.load(tree_file, reg, declared=declared, qtables=False, warn=False)
    got = qt.rebind(file, tree)
    titles = {n.id: n.title or n.id for n in qt._learners(tree)}
    for what in ("kept", "emptied"):
        if got[what]:
            click.echo(f"{what} {len(got[what])}: " + ", ".join(titles[i] for i in got[what]))
    if got["dropped"]:
        click.echo(f"dropped {len(got['dropped'])} (not in the tree): " + ", ".join(got["dropped"]))
