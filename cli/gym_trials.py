"""``trials --scenario gym:ENV_ID``: trials of a tree in a Gymnasium environment (b3py[gym])."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import click

from b3py.base.errors import ConfigError

from .common import _show_warnings, _write_report


def shipped_tree(env: str) -> str:
    from b3py.runs.gym.envs import EnvSpec
    from b3py.runs.gym.scenario import SHIPPED
    from b3py.runs.gym.scenario import shipped_tree as find
    p = find(env)
    if p is None:
        raise ConfigError(f"b3py ships no tree for {EnvSpec.parse(env).env_id}: give one (b3py "
                          f"trials TREE --scenario gym:{env}); shipped: "
                          f"{', '.join(sorted(SHIPPED))}")
    return str(p)


def run_gym(env: str, tree: str | None, trials: int | None, episodes: int | None,
            eval_every: int | None, flat_episodes: int | None, seed: int | None,
            baseline: str | None, out: str | None, force: bool, no_plot: bool, quiet: bool,
            unsupported: dict, overrides: dict | None = None, debug: tuple | None = None,
            jobs: int = 1, cluster: str | None = None,
            eval_episodes: int | None = None, trace_trial: int | None = None) -> None:
    """``debug``: (trial, port, breakpoints): that trial under the debugger instead. ``jobs``,
    ``cluster``: where the trials run (``b3py.runs.pool``; the report is the same)."""
    from b3py.runs.gym import report
    from b3py.runs.gym.training import GymSettings, run
    from b3py.runs.outdir import OutputDir
    given = [k for k, v in unsupported.items() if v]
    if given:
        raise click.UsageError(f"{', '.join(given)}: not available with a gym scenario (a gym "
                               "trial is --episodes episodes, run here)")
    if baseline == "random":
        raise click.UsageError("--baseline random is for the fire scenarios; a gym scenario's "
                               "baseline is flat-q")
    settings = GymSettings(env=env, tree=tree or shipped_tree(env), episodes=episodes or 1000,
                           trials=trials or 5, seed=seed or 0, eval_every=eval_every or 50,
                           baseline=baseline, flat_episodes=flat_episodes,
                           eval_episodes=eval_episodes or 100,
                           overrides=overrides or {})
    if flat_episodes is not None and baseline != "flat-q":
        raise click.UsageError("--flat-episodes goes with --baseline flat-q")
    if eval_episodes is not None:
        from b3py.runs.gym.envs import EnvSpec
        from b3py.runs.gym.exact import as_table
        if as_table(EnvSpec.parse(env).make()) is not None:
            raise click.UsageError(f"--eval-episodes: gym:{env} is scored exactly (on its "
                                   "transition table, or Blackjack's rules); sampled episodes "
                                   "are for an environment without one")
    if trace_trial is not None and trace_trial >= settings.trials:
        raise click.BadParameter(f"{trace_trial} is not a trial of this run (0 to "
                                 f"{settings.trials - 1})", param_hint="--trace-trial")
    if debug is not None and (jobs > 1 or cluster):
        raise click.UsageError("--debug runs one trial here: not with --jobs or --cluster")
    if debug is not None:
        from .debugging import debug_gym_trial
        debug_gym_trial(settings, *debug)
        return
    from b3py.runs.trials import _cpu  # (this process and its finished worker processes)
    out_dir = Path(os.path.normpath(out or Path("out") / ("gym-" + env.split(",")[0])))
    t0 = _cpu()
    with OutputDir(out_dir, force) as od:
        done = [0]

        def progress(n: int) -> None:
            done[0] += n
            if not quiet:
                click.echo(f"trials: {done[0]}/{settings.trials} done", err=True)
        result = run(settings, progress, jobs=jobs, cluster=cluster, warned=_show_warnings)
        def write() -> tuple[Any, list]:
            rep, written = report.write(result, out_dir, plots=not no_plot)
            if trace_trial is not None and not result["interrupted"]:
                from b3py.runs.gym.training import trace_trial as trace
                written.append(trace(settings, trace_trial, out_dir))
            return rep, written
        rep, written, late = _write_report(
            od, out_dir, not result["interrupted"] or bool(result["results"]), write)
    click.echo(report.markdown(rep), nl=False)
    plots = ", curves.png, curves.svg" if any(p.suffix == ".png" for p in written) else ""
    if trace_trial is not None and not result["interrupted"]:
        plots += f", trace-trial-{trace_trial:03d}.jsonl"
    click.echo(f"\nwrote {out_dir}/report.json, report.md, curves.csv{plots}, qtables/  ·  "
               f"{_cpu() - t0:.2f} s CPU")
    if result["interrupted"] or late:
        click.echo("interrupted: the report holds the finished trials only", err=True)
        sys.exit(130)
