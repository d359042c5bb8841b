"""``b3py trials --batch`` against the trial loop, side by side, on the paper's fire scenarios.

Run from the repository root after the README's set-up:
    .venv/bin/python bench/bench_trials_batch.py
Options: --trials N (default 1,000), --iterations N (default 400), --rounds N (default 2).

Each row runs ``trials.run`` (what ``b3py trials`` runs, without writing the report) on the
shipped tree of the scenario, once trial by trial in this process (``--jobs 1``) and once as
one batch (``--batch``), alternating, best of the rounds; it checks that both gave the same
results, trial for trial (kept as JSON text, so that no run's objects are alive while the
other is timed: the collector's passes grow with them), and prints the seconds and their
ratio. The machine is shared: the
ratio is the figure to compare, both measured in the same run.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import platform
import time
from pathlib import Path

import numpy as np

from b3py.runs import trials
from b3py.runs.report import _clean  # (NaN as None: results compared as the report has them)

ROOT = Path(__file__).resolve().parent.parent


def row(scenario: str, n: int, iterations: int, rounds: int) -> tuple[float, float, bool]:
    tree = str(ROOT / "trees" / f"fire-scenario-{scenario[-1]}.json")
    best = {False: math.inf, True: math.inf}
    got = {}
    for _ in range(rounds):
        for batch in (False, True):
            st = trials.Settings(tree=tree, scenario=scenario, trials=n, iterations=iterations,
                                 seed=0, batch=batch)
            gc.collect()  # (each run with only its own objects alive, as in a user's process)
            t = time.perf_counter()
            res = trials.run(st)
            best[batch] = min(best[batch], time.perf_counter() - t)
            got[batch] = json.dumps(_clean(res["results"]), sort_keys=True)
            del res
    same = got[False] == got[True]
    return best[False], best[True], same


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--iterations", type=int, default=400)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    print(f"# trials --batch vs the trial loop: {a.trials} trials × {a.iterations} iterations, "
          f"best of {a.rounds} (Python {platform.python_version()}, numpy {np.__version__})\n")
    print("| scenario | trial by trial | --batch | speed-up | same results |")
    print("|---|---|---|---|---|")
    for scenario in ("fire-2", "fire-1"):
        loop, batch, same = row(scenario, a.trials, a.iterations, a.rounds)
        print(f"| {scenario} | {loop:.2f} s | {batch:.2f} s | {loop / batch:.1f}× | "
              f"{'yes' if same else 'NO'} |", flush=True)


if __name__ == "__main__":
    main()
