"""``trials``: the paper's experiments, and your own scenarios'."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import click

import b3py
from b3py.base.errors import B3Error, ConfigError

from .common import (
    SEEDS,
    _not_b3py_file,
    _write_report,
    debug_options,
    declared_option,
    max_nodes_option,
    nodes_option,
    tick_budget_option,
    tree_option,
)


def _experiment(path: Path) -> dict:
    from b3py.base import schemas
    from b3py.runs import experiment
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
        from b3py.runs.experiment import out_problem
        probs = [p for p in [out_problem(path, data.get("out"))] if p]
    if probs:
        raise ConfigError("\n".join(str(p) for p in probs))
    return data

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

@click.command()
@click.argument("source", required=False, metavar="[TREE|EXPERIMENT.yaml]")
@click.option("--scenario", help="fire-1, fire-2, gym:ENV_ID[,key=value...] (a Gymnasium "
              "environment, b3py[gym]), or module:Class of your own.")
@click.option("--trials", type=click.IntRange(min=1), help="[default: 30]")
@click.option("--iterations", type=click.IntRange(min=1), help="Ticks per trial [default: 400].")
@click.option("--seed", type=click.IntRange(min=0), help="[default: 0] " + SEEDS)
@click.option("--out", type=click.Path(file_okay=False), help="Report folder [default: out/SCENARIO]; "
              "it holds exactly this run afterwards (b3py replaces only its own files).")
@click.option("--force", is_flag=True, help="Write into a non-empty folder b3py did not write.")
@click.option("--baseline", type=click.Choice(["random", "flat-q"]),
              help="Also run the random baseline (fire scenarios) or flat Q-learning (gym:).")
@click.option("--episodes", type=click.IntRange(min=1), help="gym: episodes per trial "
              "[default: 1000].")
@click.option("--eval-every", type=click.IntRange(min=1), help="gym: score the greedy policy "
              "exactly every N episodes [default: 50].")
@click.option("--eval-episodes", type=click.IntRange(min=1), help="gym: an environment with "
              "no transition table to score on exactly (CartPole...): each greedy return is the "
              "mean of N seeded episodes [default: 100].")
@click.option("--flat-episodes", type=click.IntRange(min=1), help="gym: the flat baseline's "
              "episodes [default: --episodes].")
@click.option("--jobs", "-j", type=click.IntRange(min=1), help="Worker processes [default: 1].")
@click.option("--cluster", metavar="ADDRESS", help="Run the trials on a Dask distributed "
              "scheduler (tcp://host:8786); needs b3py[sweep]. " + SEEDS)
@click.option("--no-plot", is_flag=True, help="Skip curves.png/svg (batch jobs, sweeps).")
@click.option("--batch", is_flag=True, default=None, help="Run all trials of each arm at once, "
              "as one b3py.batch tree in the scenario's vectorised world (fire-1, fire-2), in "
              "this process: the same report, trial for trial, several times faster for "
              "hundreds of trials.")
@click.option("--trace-trial", type=click.IntRange(min=0), default=None, metavar="N",
              help="Also write the trace of learning trial N (trace-trial-NNN.jsonl): the same "
              "trial as in the report, every hook call, status, blackboard change, decision and "
              "update.")
@click.option("--quiet", "-q", is_flag=True, help="No progress on stderr.")
@debug_options("Run one learning trial (--trace-trial N, default 0) under the live debugger "
               "instead of the experiment")
@tick_budget_option
@max_nodes_option
@tree_option
@nodes_option
@declared_option
def trials(source: str | None, scenario: str | None, trials: int | None, iterations: int | None,
           seed: int | None, out: str | None, force: bool, baseline: str | None,
           episodes: int | None, eval_every: int | None, eval_episodes: int | None,
           flat_episodes: int | None, jobs: int | None,
           cluster: str | None, no_plot: bool, batch: bool | None, trace_trial: int | None,
           quiet: bool,
           tick_budget: int | None,
           max_nodes: int | None, tree_name: str | None, nodes: tuple[str, ...],
           declared: bool, debug_port: int | None = None,
           breakpoints: str | None = None) -> None:
    """Run trials of a scenario on a tree and write an accuracy report.

    Writes report.json, report.md, curves.csv, curves.png/svg (with the plot extra) and the
    final Q-tables into --out, and prints the table. Ctrl-C stops and keeps finished trials.

    Examples:

      b3py trials --scenario fire-2 --baseline random

      b3py trials trees/fire-scenario-2.json --scenario fire-2 --trials 30 --seed 0 --out out

      b3py trials examples/experiment-fire-2.yaml

      b3py trials --scenario gym:Taxi-v4 --episodes 1500 --baseline flat-q
    """
    from b3py.runs import report, scenarios
    from b3py.runs import trials as tr
    from b3py.runs.outdir import OutputDir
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
    if breakpoints and debug_port is None:
        raise click.UsageError("--breakpoints is for a debugged trial: give --debug too")
    batch = bool(batch if batch is not None else cfg.get("batch", False))
    if batch and scenario and scenario.startswith("gym:"):
        raise click.UsageError("--batch: a gym:ENV_ID scenario has no vectorised world (its "
                               "trials run one by one; --jobs runs them in parallel)")
    if scenario and scenario.startswith("gym:"):
        from .gym_trials import run_gym
        if from_file:
            try:
                b3py.scenarios.make(scenario, allow_import=False)
            except B3Error as e:
                raise ConfigError(f"{source}:/scenario: {e}") from None
        if cfg.get("iterations") is not None:
            raise ConfigError(f"{source}:/iterations: a gym scenario's trial is episodes: "
                              "write episodes")
        gym_tree = b3py.scenarios.resolve_tree(tree, base, scenario) if tree else None
        run_gym(scenario[4:], gym_tree, trials or cfg.get("trials"),
                episodes or cfg.get("episodes"), eval_every or cfg.get("eval_every"),
                flat_episodes or cfg.get("flat_episodes"),
                seed if seed is not None else cfg.get("seed"), baseline or cfg.get("baseline"),
                out or (str(base / cfg["out"]) if "out" in cfg else None), force, no_plot, quiet,
                {"--iterations": iterations,
                 "--tick-budget": tick_budget, "--max-nodes": max_nodes,
                 "--tree": tree_name or cfg.get("tree_name"), "--nodes": nodes,
                 "--declared": declared}, cfg.get("overrides") or {},
                (trace_trial or 0, debug_port, breakpoints) if debug_port is not None else None,
                jobs=jobs or cfg.get("jobs") or 1, cluster=cluster,
                eval_episodes=eval_episodes or cfg.get("eval_episodes"),
                trace_trial=trace_trial if debug_port is None else None)
        return
    if episodes is not None or eval_every is not None or flat_episodes is not None or \
            eval_episodes is not None:
        raise click.UsageError("--episodes, --eval-every, --eval-episodes and --flat-episodes are for "
                               "gym:ENV_ID scenarios")
    if baseline == "flat-q":
        raise click.UsageError("--baseline flat-q is for gym:ENV_ID scenarios (fire: random)")
    if not scenario:
        raise click.UsageError("give --scenario (fire-1, fire-2, or module:Class)")
    try:
        scenarios.make(scenario, allow_import=not from_file)
    except B3Error as e:
        raise ConfigError(f"{source}:/scenario: {e}" if from_file else str(e)) from None
    settings = tr.Settings(
        tree=b3py.scenarios.resolve_tree(tree, base, scenario), scenario=scenario,
        trials=trials or cfg.get("trials", 30), iterations=iterations or cfg.get("iterations", 400),
        seed=seed if seed is not None else cfg.get("seed", 0), jobs=jobs or cfg.get("jobs", 1),
        baseline=baseline or cfg.get("baseline"), overrides=cfg.get("overrides") or {},
        tree_name=tree_name or cfg.get("tree_name"), experiment=experiment, nodes=nodes,
        declared=declared, tick_budget=tick_budget, max_nodes=max_nodes, cluster=cluster,
        batch=batch)
    out_dir = Path(os.path.normpath(out or (base / cfg["out"] if "out" in cfg else
                                        Path("out") / scenario)))
    if trace_trial is not None and trace_trial >= settings.trials:
        raise click.BadParameter(f"{trace_trial} is not a trial of this run (0 to "
                                 f"{settings.trials - 1})", param_hint="--trace-trial")
    prepared = tr.prepare(settings)  # every check before the first trial, once
    warnings = prepared[1]
    from b3py.base.errors import summarize
    for line in summarize(warnings):
        click.echo(line, err=True)
    if debug_port is not None:
        from .debugging import debug_trial
        debug_trial(settings, prepared[0], trace_trial or 0, debug_port, breakpoints)
        return
    from b3py.runs.pool import Pool
    with Pool.open(settings.jobs, settings.cluster) as pool, OutputDir(out_dir, force) as od:
        total = settings.trials * (2 if settings.baseline else 1)
        with _Progress(total, quiet) as progress:
            result = tr.run(settings, progress, prepared, pool)
        def write() -> tuple[Any, list]:
            rep, written = report.write(result, out_dir, plots=not no_plot)
            if trace_trial is not None and not result["interrupted"]:
                written.append(tr.trace_trial(settings, trace_trial, out_dir, prepared[0]))
            return rep, written
        rep, written, late = _write_report(
            od, out_dir, not result["interrupted"] or
            any(r["arm"] == "learning" for r in result["results"]), write)
    if late:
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
