"""Cost of a sweep point on each backend: this process, local worker processes, a Dask cluster.

Run: .venv/bin/python bench/bench_sweep.py [--points 16] [--workers 2]
Runs the same small fire-2 sweep (TPE, batches of 4, SQLite study in a temporary folder) on
`--jobs 1`, `--jobs N` and a Dask LocalCluster of N worker processes, twice each:
- with 1 iteration per trial, so a trial costs almost nothing and the time per point is the
  sweep's own overhead (the sampler, the SQLite writes, sending the work and the results);
- with the usual 400 iterations, the real workload.
Prints wall seconds per point and the overhead per point against `--jobs 1`. Checks that every
backend found the same points (the results do not depend on the backend).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import yaml
from b3py.pool import Pool

from b3py import sweep as sw

SPACE = {"Choose a behaviour": {"alpha": {"low": 0.05, "high": 0.9, "log": True},
                                "epsilon": {"low": 0.001, "high": 0.1, "log": True}},
         "Use extinguisher": {"epsilon": [0.005, 0.05]}}


def sweep_once(tmp: Path, label: str, iterations: int, points: int, pool: Pool) -> tuple[float, list]:
    f = tmp / f"{label}-{iterations}.yaml"
    f.write_text(yaml.safe_dump({
        "scenario": "fire-2", "tree": "fire-scenario-2.json", "iterations": iterations,
        "trials_per_point": 6, "seed": 0, "batch": 4, "startup_points": 4,
        "budget": {"points": points}, "space": SPACE}))
    spec, data, _ = sw.read_spec(f)
    out = tmp / f"{label}-{iterations}"
    out.mkdir()
    t0 = time.perf_counter()
    s = sw.Sweep(spec, data, sw.sqlite_url(out))
    s.search(pool)
    wall = time.perf_counter() - t0
    s.release()
    res = s.result(None)
    return wall, [(p["number"], p["value"], json.dumps(p["params"])) for p in res["points"]]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    from distributed import LocalCluster
    cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    rows = []
    try:
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            with Pool.open(1) as pool:  # imports (Optuna, SQLAlchemy, TPE) are paid once, here
                sweep_once(tmp, "warm-up", 1, 4, pool)
            for iterations in (1, 400):
                found = {}
                base = None
                for label, pool in (("jobs 1", Pool.open(1)),
                                    (f"jobs {a.workers}", Pool.open(a.workers)),
                                    (f"dask {a.workers} workers",
                                     Pool.open(cluster=cluster.scheduler_address))):
                    with pool:
                        wall, pts = sweep_once(tmp, label.replace(" ", "-"), iterations,
                                               a.points, pool)
                    found[label] = pts
                    per = wall / a.points
                    base = per if base is None else base
                    rows.append((iterations, label, wall, per, per - base))
                assert len({json.dumps(v) for v in found.values()}) == 1, \
                    "the backends found different points"
    finally:
        cluster.close()
    print(f"fire-2 sweep: {a.points} points × 6 trials, TPE in batches of 4, SQLite study; "
          f"{a.workers} workers")
    print(f"{'iterations':>10}  {'backend':<18} {'wall s':>8} {'s/point':>9} {'vs jobs 1':>10}")
    for it, label, wall, per, extra in rows:
        print(f"{it:>10}  {label:<18} {wall:8.2f} {per:9.3f} {extra:+10.3f}")
    print("(1 iteration: the time per point is the sweep's own overhead; every backend found "
          "the same points)")


if __name__ == "__main__":
    main()
