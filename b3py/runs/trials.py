"""Running trials of a scenario on a tree, and the accuracy tables of the paper.

A trial loads the tree afresh (Q-tables start empty), makes a world with its own seeded
generator, and ticks the tree ``iterations`` times. Trial i's randomness comes from
``SeedSequence(seed, spawn_key=(arm, i))`` alone, so results do not depend on ``jobs``.
"""

from __future__ import annotations

import copy
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from b3py.base.errors import B3Error, ConfigError, Problem, TreeError
from b3py.classic.loader import read_document
from b3py.classic.registry import Registry
from b3py.core.blackboard import Blackboard
from b3py.learning.nodes import labels, learning_nodes
from b3py.runs import scenarios
from b3py.runs.trial_parts import ARMS, _measures, _policies, _registry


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
    experiment: str | None = None  # the experiment file the settings came from (for messages)
    nodes: tuple[str, ...] = ()  # module:attr specs of extra node classes (--nodes)
    declared: bool = False  # stand-ins for declared custom nodes without classes
    tick_budget: int | None = None  # node executions per tick (default: the tree's)
    max_nodes: int | None = None  # most nodes with subtrees expanded (default: the loader's)
    cluster: str | None = None  # a Dask scheduler's address: run the trials there (b3py[sweep])
    batch: bool = False  # all trials of an arm as one batch (the scenario's vectorised world)

    def check(self) -> None:
        for key in ("trials", "iterations"):
            if getattr(self, key) < 1:
                raise ConfigError(f"{key} must be ≥ 1, got {getattr(self, key)}")
        if self.jobs < 1:
            raise ConfigError(f"jobs must be ≥ 1, got {self.jobs}")
        if self.baseline not in (None, "random"):
            raise ConfigError(f"baseline must be 'random' or absent, got {self.baseline!r}")
        if self.batch:
            from b3py.runs.batch_trials import refusal
            why = refusal(self)
            if why:
                raise ConfigError(f"--batch: {why}")


def _trees(data: Any) -> list[dict]:
    proj = data.get("data", data) if isinstance(data, dict) else {}
    trees = proj.get("trees") if isinstance(proj, dict) and "trees" in proj else [proj]
    return [t for t in trees if isinstance(t, dict)]


def override_problems(data: Any, overrides: Any, registry: Registry, file: str) -> list[Problem]:
    """Every problem of an experiment's ``overrides`` against the tree: node titles or ids that
    name no node, and properties the node's class does not have ("did you mean")."""
    import difflib

    from b3py.base.errors import pointer
    probs: list[Problem] = []
    if not isinstance(overrides, dict):
        return probs
    nodes = [(nid, n) for t in _trees(data) for nid, n in (t.get("nodes") or {}).items()
             if isinstance(n, dict)]
    for key, props in overrides.items():
        hits = [n for nid, n in nodes if key in (nid, n.get("title"))]
        where = pointer("overrides", key)
        if not hits:
            titles = sorted({str(n.get("title")) for _, n in nodes
                             if str(n.get("name", "")).startswith("Learning") and n.get("title")})
            close = difflib.get_close_matches(str(key), [str(n.get("title")) for _, n in nodes
                                                          if n.get("title")], n=2, cutoff=0.6)
            msg = f"no node has the title or id {key!r}"
            msg += f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
            msg += f" (learning nodes: {', '.join(map(repr, titles))})" if titles else ""
            probs.append(Problem(file, where, msg))
            continue
        if not isinstance(props, dict):
            continue
        for n in hits:
            cls = registry.get(n.get("name")) if isinstance(n.get("name"), str) else None
            if cls is None:
                continue
            known = [p.key for p in cls.props]
            for k in props:
                if k not in known:
                    close = difflib.get_close_matches(str(k), known, n=2, cutoff=0.6)
                    probs.append(Problem(file, pointer("overrides", key, k),
                                         f"{cls.name} {key!r} has no property {k!r}" +
                                         (f"; did you mean {' or '.join(map(repr, close))}?"
                                          if close else f" (its properties: {', '.join(known)})")))
    return list(dict.fromkeys(probs))


def apply_overrides(data: Any, overrides: dict[str, dict[str, Any]], file: str,
                    registry: Registry | None = None) -> Any:
    """Set node properties by node id or title; unknown nodes, or properties the node's class
    (in ``registry``; b3py's built-ins without one) does not have, are errors."""
    if not overrides:
        return data
    probs = override_problems(data, overrides, registry or Registry(), file)
    if probs:
        raise ConfigError("\n".join(str(p) for p in probs))
    data = copy.deepcopy(data)
    for t in _trees(data):
        for nid, n in (t.get("nodes") or {}).items():
            for key in (nid, n.get("title")):
                if key in overrides:
                    n.setdefault("properties", {}).update(overrides[key])
    return data


def tree_digest(data: Any) -> str:
    """A hash of what a tree file means: every node's name, properties and connections."""
    import hashlib
    parts = []
    for t in _trees(data):
        nodes = t.get("nodes") or {}
        parts.append([t.get("root"), sorted(
            [k, n.get("name"), n.get("properties") or {}, n.get("children") or [], n.get("child")]
            for k, n in nodes.items() if isinstance(n, dict))])
    blob = json.dumps(parts, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(blob.encode()).hexdigest()


def paper_differences(settings: Settings, data: Any, scn: scenarios.Scenario) -> list[str]:
    """Why this experiment is not the paper's (empty: it is, and the paper's row applies)."""
    if not scn.paper_table:
        return ["the scenario has no published results"]
    why = []
    shipped = scn.tree_path()
    if shipped is None:
        why.append("the scenario ships no tree")
    else:
        ref = read_document(str(shipped)).data
        if tree_digest(data) != tree_digest(ref):
            why.append(f"the tree is not the scenario's shipped {shipped.name}" +
                       (" (overrides change it)" if settings.overrides else ""))
    if settings.trials != 30:
        why.append(f"{settings.trials} trials, not the paper's 30")
    if settings.iterations != 400:
        why.append(f"{settings.iterations} iterations, not the paper's 400")
    return why


def run_trial(data: Any, scenario: str, index: int, seed: int, iterations: int, arm: str,
              tree_name: str | None = None, keep_tree: bool = False, file: str = "<tree>",
              nodes: tuple[str, ...] = (), declared: bool = False,
              tick_budget: int | None = None, max_nodes: int | None = None,
              trace: str | None = None, ticker: Callable | None = None) -> dict:
    """One trial; returns plain data (picklable for worker processes). ``trace``: also write
    the trial's trace there (the same trial: tracing changes no decision). ``ticker(tree,
    blackboard)``: the session that ticks the tree (a debugger's: ``b3py trials --debug``)."""
    from b3py.classic.loader import load
    scn = scenarios.make(scenario)
    ss = np.random.SeedSequence(seed, spawn_key=(ARMS[arm], index))
    world_ss, tree_ss = ss.spawn(2)
    limit = {} if max_nodes is None else {"max_nodes": max_nodes}
    tree = load(data, _registry(scn, nodes), tree=tree_name, seed=tree_ss, qtables=False,
                file=file, declared=declared, warn=False, _checked=True, **limit)  # fresh
    if tick_budget is not None:
        tree.tick_budget = tick_budget
    exhausted, why = 0, None
    world = scn.reset(np.random.default_rng(world_ss))
    nodes = learning_nodes(tree)
    titles = labels(nodes)  # keyed by node, labelled by title (unique)
    label_of = {id(n): t for n, t in zip(nodes, titles)}
    # per node and tick: scored decisions and how many were right (a tick may hold several)
    made = {t: [0] * iterations for t in titles}
    right = {t: [0] * iterations for t in titles}
    tick_no: list = [0, 0, None]  # iteration, exhausted ticks, why

    def listener(node: Any, info: dict) -> None:
        ok = scn.score(world, node, info)
        if ok is not None:
            t = label_of[id(node)]
            made[t][tick_no[0]] += 1
            right[t][tick_no[0]] += bool(ok)

    for n in nodes:
        n.listeners.append(listener)
        if arm == "random":
            n.random_policy = True
    expected_count = {b: 0 for b in scn.behaviours}
    correct = {b: 0 for b in scn.behaviours}
    bb = Blackboard()
    writer = fh = tracer = None
    if trace is not None:
        from b3py.traces.trace import Tracer, TraceWriter
        tracer = Tracer()
        tree.trace(tracer)
        fh = open(trace, "w", encoding="utf-8")  # noqa: SIM115
        writer = TraceWriter(fh, tree, bb, file)
    tick = ticker(tree, bb).tick if ticker is not None else None
    try:
        _iterate(tree, world, bb, iterations, tick_no, index, arm, scenario, expected_count,
                 correct, writer, tracer, tick)
    finally:
        if fh is not None:
            fh.close()
    exhausted, why = tick_no[1], tick_no[2]
    tree.close(world, bb)
    if writer is not None:
        with open(trace, "a", encoding="utf-8") as fh:  # the episode's end: interrupted choices
            writer.fh = fh
            writer.write(iterations + 1, None, tracer, closed=True)
    curves = {t: [r / m if m else math.nan for r, m in zip(right[t], made[t])] for t in titles}
    acc = {b: (correct[b] / expected_count[b] if expected_count[b] else None)
           for b in scn.behaviours}
    out = {"trial": index, "arm": arm, "accuracy": acc, "counts": expected_count,
           "curves": curves, "policy_ok": scn.policy_ok(tree, world),
           "policies": _policies(tree), "exhausted_ticks": exhausted,
           "exhausted": why, "measures": _measures(scn, world)}
    if keep_tree:
        from b3py.learning.qtable import to_document
        out["qtable"] = to_document(tree)
    return out


def _iterate(tree: Any, world: Any, bb: Blackboard, iterations: int, tick_no: list,
             index: int, arm: str, scenario: str, expected_count: dict, correct: dict,
             writer: Any, tracer: Any, tick: Callable | None = None) -> None:
    exhausted, why = 0, None
    for i in range(iterations):
        tick_no[0] = i
        try:
            world.begin_tick()
            status = tree.tick(world, bb) if tick is None else tick(world)
        except B3Error as e:
            raise TreeError(f"trial {index} ({arm}), iteration {i + 1}: {e}") from None
        except Exception as e:  # node or world code is the user's: report it, no traceback
            from b3py.core.node import where_raised
            raise TreeError(f"trial {index} ({arm}), iteration {i + 1}: the tree or the "
                            f"{scenario} world raised {type(e).__name__}: {e}"
                            f"{where_raised(e)}") from None
        if tree.exhausted is not None:
            exhausted += 1
            why = why or tree.exhausted
        if writer is not None:
            writer.write(i + 1, status, tracer)
        e = getattr(world, "expected", None)
        if e is None or e not in expected_count:  # no expert's behaviour for this tick
            continue
        expected_count[e] += 1
        if world.first == e:
            correct[e] += 1
    tick_no[1:] = [exhausted, why]


def _args(settings: Settings, data: Any, index: int, arm: str) -> tuple:
    """run_trial's arguments for one trial of the experiment (the learning arm keeps its tree)."""
    return (data, settings.scenario, index, settings.seed, settings.iterations, arm,
            settings.tree_name, arm == "learning", settings.tree, settings.nodes,
            settings.declared, settings.tick_budget, settings.max_nodes)


def trace_trial(settings: Settings, index: int, out: Any, data: Any = None) -> Any:
    """Run learning trial ``index`` of the experiment again with its trace written to
    ``out/trace-trial-NNN.jsonl`` (atomically); the trial is the report's, decision for
    decision. ``data``: what ``prepare`` returned, when it already ran. Returns the path."""
    from pathlib import Path

    from b3py.base.atomic import atomic_path
    if data is None:
        data, _ = prepare(settings)
    path = Path(out) / f"trace-trial-{index:03d}.jsonl"
    with atomic_path(path) as tmp:
        run_trial(*_args(settings, data, index, "learning"), trace=str(tmp))
    return path


def _job(args: tuple) -> dict:
    return run_trial(*args)


def run(settings: Settings, progress: Callable[[int], None] | None = None,
        prepared: tuple[Any, list] | None = None, pool: Any = None) -> dict:
    """Run every trial (and the baseline); returns the experiment's results. ``prepared``:
    what ``prepare(settings)`` returned, when the caller already checked the experiment.
    Trials run in ``pool`` if given, else here, in ``settings.jobs`` processes or on
    ``settings.cluster`` (``pool.Pool``).

    KeyboardInterrupt stops the run; the finished trials are kept and ``interrupted`` is set.
    """
    from b3py.runs.pool import Pool
    data, warnings = prepared if prepared is not None else prepare(settings)
    arms = ["learning"] + (["random"] if settings.baseline else [])
    jobs = [_args(settings, data, i, arm) for arm in arms for i in range(settings.trials)]
    done: dict[int, dict] = {}
    interrupted = False
    t0 = _cpu()
    w0 = time.perf_counter()
    try:
        if progress:
            progress(0)  # the run has started (a Ctrl-C from here on keeps what finished)
        import contextlib
        if settings.batch:  # every trial of an arm at once, here (batch_trials)
            from b3py.runs.batch_trials import run_arm
            for arm in arms:
                for r in run_arm(settings, data, arm):
                    done[len(done)] = r
                    if progress:
                        progress(1)
        else:
            with contextlib.nullcontext(pool) if pool else \
                    Pool.open(settings.jobs, settings.cluster) as where:
                for i, r in where.run(_job, jobs):
                    done[i] = r
                    if progress:
                        progress(1)
    except KeyboardInterrupt:
        interrupted = True
    results = [done[i] for i in sorted(done)]
    scn = scenarios.make(settings.scenario)
    return {"settings": settings, "results": results, "interrupted": interrupted,
            "cpu_seconds": _cpu() - t0, "wall_seconds": time.perf_counter() - w0,
            "paper_differences": paper_differences(settings, data, scn), "warnings": warnings}


def prepare(settings: Settings) -> tuple[Any, list]:
    """Check everything before the first trial: settings, scenario, tree, overrides. Returns
    the tree data with overrides applied, and the tree's load warnings."""
    settings.check()
    scn = scenarios.make(settings.scenario)  # fail early on an unknown name
    doc = read_document(settings.tree)
    reg = _registry(scn, settings.nodes)
    data = apply_overrides(doc.data, settings.overrides, settings.experiment or doc.file, reg)
    from b3py.classic.loader import load
    limit = {} if settings.max_nodes is None else {"max_nodes": settings.max_nodes}
    tree = load(data, reg, tree=settings.tree_name, file=doc.file, declared=settings.declared,
                warn=False, qtables=False, **limit)  # errors now, not in trial 1
    _check_performers(tree, scn, str(doc.file or settings.tree), settings.experiment
                      if settings.overrides else None)
    return data, list(tree.warnings)


def _check_performers(tree: Any, scn: Any, file: str, experiment: str | None) -> None:
    """Every ``perform: target.method`` of a LearningAction names a method of the scenario's
    world that takes the action (one argument): a LoadError before the first trial, not a
    TypeError at the iteration the node first acts."""
    import inspect

    from b3py.base.errors import LoadError, Problem
    from b3py.learning.nodes import LearningAction
    world = None
    probs = []
    for n in tree.nodes():
        src = getattr(n, "_perform_src", None)
        if not isinstance(n, LearningAction) or not src or src[0] != "target":
            continue
        if world is None:
            world = scn.reset(seed=0)
        where = (getattr(n, "_source_ptr", "") or "") + "/properties/perform"
        f = world.get(src[1]) if isinstance(world, dict) else getattr(world, src[1], None)
        label = f"{type(n).name} {n.display_title()!r}"
        also = f" (the tree as {experiment}'s overrides change it)" if experiment else ""
        if not callable(f):
            probs.append(Problem(file, where, f"{label}: perform {n.perform!r}: the "
                                 f"{scn.name} world ({type(world).__name__}) has no method "
                                 f"{src[1]!r}{also}"))
            continue
        try:
            inspect.signature(f).bind(n.actions[0])
        except TypeError as e:
            params = ", ".join(str(q) for q in inspect.signature(f).parameters.values())
            probs.append(Problem(file, where, f"{label}: perform {n.perform!r}: "
                                 f"{type(world).__name__}.{src[1]}({params}) cannot take the "
                                 f"action as its one argument ({e}){also}"))
        except ValueError:  # (a builtin without a signature: it is called as it is)
            pass
    if probs:
        raise LoadError(probs)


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


def moving_means(rows: Any, window: int = 20) -> np.ndarray:
    """Per row, the mean of the non-NaN values among the last ``window`` (NaN where none), in
    one vectorised pass (running sums of values and of counts)."""
    m = np.asarray(rows, dtype=float)
    if m.ndim == 1:
        m = m[None, :]
    ok = ~np.isnan(m)
    vals = np.where(ok, m, 0.0)
    zeros = np.zeros((m.shape[0], 1))
    cs = np.concatenate([zeros, np.cumsum(vals, axis=1)], axis=1)
    cn = np.concatenate([zeros, np.cumsum(ok, axis=1)], axis=1)
    hi = np.arange(1, m.shape[1] + 1)
    lo = np.maximum(0, hi - window)
    total = cs[:, hi] - cs[:, lo]
    count = cn[:, hi] - cn[:, lo]
    with np.errstate(all="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def moving_mean(values: list[float], window: int = 20) -> list[float]:
    if not len(values):
        return []
    return [float(x) for x in moving_means(values, window)[0]]
