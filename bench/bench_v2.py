"""Behavior3 v2 trees: b3py's v2 tick against its classic tick on the same shape and against npm
behavior3 1.3.0 on Node.js, side by side; and what an agent of a loaded v2 tree costs.

Run from the repository root after the README's set-up:  .venv/bin/python bench/bench_v2.py
Options: --seconds S (per row, default 3), --skip-js; --paired N: N rounds of b3py v2, b3py
classic and behavior3 one after the other, each round's ratios and their medians (the
machine's speed drifts over seconds: two best-of figures minutes apart need not compare).

Rows (node executions per second, best of 4 rounds; the machine is shared):
- sequence-1101: a Sequence of 100 Sequences of 10 leaves of the user's own class (each returns
  success: every node is executed every tick). b3py v2 (``b3py.v2.load`` of the same tree as an
  editor JSON file, the leaf a ``V2Node`` subclass), b3py classic (``b3py.BehaviorTree`` with a
  ``b3py.Action`` leaf) and npm behavior3 1.3.0 (bench/b3v2_bench.mjs, the leaf a ``Node``
  subclass).
- agent(): the microseconds ``tree.agent()`` takes to make an agent of a loaded tree (1,000
  agents), against one ``b3py.v2.load`` of the file.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import b3py
from b3py import v2
from b3py.v2.runtime import V2Node

HERE = Path(__file__).resolve().parent
ROUNDS = 4
OUTER, INNER = 100, 10
NODES = 1 + OUTER * (1 + INNER)


class Ok(V2Node):
    """The user's own leaf (not a built-in)."""

    name, children = "Ok", 0

    def on_tick(self, tree, status):
        return "success"


class OkClassic(b3py.Action):
    def tick(self, tick):
        return b3py.SUCCESS


def v2_file(folder: Path) -> Path:
    ids = iter(range(1, 10 ** 6))
    kids = [{"id": next(ids), "name": "Sequence",
             "children": [{"id": next(ids), "name": "Ok"} for _ in range(INNER)]}
            for _ in range(OUTER)]
    f = folder / "sequence-1101.json"
    f.write_text(json.dumps({"name": "sequence-1101",
                             "root": {"id": next(ids), "name": "Sequence", "children": kids}}))
    return f


def rate(tick, seconds: float) -> float:
    best = 0.0
    for _ in range(ROUNDS):
        n = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds / ROUNDS:
            for _ in range(10):
                tick()
            n += 10
        best = max(best, n * NODES / (time.perf_counter() - t0))
    return best


def js_rate(seconds: float) -> float | None:
    if not shutil.which("node") or not (HERE.parent / "tests/oracle/node_modules/behavior3").is_dir():
        return None
    out = subprocess.run(["node", str(HERE / "b3v2_bench.mjs"), str(seconds), str(ROUNDS),
                          str(OUTER), str(INNER)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)["rate"]


def paired(tree, classic, bb, pairs: int, seconds: float) -> None:
    """``pairs`` rounds of the three, one after the other: each round's ratios compare them
    under the same load."""
    if js_rate(0.1) is None:
        raise SystemExit("--paired needs node and tests/oracle's behavior3 (npm ci)")
    vs_js, vs_cl = [], []
    for i in range(pairs):
        r_v2 = rate(tree.tick, seconds)
        r_cl = rate(lambda: classic.tick(None, bb), seconds)
        js = js_rate(seconds)
        vs_js.append(r_v2 / js)
        vs_cl.append(r_cl / r_v2)
        print(f"  round {i + 1}: b3py v2 {r_v2 / 1e6:.2f} M, classic {r_cl / 1e6:.2f} M, "
              f"behavior3 {js / 1e6:.2f} M: v2 ÷ behavior3 {vs_js[-1]:.2f}×, a v2 tick "
              f"{vs_cl[-1]:.2f}× the classic one", flush=True)

    def spread(xs: list[float]) -> str:
        x = sorted(xs)
        return f"median {x[len(x) // 2]:.2f}× (range {x[0]:.2f}–{x[-1]:.2f}×)"
    print(f"\n{pairs} rounds of {seconds:g} s each: b3py v2 ÷ behavior3 {spread(vs_js)}; a v2 "
          f"tick costs {spread(vs_cl)} the classic one")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--skip-js", action="store_true")
    ap.add_argument("--paired", type=int, metavar="N",
                    help="N rounds of the three one after the other, and the rounds' ratios")
    args = ap.parse_args()
    node = subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip() \
        if shutil.which("node") else "no node"
    print(f"b3py {b3py.__version__} · Python {platform.python_version()} · {node} · "
          f"{os.cpu_count()} cores · {args.seconds:g} s per row")
    with tempfile.TemporaryDirectory() as d:
        f = v2_file(Path(d))
        tree = v2.load(f, nodes={"Ok": Ok})
        assert tree.tick() == "success"
        classic = b3py.BehaviorTree(b3py.Sequence([b3py.Sequence([OkClassic() for _ in
                                                                  range(INNER)])
                                                   for _ in range(OUTER)]))
        bb = b3py.Blackboard()
        if args.paired:
            print("\nsequence-1101, the user's own leaves, rounds one after the other")
            paired(tree, classic, bb, args.paired, args.seconds)
            return
        js = None if args.skip_js else js_rate(args.seconds)
        r_v2 = rate(tree.tick, args.seconds)
        r_cl = rate(lambda: classic.tick(None, bb), args.seconds)
        print("\nsequence-1101, the user's own leaves (node executions/s)")
        print(f"  b3py v2                   {r_v2 / 1e6:7.2f} M")
        print(f"  b3py classic              {r_cl / 1e6:7.2f} M   a v2 tick costs "
              f"{r_cl / r_v2:.2f}× the classic one")
        if js:
            print(f"  npm behavior3 1.3.0 (V8)  {js / 1e6:7.2f} M   b3py v2 ÷ behavior3 "
                  f"{r_v2 / js:.2f}×")
        t0 = time.perf_counter()
        v2.load(f, nodes={"Ok": Ok})
        load = time.perf_counter() - t0
        t0 = time.perf_counter()
        agents = [tree.agent() for _ in range(1000)]
        per = (time.perf_counter() - t0) / len(agents)
        assert all(a.tick() == "success" for a in agents[:10])
        print(f"\nagents of the loaded tree: tree.agent() {per * 1e6:.1f} µs each; one "
              f"v2.load of the file {load * 1e3:.1f} ms")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
