"""Speed of the paper's main job: one 30-trial × 400-iteration experiment of scenario 2.

Run: .venv/bin/python bench/bench_trials.py [--repeat 5] [--profile]
Prints the CPU time of the experiment in-process, then whole processes side by side (best of
--repeat, CPU of the process and its children): `b3py trials --no-plot`, `b3py trials` with its
plot, and bench/resim_fire.py, the same experiment in plain Python + numpy (no tree, no files),
with the ratios to it. With --profile, where the in-process time goes.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from b3py.trees import tree_path

from b3py import trials as tr


def one(seed: int) -> float:
    s = tr.Settings(tree=str(tree_path("fire-scenario-2.json")), scenario="fire-2", trials=30,
                    iterations=400, seed=seed)
    t0 = time.process_time()
    tr.run(s)
    return time.process_time() - t0


def process_cpu(cmd: list[str], repeat: int, env: dict | None = None) -> float:
    """Best CPU seconds (user + system) of a whole process over ``repeat`` runs."""
    best = float("inf")
    for _ in range(repeat):
        t0 = os.times()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL,
                       env=None if env is None else {**os.environ, **env})
        t1 = os.times()
        best = min(best, (t1.children_user - t0.children_user) +
                   (t1.children_system - t0.children_system))
    return best


def process_rows(repeat: int) -> list[tuple[str, float]]:
    """(what, best CPU seconds of the whole process) for the plain script and b3py trials."""
    here = Path(__file__).resolve().parent
    b3 = str(Path(sys.executable).parent / "b3py")
    # bytecode as an installed package has it (an editable install compiles on first import,
    # and not at all under PYTHONDONTWRITEBYTECODE: each process would compile b3py again)
    import compileall
    import importlib.util
    for mod in ("b3py", "b3py.cli"):
        spec = importlib.util.find_spec(mod)
        if spec is not None and spec.submodule_search_locations:
            for folder in spec.submodule_search_locations:
                compileall.compile_dir(folder, quiet=1)
    with tempfile.TemporaryDirectory() as d:
        resim = [sys.executable, str(here / "resim_fire.py")]
        rows = [("bench/resim_fire.py (plain Python + numpy)", process_cpu(resim, repeat)),
                # what the b3py command gives itself (b3py/_entry.py): numpy's BLAS pool of a
                # thread per core costs CPU at import; the floor with the same setting
                ("  the same, OPENBLAS_NUM_THREADS=1",
                 process_cpu(resim, repeat, {"OPENBLAS_NUM_THREADS": "1"})),
                ("b3py trials --scenario fire-2 --no-plot",
                 process_cpu([b3, "trials", "--scenario", "fire-2", "--no-plot", "-q", "--out",
                              os.path.join(d, "a")], repeat)),
                ("b3py trials --scenario fire-2 (with its plot)",
                 process_cpu([b3, "trials", "--scenario", "fire-2", "-q", "--out",
                              os.path.join(d, "b")], repeat))]
    return rows


def print_rows(rows: list[tuple[str, float]]) -> None:
    print(f"\n{'whole process, 30 × 400, scenario 2':<48}{'CPU s':>8}{'ratio':>8}"
          f"{'ratio (1 BLAS thread)':>23}")
    for name, cpu in rows:
        print(f"{name:<48}{cpu:>8.3f}{cpu / rows[0][1]:>7.2f}x{cpu / rows[1][1]:>22.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    one(0)  # warm imports
    times = [one(seed) for seed in range(args.repeat)]
    print(f"scenario 2, 30 trials × 400 iterations: CPU {min(times):.3f} s best, "
          f"{sum(times) / len(times):.3f} s mean of {len(times)} runs (floor: < 1 s)")
    print_rows(process_rows(args.repeat))
    if args.profile:
        pr = cProfile.Profile()
        pr.enable()
        one(0)
        pr.disable()
        buf = io.StringIO()
        pstats.Stats(pr, stream=buf).sort_stats("tottime").print_stats(12)
        print(buf.getvalue())


if __name__ == "__main__":
    main()
