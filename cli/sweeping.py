"""``sweep``: tune learning-node settings with Optuna, here or on a Dask cluster."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

from b3py.base.errors import ConfigError

from .common import (
    _DeferInterrupt,
    _not_b3py_file,
    declared_option,
    nodes_option,
)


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

@click.command()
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
    from b3py.runs import sweep as sw
    from b3py.runs import sweep_report
    from b3py.runs.outdir import OutputDir
    from b3py.runs.pool import Pool
    given = [x for x in (file, resume, report_only) if x]
    if len(given) != 1:
        raise click.UsageError("give a sweep file, or --resume DIR, or --report DIR (one of them)")
    if file:
        from b3py.runs.trees import tree_path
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
