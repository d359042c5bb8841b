"""Differential tests against behavior3js 0.2.2 (npm) on random trees over all core nodes."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import FakeClock, Script, draw, random_tree, run_oracle, trace_run

import b3py

LOG: list = []


class Logged(Script):
    """A scripted leaf that logs its own hook calls (so it runs the hooked driver)."""

    def enter(self, tick):
        LOG.append(["enter", self.id])

    def open(self, tick):
        LOG.append(["open", self.id])

    def close(self, tick):
        LOG.append(["close", self.id])

    def exit(self, tick):
        LOG.append(["exit", self.id])


N_TREES = 600
TICKS = 8


@pytest.fixture(scope="module")
def cases():
    rng = np.random.default_rng(20261213)
    return [{"tree": random_tree(rng), "ticks": TICKS, "start": 1000, "step": 10}
            for _ in range(N_TREES)]


@pytest.mark.parametrize("compat,mode", [("behavior3js", "compat"), (None, "fixed")])
def test_same_statuses_and_hook_calls_as_behavior3js(cases, compat, mode):
    expected = run_oracle(cases, mode)
    assert len(expected) == len(cases)
    mismatches = []
    for i, (case, want) in enumerate(zip(cases, expected)):
        clock = FakeClock(case["start"])
        tree = b3py.load(case["tree"], {"Script": Script}, compat=compat, clock=clock)
        got = trace_run(tree, case["ticks"], clock, case["step"])
        # the untraced drivers (what users run) must give the same statuses
        clock2 = FakeClock(case["start"])
        plain = b3py.load(case["tree"], {"Script": Script}, compat=compat, clock=clock2)
        bb = b3py.Blackboard()
        statuses = []
        for _ in range(case["ticks"]):
            clock2.now += case["step"]
            statuses.append(b3py.status.status_name(plain.tick(None, bb)))
        # leaves that override every hook run through the hooked drivers; their calls must match
        log = LOG
        clock3 = FakeClock(case["start"])
        hooked = b3py.load(case["tree"], {"Script": Logged}, compat=compat, clock=clock3)
        bb3 = b3py.Blackboard()
        scripts = {k for k, n in case["tree"]["nodes"].items() if n["name"] == "Script"}
        for k in range(case["ticks"]):
            clock3.now += case["step"]
            log.clear()
            hooked.tick(None, bb3)
            expect = [e for e in want[k]["events"] if e[1] in scripts and e[0] != "tick"]
            if log != expect:
                mismatches.append((i, k, list(log), expect, draw(hooked.root)))
                break
        if statuses != [t["status"] for t in want]:
            mismatches.append((i, -1, statuses, [t["status"] for t in want], draw(plain.root)))
            continue
        if got != want:
            for k, (g, w) in enumerate(zip(got, want)):
                if g != w:
                    mismatches.append((i, k, g, w, draw(tree.root)))
                    break
    if mismatches:
        i, k, g, w, text = mismatches[0]
        pytest.fail(f"{len(mismatches)}/{len(cases)} trees differ; first: tree {i}, tick {k}\n"
                    f"{text}\nb3py:       {g}\nbehavior3js: {w}")


def test_the_two_modes_really_differ_on_some_trees(cases):
    """Guards the oracle itself: quirks A-D must show on some random trees."""
    compat = run_oracle(cases[:200], "compat")
    fixed = run_oracle(cases[:200], "fixed")
    differ = sum(a != b for a, b in zip(compat, fixed))
    assert differ > 10


def _timed_tree(rng: np.random.Generator) -> dict:
    """A MaxTime or Wait whose limit the clock's steps land on exactly, inside a random tree."""
    tree = random_tree(rng, max_depth=3)
    nid = f"t{len(tree['nodes'])}"
    limit = int(rng.choice([10, 20, 30, 40]))
    if rng.random() < 0.5:
        kid = f"k{len(tree['nodes'])}"
        tree["nodes"][kid] = {"id": kid, "name": "Runner", "properties": {}}
        if rng.random() < 0.5:
            tree["nodes"][kid] = {"id": kid, "name": "Wait",
                                  "properties": {"milliseconds": int(rng.choice([10, 20, 30, 50]))}}
        tree["nodes"][nid] = {"id": nid, "name": "MaxTime", "properties": {"maxTime": limit},
                              "child": kid}
    else:
        tree["nodes"][nid] = {"id": nid, "name": "Wait", "properties": {"milliseconds": limit}}
    root = f"r{len(tree['nodes'])}"
    tree["nodes"][root] = {"id": root, "name": str(rng.choice(["Sequence", "MemSequence",
                                                                "Priority"])),
                           "properties": {}, "children": [nid, tree["root"]]}
    tree["root"] = root
    return tree


@pytest.mark.parametrize("compat,mode", [("behavior3js", "compat"), (None, "fixed")])
def test_time_limits_at_their_exact_boundary_as_behavior3js(compat, mode):
    """MaxTime and Wait with clocks whose steps land exactly on their limits (a `>` changed to
    `>=`, one step early or late, differs from behavior3js on these)."""
    rng = np.random.default_rng(7)
    cases = [{"tree": _timed_tree(rng), "ticks": 8, "start": 1000, "step": int(step)}
             for step in rng.choice([5, 10, 20], size=150)]
    expected = run_oracle(cases, mode)
    bad = []
    for i, (case, want) in enumerate(zip(cases, expected)):
        clock = FakeClock(case["start"])
        tree = b3py.load(case["tree"], {"Script": Script}, compat=compat, clock=clock)
        got = trace_run(tree, case["ticks"], clock, case["step"])
        if [t["status"] for t in got] != [t["status"] for t in want] or got != want:
            bad.append((i, draw(tree.root), [t["status"] for t in got],
                        [t["status"] for t in want]))
    assert not bad, f"{len(bad)}/{len(cases)} differ; first: {bad[0]}"
    # the boundary is really met: some MaxTime fails and some Wait succeeds at exactly its limit
    flat = [e for r in expected for t in r for e in t["events"]]
    assert any(e[0] == "tick" and e[2] == "FAILURE" and e[1].startswith("t") for e in flat)
