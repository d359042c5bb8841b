"""Tick-path benchmark: node executions per second, b3py against its peers, side by side.

Run from the repository root after the README's set-up:  .venv/bin/python bench/bench.py
Options: --seconds S (per tree and runtime, default 3), --skip-js, --skip-py-trees, --only TREE,
--skip-trials; --paired N: N rounds per tree of b3py then behavior3js, one after the other, and
the spread of the rounds' ratios (with --only TREE, that tree's).

Each rate is the best of 5 rounds (the machine is shared). Rows: b3py default, b3py
compat="behavior3js", b3py default with a Tracer attached, py_trees (same shapes,
root.tick_once()) and behavior3js 0.2.2 on Node.js, each tree in a Node process of its own
(one process running every tree in turn made V8's call sites polymorphic: the later trees ran
1.4-1.9 times slower, to b3py's advantage, until this was changed). The trees whose leaves are built-ins
(Succeeder, Failer) show the compiled path at its best: a built-in leaf that finishes in the
tick compiles to its status (b3py/compiled.py); the "-own-leaves" trees have the same shape with
leaves of the user's own class, as real trees have. Counts are node executions (each _execute /
tick of a node) of exactly the ticks timed: replayed from a fresh tree with a Tracer for b3py
(and the limit, which runs the same executions), from nodeCount during the run for
behavior3js, from a replay marking the visited nodes for py_trees. Also: load and validate
times and the memory per loaded node of 1,001-, 10,001- and 100,001-node files against
json.loads of the same text, the memory one agent costs, many agents on one tree, and the trials
rows of bench_trials.py (b3py trials against bench/resim_fire.py as whole processes).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import shutil
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import b3py

HERE = Path(__file__).resolve().parent
ROUNDS = 5


class Alternate(b3py.Action):
    """RUNNING, SUCCESS, RUNNING, ... (per node, like the JS and py_trees versions)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.k = 0

    def tick(self, tick):
        self.k += 1
        return b3py.RUNNING if self.k % 2 else b3py.SUCCESS


class Succeed(b3py.Action):
    """A leaf of the user's own (not a built-in: b3py compiles built-in leaves to their status)."""

    def tick(self, tick):
        return b3py.SUCCESS


class Fail(b3py.Action):
    def tick(self, tick):
        return b3py.FAILURE


def seq_of_seqs(outer: int, inner: int, last_fails: bool, top: str,
                own: bool = False) -> b3py.BaseNode:
    ok, bad = (Succeed, Fail) if own else (b3py.Succeeder, b3py.Failer)
    kids = [b3py.Sequence([bad() if last_fails and j == inner - 1 else ok()
                           for j in range(inner)]) for _ in range(outer)]
    return b3py.Priority(kids) if top == "priority" else b3py.Sequence(kids)


def mem_chain(depth: int) -> b3py.BaseNode:
    node: b3py.BaseNode = Alternate()
    for _ in range(depth):
        node = b3py.MemSequence([Alternate(), node])
    return node


SHAPES = {
    "sequence-1101": lambda: seq_of_seqs(100, 10, False, "sequence"),
    "priority-1101": lambda: seq_of_seqs(100, 10, True, "priority"),
    "sequence-1101-own-leaves": lambda: seq_of_seqs(100, 10, False, "sequence", True),
    "priority-1101-own-leaves": lambda: seq_of_seqs(100, 10, True, "priority", True),
    "memsequence-chain-10": lambda: mem_chain(10),
    "memsequence-chain-500": lambda: mem_chain(500),
    "tree-10001": lambda: seq_of_seqs(1000, 9, False, "sequence"),
}


def per_round(counts, rounds: list[int]) -> list[int]:
    """Node executions in each timed round, from a replay that counts them tick by tick.

    The stateful trees (the chains) vary per tick over long cycles: a 500-deep chain's running
    path grows one level every other tick, so counting on a short sample undercounts it
    2.5-fold. The count therefore comes from exactly the ticks that were timed, replayed from a
    fresh tree. A tree whose count is the same on each of its first 200 ticks is taken to be
    constant (the stateless wide trees, whose traced replay would take 30 times the timed run).
    ``counts`` yields the executions of tick 1, 2, ... of a fresh tree."""
    total = sum(rounds)
    first = [next(counts) for _ in range(min(200, total))]
    if len(set(first)) == 1:
        return [first[0] * r for r in rounds]
    seen = first + [next(counts) for _ in range(total - len(first))]
    out, at = [], 0
    for r in rounds:
        out.append(sum(seen[at:at + r]))
        at += r
    return out


def b3py_counts(make, compat):
    """Executions of each tick of a fresh tree (a Tracer's enter events)."""
    tree = b3py.BehaviorTree(make(), compat=compat)
    tr = b3py.Tracer()
    tree.trace(tr)
    bb = b3py.Blackboard()
    while True:
        tree.tick(None, bb)
        yield sum(1 for e in tr.take()[0] if e[0] == "enter")


def bench_b3py(make, compat, seconds: float, traced: bool = False,
               limit_of: str | None = None, rounds_of: int = ROUNDS) -> float:
    tree = b3py.BehaviorTree(make(), compat=compat)
    if limit_of is not None:  # the CPython limit drives the same tree (bench/limit.py)
        import limit
        limit.limited(tree, limit_of)
    tracer = b3py.Tracer() if traced else None
    if tracer:
        tree.trace(tracer)
    bb = b3py.Blackboard()
    tick = tree.tick
    rounds, times = [], []
    gc.collect()
    for _ in range(rounds_of):  # best of several rounds: the machine is shared and noisy
        ticks = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds / rounds_of:
            for _ in range(10):
                tick(None, bb)
            ticks += 10
            if tracer:
                tracer.take()
        times.append(time.perf_counter() - t0)
        rounds.append(ticks)
    # the limit runs exactly b3py's executions (limit.verify checks it tick by tick)
    done = per_round(b3py_counts(make, compat), rounds)
    return max(n / t for n, t in zip(done, times))


def bench_py_trees(name: str, seconds: float) -> float | None:
    try:
        import py_trees
        from py_trees.common import Status
    except ImportError:
        return None

    class PAlt(py_trees.behaviour.Behaviour):
        def __init__(self, name):
            super().__init__(name)
            self.k = 0

        def update(self):
            self.k += 1
            return Status.RUNNING if self.k % 2 else Status.SUCCESS

    def leaf(fail):
        return (py_trees.behaviours.Failure if fail else py_trees.behaviours.Success)(name="l")

    def seqs(outer, inner, last_fails, top):
        kids = [py_trees.composites.Sequence("s", memory=False, children=[
            leaf(last_fails and j == inner - 1) for j in range(inner)]) for _ in range(outer)]
        if top == "priority":
            return py_trees.composites.Selector("p", memory=False, children=kids)
        return py_trees.composites.Sequence("s", memory=False, children=kids)

    def chain(depth):
        node = PAlt("a")
        for _ in range(depth):
            node = py_trees.composites.Sequence("m", memory=True, children=[PAlt("a"), node])
        return node

    make = {"sequence-1101": lambda: seqs(100, 10, False, "sequence"),
            "priority-1101": lambda: seqs(100, 10, True, "priority"),
            "sequence-1101-own-leaves": lambda: seqs(100, 10, False, "sequence"),
            "priority-1101-own-leaves": lambda: seqs(100, 10, True, "priority"),
            "memsequence-chain-10": lambda: chain(10),
            "memsequence-chain-500": lambda: chain(500),
            "tree-10001": lambda: seqs(1000, 9, False, "sequence")}[name]
    def counts():  # py_trees has no node counter: the nodes whose tick ran, tick by tick
        root = make()
        while True:
            for n in root.iterate():
                n._b3_seen = False
            for n in root.iterate():
                orig = n.tick

                def wrapped(orig=orig, n=n):
                    n._b3_seen = True
                    yield from orig()
                n.tick = wrapped
            root.tick_once()
            yield sum(1 for n in root.iterate() if n._b3_seen)
            for n in root.iterate():
                del n.tick

    root = make()
    rounds, times = [], []
    for _ in range(ROUNDS):
        ticks = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds / ROUNDS:
            root.tick_once()
            ticks += 1
        times.append(time.perf_counter() - t0)
        rounds.append(ticks)
    done = per_round(counts(), rounds)
    return max(n / t for n, t in zip(done, times))


def bench_js(seconds: float, rounds: int = ROUNDS, only: str | None = None) -> dict | None:
    if not shutil.which("node") or not (HERE.parent / "tests/oracle/node_modules/behavior3js").is_dir():
        return None
    out = subprocess.run(["node", str(HERE / "b3js_bench.js"), str(seconds), str(rounds),
                          *([only] if only else [])],
                         capture_output=True, text=True, check=True)
    return {k: v["nodes_per_s"] for k, v in json.loads(out.stdout).items()}


def load_time(groups: int = 1000) -> tuple[float, float, int, float, float]:
    """(load s, validate s, nodes, json.loads s, KiB per node of the loaded tree)."""
    tree = b3py.BehaviorTree(seq_of_seqs(groups, 9, False, "sequence"))
    data = tree.dump()
    text = json.dumps(data)
    b3py.load(json.dumps(b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder()])).dump()),
              warn=False)  # warm: the schema validators are built on first use
    t_json = float("inf")
    for _ in range(3):  # best of three: a single json.loads of a big file varies twofold
        t0 = time.perf_counter()
        json.loads(text)
        t_json = min(t_json, time.perf_counter() - t0)
    t_load = float("inf")
    for _ in range(3):  # best of three too: both sides of the ratio measured alike
        gc.collect()
        t0 = time.perf_counter()
        loaded = b3py.load(text, warn=False)
        t_load = min(t_load, time.perf_counter() - t0)
        del loaded
    gc.collect()  # (tracemalloc slows a load tenfold: timed above, measured here)
    tracemalloc.start()
    loaded = b3py.load(text, warn=False)
    size, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del loaded
    kib = size / len(data["nodes"]) / 1024
    t0 = time.perf_counter()
    errors, _, _ = b3py.validate(text)
    t_val = time.perf_counter() - t0
    assert not errors
    n = len(data["nodes"])
    return t_load, t_val, n, t_json, kib


def agent_cost() -> tuple[float, float]:
    tree = b3py.BehaviorTree(SHAPES["sequence-1101"]())
    gc.collect()
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    boards = [b3py.Blackboard() for _ in range(1000)]
    for bb in boards:
        tree.tick(None, bb)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    per_agent = sum(s.size_diff for s in after.compare_to(before, "filename")) / 1000
    t0 = time.perf_counter()
    for bb in boards:
        tree.tick(None, bb)
    per_tick = (time.perf_counter() - t0) / 1000
    return per_agent, per_tick


def _node_version() -> str:
    if not shutil.which("node"):
        return "absent"
    return subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()


def small_tree_agents() -> float:
    """Agent ticks per second: one 7-node tree (a guarded Priority) over 1,000 blackboards."""
    def make():
        return b3py.Priority([b3py.Sequence([b3py.Failer(), b3py.Succeeder()]),
                              b3py.Sequence([b3py.Succeeder(), b3py.Runner()]), b3py.Succeeder()])
    tree = b3py.BehaviorTree(make())
    boards = [b3py.Blackboard() for _ in range(1000)]
    tick = tree.tick
    best = 0.0
    for _ in range(ROUNDS):
        t0 = time.perf_counter()
        for _ in range(20):
            for bb in boards:
                tick(None, bb)
        best = max(best, 20_000 / (time.perf_counter() - t0))
    return best


def paired(name: str, make, pairs: int, seconds: float) -> None:
    """``pairs`` rounds of ``seconds`` each (the best of its two halves), b3py then behavior3js
    (a Node process of its own) on one tree, one after the other: each round's ratio compares
    the two under the same load (the machine's speed drifts over seconds; two best-of-N
    figures taken minutes apart need not)."""
    ratios, py, js = [], [], []
    for _ in range(pairs):
        p = bench_b3py(make, None, seconds, rounds_of=2)  # (best of two halves: V8's
        j = bench_js(seconds, 2, name)  # first half warms its compiler up)
        if j is None:
            raise SystemExit("--paired needs node and tests/oracle's behavior3js (npm ci)")
        py.append(p)
        js.append(j[name])
        ratios.append(p / j[name])
    r = sorted(ratios)
    print(f"{name:<26}{pairs} pairs of {seconds:g} s: b3py ÷ behavior3js {r[0]:.2f}–{r[-1]:.2f}×"
          f" (median {r[len(r) // 2]:.2f}×; best b3py {max(py):,.0f}, best behavior3js "
          f"{max(js):,.0f}: {max(py) / max(js):.2f}×)")
    print("  each pair: " + ", ".join(f"{x:.2f}" for x in ratios))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--skip-js", action="store_true")
    ap.add_argument("--skip-py-trees", action="store_true")
    ap.add_argument("--only", metavar="TREE", help="only this tree's rows (and no load rows)")
    ap.add_argument("--skip-trials", action="store_true",
                    help="no trials rows (bench_trials.py: whole processes, best of 3)")
    ap.add_argument("--paired", type=int, metavar="N",
                    help="N rounds per tree of b3py then behavior3js, one after the other, "
                    "and the spread of the rounds' ratios (--seconds per round)")
    args = ap.parse_args()
    if args.paired:
        sys.path.insert(0, str(HERE))
        for name, make in SHAPES.items():
            if not args.only or name == args.only:
                paired(name, make, args.paired, args.seconds)
        return
    try:
        from importlib.metadata import version
        ptv = version("py_trees")
    except Exception:
        ptv = "not installed (pip install 'b3py[bench]')"
    print(f"b3py {b3py.__version__} · Python {platform.python_version()} · py_trees {ptv} · "
          f"node {_node_version()}"
          f" · {os.cpu_count()} cores · {args.seconds:g} s per row")
    js = None
    if not args.skip_js:  # each tree in a process of its own: one process running every tree
        js = {}  # one after another made V8's call sites polymorphic and the later trees
        for name in SHAPES:  # 1.4-1.9 times slower (measured on the own-leaves and chain rows)
            if not args.only or name == args.only:
                got = bench_js(args.seconds, ROUNDS, name)
                if got is None:
                    js = None
                    break
                js.update(got)
    print(f"\n{'tree':<26}{'runtime':<26}{'node executions/s':>18}{'vs b3py':>9}"
          f"{'vs behavior3js':>16}{'vs limit':>10}")
    sys.path.insert(0, str(HERE))
    import limit
    for name, make in SHAPES.items():
        if args.only and name != args.only:
            continue
        limit.verify(name, make)  # the limit keeps b3py's exact bookkeeping, tick by tick
        base = bench_b3py(make, None, args.seconds)
        rows = [("b3py default", base),
                ("b3py compat=behavior3js", bench_b3py(make, "behavior3js", args.seconds)),
                ("b3py default, traced", bench_b3py(make, None, args.seconds / 2, traced=True)),
                ("CPython limit (limit.py)", bench_b3py(make, None, args.seconds,
                                                        limit_of=name))]
        if not args.skip_py_trees:
            rows.append((f"py_trees {ptv.split()[0]}", bench_py_trees(name, args.seconds)))
        if js is not None:
            rows.append(("behavior3js 0.2.2 (node)", js[name]))
        ref = js[name] if js is not None else None
        lim = rows[3][1]
        for label, rate in rows:
            if rate is None:
                continue
            vs_js = f"{rate / ref:>15.2f}x" if ref else f"{'':>16}"
            print(f"{name:<26}{label:<26}{rate:>18,.0f}{rate / base:>8.2f}x{vs_js}"
                  f"{rate / lim:>9.2f}x")
    if args.only:
        return
    print(f"\n{'editor file':<22}{'json.loads':>12}{'b3py.load':>12}{'ratio':>8}{'validate':>12}"
          f"{'KiB/node':>10}")
    for groups in (100, 1000, 10000):
        t_load, t_val, n, t_json, kib = load_time(groups)
        print(f"{f'{n:,} nodes':<22}{t_json * 1000:>10.0f}ms{t_load * 1000:>10.0f}ms"
              f"{t_load / t_json:>7.1f}x{t_val * 1000:>10.0f}ms{kib:>10.2f}")
    per_agent, per_tick = agent_cost()
    print(f"1,000 agents on one 1,101-node tree: {per_agent / 1024:.1f} KiB per agent "
          f"(its blackboard), {per_tick * 1e6:.0f} µs per agent tick")
    print(f"1,000 agents on one 7-node tree: {small_tree_agents():,.0f} agent ticks/s")
    if not args.skip_trials:  # the paper's main job against its plain re-simulation
        import bench_trials
        bench_trials.print_rows(bench_trials.process_rows(3))


if __name__ == "__main__":
    sys.exit(main())
