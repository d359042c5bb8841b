"""The debugger (issue 23): how long from a breakpoint's node being reached to the pause being
seen by a client over the protocol, on a 1,101-node tree (Sequence of 100 Sequences of 10
leaves, breakpoint on the last leaf); the same with 10 agents on one port; and what the
untraced tick costs on a tree never debugged and on one attached and then detached (it must
not change: the two are timed in turns), beside the debugged tick with no breakpoint.

  .venv/bin/python bench/bench_debug.py
"""

from __future__ import annotations

import json
import statistics
import threading
import time
import urllib.request

import b3py
import b3py.debug
from b3py.core.actions import Succeeder
from b3py.core.composites import Sequence


def tree_1101() -> b3py.BehaviorTree:
    return b3py.BehaviorTree(Sequence(children=[Sequence(children=[Succeeder() for _ in range(10)])
                                                for _ in range(100)]))


def ticks_per_s(tree: b3py.BehaviorTree, bb: b3py.Blackboard, tick, n: int = 2000) -> float:
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            tick()
        best = max(best, n / (time.perf_counter() - t0))
    return best


def pause_latency(agents: int, reps: int = 20) -> list[float]:
    """Seconds from the tick's start to a long-polling client seeing the pause, the breakpoint
    on the last of 1,101 nodes (so the whole tree runs, debugged, before it)."""
    tree = tree_1101()
    last = list(tree.nodes())[-1]
    d = b3py.debug.Debugger()
    sessions = [d.attach(tree, b3py.Blackboard(), name=f"npc-{i}") for i in range(agents)]
    from b3py.debug.breakpoints import check_breakpoint
    from b3py.debug.server import serve
    d.breakpoints = [b3py.debug.Breakpoint(check_breakpoint(
        {"node": last.id, "agent": f"npc-{agents - 1}"}, sessions[0].nodes))]
    port = serve(d, 0)
    base = f"http://127.0.0.1:{port}"
    out = []
    for _ in range(reps):
        with urllib.request.urlopen(f"{base}/api/state?agent=npc-{agents - 1}") as r:
            v = json.loads(r.read())["version"]
        t0 = time.perf_counter()

        def run():
            for s in sessions:
                s.tick(None)
        th = threading.Thread(target=run)
        th.start()
        while True:
            with urllib.request.urlopen(f"{base}/api/state?agent=npc-{agents - 1}&since={v}") as r:
                st = json.loads(r.read())
            v = st["version"]
            if st["paused"]:
                out.append(time.perf_counter() - t0)
                break
        req = urllib.request.Request(f"{base}/api/command", data=json.dumps(
            {"cmd": "continue", "agent": f"npc-{agents - 1}"}).encode(),
            headers={"Content-Type": "application/json"})
        urllib.request.urlopen(req).read()
        th.join()
    d.close()
    return out


def main() -> None:
    # the same tree twice: one never debugged, one attached and detached, timed in turns
    plain, tree = tree_1101(), tree_1101()
    bb_plain, bb = b3py.Blackboard(), b3py.Blackboard()
    s = b3py.debug.Session(tree, bb)
    debugged = ticks_per_s(tree, bb, lambda: s.tick(None), n=200)
    s.lines.clear()
    s.debugger.detach(s)
    before = after = 0.0
    for _ in range(3):
        before = max(before, ticks_per_s(plain, bb_plain, lambda: plain.tick(None, bb_plain)))
        after = max(after, ticks_per_s(tree, bb, lambda: tree.tick(None, bb)))
    print("1,101-node tree, ticks/s (best of 9 rounds, the two untraced trees in turns):")
    print(f"  untraced, never debugged     {before:10,.0f}")
    print(f"  debugged, no breakpoint      {debugged:10,.0f}  ({before / debugged:.0f}x slower)")
    print(f"  untraced, after detaching    {after:10,.0f}  ({after / before:.2f}x of never)")
    for agents in (1, 10):
        lat = pause_latency(agents)
        print(f"breakpoint to pause seen by a client, {agents} agent(s) on one port: median "
              f"{statistics.median(lat) * 1000:.1f} ms, max {max(lat) * 1000:.1f} ms "
              f"({len(lat)} runs)")


if __name__ == "__main__":
    main()
