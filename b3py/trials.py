"""Running trials of a scenario on a tree, and the accuracy tables of the paper.

A trial loads the tree afresh (Q-tables start empty), makes a world with its own seeded
generator, and ticks the tree ``iterations`` times. Trial i's randomness comes from
``SeedSequence(seed, spawn_key=(arm, i))`` alone, so results do not depend on ``jobs``.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import scenarios
from .blackboard import Blackboard
from .errors import ConfigError
from .learning import learning_nodes
from .loader import read_document
from .registry import Registry

ARMS = {"learning": 0, "random": 1}


@dataclass
class Settings:
    tree: str
    scenario: str
    trials: int = 30
    iterations: int = 400
    seed: int = 0
    jobs: int = 1
    baseline: str | None = None  # "random" or None
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    tree_name: str | None = None

    def check(self) -> None:
        for key in ("trials", "iterations"):
            if getattr(self, key) < 1:
                raise ConfigError(f"{key} must be ≥ 1, got {getattr(self, key)}")
        if self.jobs < 1:
            raise ConfigError(f"jobs must be ≥ 1, got {self.jobs}")
        if self.baseline not in (None, "random"):
            raise ConfigError(f"baseline must be 'random' or absent, got {self.baseline!r}")


def apply_overrides(data: Any, overrides: dict[str, dict[str, Any]], file: str) -> Any:
    """Set learning-node properties by node id or title; unknown names are errors."""
    if not overrides:
        return data
    data = copy.deepcopy(data)
    proj = data.get("data", data)
    trees = proj["trees"] if "trees" in proj else [proj]
    hit = set()
    for t in trees:
        for nid, n in (t.get("nodes") or {}).items():
            for key in (nid, n.get("title")):
                if key in overrides:
                    n.setdefault("properties", {}).update(overrides[key])
                    hit.add(key)
    missing = [k for k in overrides if k not in hit]
    if missing:
        titles = sorted({n.get("title") for t in trees for n in (t.get("nodes") or {}).values()
                         if n.get("name", "").startswith("Learning")})
        raise ConfigError(f"{file}: overrides name no node: {', '.join(map(repr, missing))}; "
                          f"learning nodes: {', '.join(map(repr, titles))}")
    return data


def _registry(scn: scenarios.Scenario) -> Registry:
    return Registry(scn.nodes())


def run_trial(data: Any, scenario: str, index: int, seed: int, iterations: int, arm: str,
              tree_name: str | None = None, keep_tree: bool = False) -> dict:
    """One trial; returns plain data (picklable for worker processes)."""
    from .loader import load
    scn = scenarios.make(scenario)
    ss = np.random.SeedSequence(seed, spawn_key=(ARMS[arm], index))
    world_ss, tree_ss = ss.spawn(2)
    tree = load(data, _registry(scn), tree=tree_name, seed=tree_ss, qtables=False)  # fresh
    world = scn.reset(np.random.default_rng(world_ss))
    nodes = learning_nodes(tree)
    titles = [n.title for n in nodes]
    # per node and tick: scored decisions and how many were right (a tick may hold several)
    made = {t: [0] * iterations for t in titles}
    right = {t: [0] * iterations for t in titles}
    tick_no = [0]

    def listener(node: Any, info: dict) -> None:
        ok = scn.score(world, node, info)
        if ok is not None:
            made[node.title][tick_no[0]] += 1
            right[node.title][tick_no[0]] += bool(ok)

    for n in nodes:
        n.listeners.append(listener)
        if arm == "random":
            n.random_policy = True
    expected_count = {b: 0 for b in scn.behaviours}
    correct = {b: 0 for b in scn.behaviours}
    bb = Blackboard()
    for i in range(iterations):
        tick_no[0] = i
        world.begin_tick()
        tree.tick(world, bb)
        e = world.expected
        expected_count[e] += 1
        if world.first == e:
            correct[e] += 1
    tree.close(world, bb)
    curves = {t: [r / m if m else math.nan for r, m in zip(right[t], made[t])] for t in titles}
    acc = {b: (correct[b] / expected_count[b] if expected_count[b] else None)
           for b in scn.behaviours}
    out = {"trial": index, "arm": arm, "accuracy": acc, "counts": expected_count,
           "curves": curves, "policy_ok": scn.policy_ok(tree, world),
           "policies": _policies(tree)}
    if keep_tree:
        from .qtable import to_document
        out["qtable"] = to_document(tree)
    return out


def _policies(tree: Any) -> dict[str, list[dict]]:
    out = {}
    for n in learning_nodes(tree):
        rows = []
        for s, q in sorted(n.q.items(), key=lambda kv: repr(kv[0])):
            best = max(q)
            rows.append({"state": list(s), "greedy": n.choices[q.index(best)], "q": list(q)})
        out[n.title] = rows
    return out


def _job(args: tuple) -> dict:
    return run_trial(*args)


def _worker_init() -> None:
    """Workers ignore Ctrl-C: the parent stops the pool and keeps what finished."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run(settings: Settings, progress: Callable[[int], None] | None = None) -> dict:
    """Run every trial (and the baseline); returns the experiment's results.

    KeyboardInterrupt stops the run; the finished trials are kept and ``interrupted`` is set.
    """
    settings.check()
    scenarios.make(settings.scenario)  # fail early on an unknown name
    doc = read_document(settings.tree)
    data = apply_overrides(doc.data, settings.overrides, doc.file)
    from .loader import load
    load(data, _registry(scenarios.make(settings.scenario)), tree=settings.tree_name)  # errors now
    arms = ["learning"] + (["random"] if settings.baseline else [])
    jobs = [(data, settings.scenario, i, settings.seed, settings.iterations, arm,
             settings.tree_name, arm == "learning") for arm in arms for i in range(settings.trials)]
    results: list[dict] = []
    interrupted = False
    t0 = _cpu()
    w0 = time.perf_counter()
    try:
        if settings.jobs == 1:
            for j in jobs:
                results.append(_job(j))
                if progress:
                    progress(1)
        else:
            import multiprocessing as mp
            with mp.get_context().Pool(settings.jobs, initializer=_worker_init) as pool:
                for r in pool.imap(_job, jobs):
                    results.append(r)
                    if progress:
                        progress(1)
    except KeyboardInterrupt:
        interrupted = True
    return {"settings": settings, "results": results, "interrupted": interrupted,
            "cpu_seconds": _cpu() - t0, "wall_seconds": time.perf_counter() - w0}


def _cpu() -> float:
    """CPU seconds of this process and of its finished worker processes."""
    import os
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def mean_table(results: list[dict], arm: str, behaviours: tuple[str, ...]) -> dict[str, float]:
    rows = [r for r in results if r["arm"] == arm]
    out = {}
    for b in behaviours:
        vals = [r["accuracy"][b] for r in rows if r["accuracy"][b] is not None]
        out[b] = float(np.mean(vals)) if vals else math.nan
    return out


def mean_curves(results: list[dict], arm: str) -> dict[str, list[float]]:
    rows = [r for r in results if r["arm"] == arm]
    if not rows:
        return {}
    out = {}
    for title in rows[0]["curves"]:
        m = np.array([r["curves"][title] for r in rows], dtype=float)
        with np.errstate(all="ignore"):
            cnt = (~np.isnan(m)).sum(axis=0)
            tot = np.nansum(m, axis=0)
            out[title] = [float(t / c) if c else math.nan for t, c in zip(tot, cnt)]
    return out


def moving_mean(values: list[float], window: int = 20) -> list[float]:
    out = []
    for i in range(len(values)):
        w = [v for v in values[max(0, i - window + 1): i + 1] if not math.isnan(v)]
        out.append(float(np.mean(w)) if w else math.nan)
    return out
