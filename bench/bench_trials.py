"""Speed of the paper's main job: one 30-trial × 400-iteration experiment of scenario 2.

Run: .venv/bin/python bench/bench_trials.py [--repeat 5] [--profile]
Prints the CPU time of each run (floor: under 1 s) and, with --profile, where it goes.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time

from b3py import trials as tr
from b3py.trees import tree_path


def one(seed: int) -> float:
    s = tr.Settings(tree=str(tree_path("fire-scenario-2.json")), scenario="fire-2", trials=30,
                    iterations=400, seed=seed)
    t0 = time.process_time()
    tr.run(s)
    return time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    one(0)  # warm imports
    times = [one(seed) for seed in range(args.repeat)]
    print(f"scenario 2, 30 trials × 400 iterations: CPU {min(times):.3f} s best, "
          f"{sum(times) / len(times):.3f} s mean of {len(times)} runs (floor: < 1 s)")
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
