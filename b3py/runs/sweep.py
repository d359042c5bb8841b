"""Sweeps: a hyper-parameter search over learning-node properties, resumable, on a cluster if need be.

Optuna proposes points (property values by node title), b3py scores each point by running its
trials, Optuna's storage (an SQLite file in the output folder by default) keeps the study. Three
rules make a sweep's result independent of where and in which order its trials ran:

- A point's trials use the sweep's training seeds and trial indices (``SeedSequence(seed,
  spawn_key=(0, i))``, as in ``b3py trials``): every point meets the same worlds (common random
  numbers), so points differ by their parameters, not their luck.
- Points are asked in fixed batches (``batch``), each point with a sampler seeded from the sweep
  seed and the point's number, and a batch is asked only when the one before it has finished. So
  what the sampler knows when it proposes point n is the same with 1 process, 8 or a cluster.
- Pruning decisions compare a point with the points of earlier batches only.

A sweep killed at any moment (SIGKILL included) and run again continues: finished points are in the
storage and are not run again; the points of the interrupted batch were asked already (their
parameters are stored) and are finished with the same parameters. The result equals an
uninterrupted run's.
"""

from __future__ import annotations

import copy
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from b3py.base.errors import ConfigError
from b3py.runs import scenarios
from b3py.runs.pool import SWEEP_EXTRA, Pool
from b3py.runs.sweep_file import (  # noqa: F401  (the sweep file; their old place)
    MAX_GRID_POINTS,
    RULES,
    Dimension,
    Spec,
    _dimensions,
    _seeds,
    check_file,
    read_spec,
    rule_grid,
    rule_objective,
    rule_out,
    rule_prune,
    rule_seeds,
    rule_space_nodes,
    rule_space_values,
)

STUDY = "b3py-sweep"
DB = "study.db"
FORMAT = "b3py-sweep"


# ---- scoring ------------------------------------------------------------------------------------
def objective_value(accuracies: list[dict], objective: str, behaviours: tuple[str, ...]) -> float:
    """The report's table reduced to one number: the mean over behaviours of each behaviour's
    mean accuracy over the trials (or one behaviour's); NaN when no trial scored any."""
    wanted = behaviours if objective == "mean" else (objective,)
    means = []
    for b in wanted:
        vals = [a[b] for a in accuracies if a.get(b) is not None]
        if vals:
            means.append(sum(vals) / len(vals))
    return float(sum(means) / len(means)) if means else math.nan


def _trial_job(args: tuple) -> dict:
    """One trial of a point: only what scoring needs travels back."""
    if args[1].startswith("gym:"):  # episodes of a Gymnasium environment, scored exactly
        return _gym_trial(args[0], args[1], args[2], args[3], args[4], args[8])
    from b3py.runs.trials import run_trial
    r = run_trial(*args)
    return {"accuracy": r["accuracy"], "exhausted_ticks": r["exhausted_ticks"]}


def _gym_trial(data: Any, scenario: str, index: int, seed: int, episodes: int,
               file: str) -> dict:
    """One trial of a gym point: ``episodes`` episodes, scored once, exactly, at the end; its
    one "behaviour" is the greedy tree's return (``GymScenario.behaviours``)."""
    from b3py.runs.gym.training import GymSettings, run_trial
    s = GymSettings(env=scenario[4:], tree=file, episodes=episodes, trials=index + 1,
                    seed=seed, eval_every=episodes)
    r = run_trial(s, index, data)["tree"]
    return {"accuracy": {"return": r["final"]}, "exhausted_ticks": 0}


def overrides_of(params: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Optuna's flat ``node/key`` parameters as experiment overrides ``{node: {key: v}}``."""
    out: dict[str, dict[str, Any]] = {}
    for name, v in params.items():
        node, _, key = name.rpartition("/")
        out.setdefault(node, {})[key] = v
    return out


class _Earlier:
    """The study as a pruner sees it: the points of earlier batches only (deterministic)."""

    def __init__(self, study: Any, before: int):
        self._study, self._before = study, before
        self.direction = study.direction
        self.directions = study.directions

    def get_trials(self, deepcopy: bool = True, states: Any = None) -> list:
        return [t for t in self._study.get_trials(deepcopy=deepcopy, states=states)
                if t.number < self._before]


def _import_optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise ConfigError(f"b3py sweep needs Optuna and Dask: {SWEEP_EXTRA}") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    import warnings
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


class _Shielded:
    """A study's storage whose calls Ctrl-C does not cut: a KeyboardInterrupt raised inside an
    SQLAlchemy commit can leave the connection in an open write transaction, and the next write
    (the lease's release) then waits on this very process's lock until SQLite times out. Ctrl-C
    during a call is held and raised when the call has returned."""

    def __init__(self, storage: Any):
        self._inner = storage

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._inner, name)
        if not callable(value) or name.startswith("__"):
            return value

        def shielded(*args: Any, **kwargs: Any) -> Any:
            import signal
            import threading
            if threading.current_thread() is not threading.main_thread():
                return value(*args, **kwargs)
            hit: list[object] = []
            old = signal.signal(signal.SIGINT, lambda *a: hit.append(a))
            try:
                return value(*args, **kwargs)
            finally:
                signal.signal(signal.SIGINT, old)
                if hit and callable(old):  # (the default handler raises KeyboardInterrupt)
                    old(signal.SIGINT, None)
        return shielded


class Sweep:
    """A sweep's study and its runs: ``search``, then ``holdout``, then ``result``."""

    def __init__(self, spec: Spec, data: Any, storage: str, lease: bool = True):
        optuna = self.optuna = _import_optuna()
        self.spec, self.storage_url = spec, storage
        self.scn = scenarios.make(spec.scenario)
        from b3py.runs.trials import _registry, apply_overrides, tree_digest
        self._apply = apply_overrides
        self.reg = _registry(self.scn, spec.nodes)
        self.data = data
        ident = spec.identity()
        ident["tree_digest"] = tree_digest(data)
        try:
            storage_obj = optuna.storages.RDBStorage(storage, engine_kwargs=_engine_kwargs(storage))
            self.study = optuna.create_study(storage=storage_obj, study_name=STUDY,
                                             direction="maximize", load_if_exists=True)
        except Exception as e:  # an unreachable database, a bad URL, a file that is not SQLite
            raise ConfigError(f"--storage {_shown(storage)}: cannot open the study "
                              f"({type(e).__name__}: {str(e).splitlines()[0][:200]})") from None
        self.study._storage = _Shielded(self.study._storage)
        old = self.study.user_attrs.get("identity")
        if old is None:
            self.study.set_user_attr("identity", ident)
            self.study.set_user_attr("format", FORMAT)
        elif old != ident:  # (the budget may change: more points continue the same study)
            changed = sorted(k for k in set(old) | set(ident) if old.get(k) != ident.get(k))
            raise ConfigError(f"--storage {_shown(storage)}: this study was started by another "
                              f"sweep (differs in: {', '.join(changed)}); use another --out, or "
                              "remove the study to start again")
        self._me: dict | None = None
        if lease:  # a reader (--report) takes none
            self._lease()
        self.study.set_user_attr("tree", spec.tree)
        self.study.set_user_attr("budget", {"points": spec.points, "minutes": spec.minutes})
        self.dists = {d.name: d.distribution() for d in spec.space}
        self.interrupted = False

    # -- one coordinator per study -------------------------------------------------------------
    LEASE_SECONDS = 120

    def _lease(self) -> None:
        """Take the study's lease: two sweeps asking and telling one study would run the same
        points twice. A lease is free when its process is gone (same machine) or silent for
        LEASE_SECONDS (another machine); scale-out is the cluster's job, not a second sweep's."""
        import socket

        from b3py.base.atomic import pid_alive
        held = self.study.user_attrs.get("lease")
        me = {"host": socket.gethostname(), "pid": os.getpid()}
        if held and (held.get("host"), held.get("pid")) != (me["host"], me["pid"]):
            if held.get("host") == me["host"]:
                busy = pid_alive(int(held.get("pid", 0)))
            else:
                busy = time.time() - float(held.get("beat", 0)) < self.LEASE_SECONDS
            if busy:
                raise ConfigError(f"--storage {_shown(self.storage_url)}: another b3py sweep "
                                  f"(process {held.get('pid')} on {held.get('host')}) is running "
                                  "this study; wait for it, or give it more workers with "
                                  "--cluster instead of a second sweep")
        self._me = me
        self._beat(force=True)

    def _beat(self, force: bool = False) -> None:
        if self._me is None:
            return
        now = time.time()
        if force or now - getattr(self, "_last_beat", 0) > 10:
            self._last_beat = now
            self.study.set_user_attr("lease", {**self._me, "beat": now})

    def release(self) -> str | None:
        """Give the lease back (the sweep stopped: finished, interrupted or refused). A storage
        that fails now is said, not raised: the lease is free anyway once this process is gone
        (same machine) or silent for LEASE_SECONDS, and the results are already stored."""
        try:
            lease = self.study.user_attrs.get("lease")
            if self._me and lease and (lease.get("host"), lease.get("pid")) == (
                    self._me["host"], self._me["pid"]):
                self.study.set_user_attr("lease", None)
        except Exception as e:
            return (f"--storage {_shown(self.storage_url)}: could not give the study's lease back "
                    f"({type(e).__name__}: {str(e).splitlines()[0][:200]}); it is free once this "
                    "process has ended")
        return None

    # -- asking --------------------------------------------------------------------------------
    def _sampler(self, number: int) -> Any:
        s = self.spec
        seed = int(np.random.SeedSequence(s.seed, spawn_key=(7, number)).generate_state(1)[0])
        samplers = self.optuna.samplers
        if s.sampler == "grid":
            return _Grid({d.name: d.grid() for d in s.space}, seed=s.seed)
        if s.sampler == "random":
            return samplers.RandomSampler(seed=seed)
        return samplers.TPESampler(seed=seed, n_startup_trials=s.startup_points)

    def _ask_batch(self, first: int, count: int) -> None:
        """Ask points first..first+count-1 that are not asked yet (a batch cut by a kill)."""
        have = len(self.study.get_trials(deepcopy=False))
        for number in range(max(first, have), first + count):
            self.study.sampler = self._sampler(number)
            t = self.study.ask(self.dists)
            assert t.number == number, (t.number, number)
            t.set_user_attr("asked", True)  # the ask finished: every parameter is stored

    def _repair_asks(self) -> None:
        """An ask is several writes: one killed half-way leaves a point with some parameters
        missing. Ask again, in a scratch study holding exactly what the sampler knew then (the
        points before it), with the point's own seeded sampler, and store what is missing: the
        parameters the interrupted ask was drawing."""
        optuna = self.optuna
        TrialState = optuna.trial.TrialState
        trials = self.study.get_trials(deepcopy=False)
        for t in trials:
            if t.state != TrialState.RUNNING or t.user_attrs.get("asked"):
                continue
            scratch = optuna.create_study(direction="maximize", sampler=self._sampler(t.number))
            scratch.add_trials([copy.deepcopy(p) for p in trials if p.number < t.number])
            again = scratch.ask(self.dists)
            for name, dist in self.dists.items():
                if name not in t.params:
                    self.study._storage.set_trial_param(
                        t._trial_id, name, dist.to_internal_repr(again.params[name]), dist)
            self.study._storage.set_trial_user_attr(t._trial_id, "asked", True)

    # -- running -------------------------------------------------------------------------------
    def _runs(self, params: dict, lo: int, hi: int, seeds: list[int] | None = None,
              trials: int | None = None) -> list[tuple]:
        s = self.spec
        data = self._apply(self.data, overrides_of(params), s.file, self.reg) if params else \
            self.data
        seeds = seeds if seeds is not None else s.train_seeds
        per = trials or s.trials_per_point
        out = []
        for r in range(lo, hi):
            seed, index = seeds[r // per], r % per
            out.append((data, s.scenario, index, seed, s.iterations, "learning", s.tree_name,
                        False, s.tree, s.nodes, s.declared, None, None))
        return out

    def search(self, pool: Pool, progress: Callable[[dict], None] | None = None) -> None:
        """Ask and score points, batch by batch, until the budget is spent."""
        s = self.spec
        start = time.monotonic()
        stages = s.stages()
        TrialState = self.optuna.trial.TrialState
        ran = 0  # batches run by this invocation: a time budget lets at least one run
        self._repair_asks()
        try:
            while True:
                trials = self.study.get_trials(deepcopy=False)
                open_ = [t for t in trials if t.state == TrialState.RUNNING]
                if open_:  # a batch a kill or Ctrl-C cut short: finish it first
                    first = min(t.number for t in open_) // s.batch * s.batch
                    count = max(min(s.batch, s.points - first),
                                max(t.number for t in open_) - first + 1)
                else:
                    first = len(trials)
                    if first >= s.points:
                        return
                    if s.minutes is not None and ran and \
                            time.monotonic() - start > s.minutes * 60:
                        return
                    count = min(s.batch, s.points - first)
                self._ask_batch(first, count)
                batch = [t for t in self.study.get_trials(deepcopy=False)
                         if first <= t.number < first + count and t.state == TrialState.RUNNING]
                self._run_batch(pool, batch, first, stages, progress)
                ran += 1
        except KeyboardInterrupt:
            self.interrupted = True

    def _run_batch(self, pool: Pool, batch: list, first: int, stages: list[tuple[int, int]],
                   progress: Callable[[dict], None] | None) -> None:
        attrs = {t.number: dict(t.user_attrs) for t in batch}  # stored stages, kept up to date
        for k, (lo, hi) in enumerate(stages):
            last = k == len(stages) - 1
            # a stage stored before a kill is not run again, only finished (its value recorded)
            stored = [t for t in batch if f"stage{k}" in attrs[t.number]]
            for t in stored:
                self._stage_done(t, k, hi, attrs[t.number], last, progress)
            need = [t for t in batch if f"stage{k}" not in attrs[t.number]]
            work, owner = [], []
            for t in need:
                runs = self._runs(t.params, lo, hi)
                work += runs
                owner += [t.number] * len(runs)
            left = {t.number: hi - lo for t in need}
            got: dict[int, dict[int, dict]] = {t.number: {} for t in need}
            by_number = {t.number: t for t in batch}
            for i, r in pool.run(_trial_job, work):
                n = owner[i]
                got[n][i] = r
                left[n] -= 1
                if left[n]:
                    continue
                rows = [got[n][j] for j in sorted(got[n])]
                t = by_number[n]
                self.study._storage.set_trial_user_attr(t._trial_id, f"stage{k}", rows)
                attrs[n][f"stage{k}"] = rows
                self._stage_done(t, k, hi, attrs[n], last, progress)
            if last:
                return
            batch = self._prune(batch, k, first, hi, progress)

    def _stage_done(self, t: Any, k: int, step: int, attrs: dict, last: bool,
                    progress: Callable[[dict], None] | None) -> None:
        """A point's stage k is stored: record its objective so far, or finish the point."""
        acc = [a["accuracy"] for st in range(k + 1) for a in attrs[f"stage{st}"]]
        value = objective_value(acc, self.spec.objective, self.scn.behaviours)
        if last:
            self._finish(t, value, progress)
        elif not math.isnan(value):
            self.study._storage.set_trial_intermediate_value(t._trial_id, step, value)

    def _finish(self, t: Any, value: float, progress: Callable[[dict], None] | None) -> None:
        TrialState = self.optuna.trial.TrialState
        self._beat()
        if math.isnan(value):
            self.study.tell(t.number, state=TrialState.FAIL)
        else:
            self.study.tell(t.number, value)
        if progress:
            progress({"number": t.number, "value": value, "pruned": False})

    def _prune(self, batch: list, k: int, first: int, step: int,
               progress: Callable[[dict], None] | None) -> list:
        """After stage k: stop the points below the median of earlier batches' points."""
        s = self.spec
        pruner = self.optuna.pruners.MedianPruner(n_startup_trials=s.prune_startup,
                                                  n_warmup_steps=0)
        view = _Earlier(self.study, first)
        TrialState = self.optuna.trial.TrialState
        keep = []
        for t in batch:
            frozen = self.study._storage.get_trial(t._trial_id)
            if frozen.state != TrialState.RUNNING:
                continue
            if step in frozen.intermediate_values and pruner.prune(view, frozen):
                self.study.tell(t.number, state=TrialState.PRUNED)
                if progress:
                    progress({"number": t.number, "value": frozen.intermediate_values[step],
                              "pruned": True})
            else:
                keep.append(t)
        return keep

    # -- held-out evaluation ---------------------------------------------------------------
    def best(self) -> Any | None:
        done = self.study.get_trials(deepcopy=False,
                                     states=(self.optuna.trial.TrialState.COMPLETE,))
        if not done:
            return None
        return max(done, key=lambda t: (t.value, -t.number))

    def holdout(self, pool: Pool) -> dict | None:
        """The best point and the tree's own settings on the held-out seeds (stored in the study,
        so a report re-read or a resumed sweep does not run them again)."""
        best = self.best()
        if best is None:
            return None
        key = f"holdout-{best.number}"
        if key in self.study.user_attrs:
            return self.study.user_attrs[key]
        s = self.spec
        n = s.holdout_trials * len(s.holdout_seeds)
        arms = {"best": best.params, "tree": {}}
        work, owner = [], []
        for arm, params in arms.items():
            runs = self._runs(params, 0, n, seeds=s.holdout_seeds, trials=s.holdout_trials)
            work += runs
            owner += [arm] * len(runs)
        rows: dict[int, dict] = {}
        try:
            for i, r in pool.run(_trial_job, work):
                rows[i] = r
        except KeyboardInterrupt:
            self.interrupted = True
            return None
        out: dict[str, Any] = {"point": best.number, "seeds": s.holdout_seeds,
                               "trials_per_seed": s.holdout_trials}
        for arm in arms:
            idx = [i for i in range(len(work)) if owner[i] == arm]
            per_seed = []
            for j in range(len(s.holdout_seeds)):
                part = idx[j * s.holdout_trials:(j + 1) * s.holdout_trials]
                per_seed.append(objective_value([rows[i]["accuracy"] for i in part],
                                                s.objective, self.scn.behaviours))
            vals = [v for v in per_seed if not math.isnan(v)]
            out[arm] = {"per_seed": per_seed,
                        "mean": float(np.mean(vals)) if vals else None,
                        "std": float(np.std(vals, ddof=1)) if len(vals) > 1 else None,
                        "min": min(vals) if vals else None, "max": max(vals) if vals else None}
        out["tree"]["settings"] = {d.name: _tree_value(self.data, d, self.reg)
                                   for d in s.space}
        self.study.set_user_attr(key, out)
        return out

    # -- the result ------------------------------------------------------------------------
    def result(self, holdout: dict | None) -> dict:
        s = self.spec
        TrialState = self.optuna.trial.TrialState
        points = []
        for t in self.study.get_trials(deepcopy=False):
            state = {TrialState.COMPLETE: "complete", TrialState.PRUNED: "pruned",
                     TrialState.FAIL: "failed"}.get(t.state, "unfinished")
            runs = sum(len(v) for k, v in t.user_attrs.items() if k.startswith("stage"))
            value = t.value if t.state == TrialState.COMPLETE else (
                t.intermediate_values[max(t.intermediate_values)] if t.intermediate_values
                else None)
            points.append({"number": t.number, "state": state, "value": value,
                           "params": {d.name: t.params.get(d.name) for d in s.space},
                           "trials": runs, "batch": t.number // s.batch})
        best = self.best()
        done = sum(p["state"] in ("complete", "pruned", "failed") for p in points)
        ident = self.study.user_attrs["identity"]
        return {
            "format": FORMAT, "version": 1,
            "sweep": {**ident, "tree": s.tree, "points": s.points, "minutes": s.minutes},
            "points_done": done,
            "complete": done >= s.points and not self.interrupted,
            "best": None if best is None else {"number": best.number, "value": best.value,
                                               "params": dict(best.params),
                                               "overrides": overrides_of(best.params)},
            "holdout": holdout,
            "importance": self.importance(),
            "points": points,
        }

    def importance(self) -> dict[str, float] | None:
        """Which parameters mattered: Optuna's PED-ANOVA on the finished points (None when too
        few points or a single parameter)."""
        TrialState = self.optuna.trial.TrialState
        done = self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        if len(self.spec.space) < 2 or len(done) < 4:
            return None
        import warnings
        try:
            from optuna.importance import PedAnovaImportanceEvaluator, get_param_importances
            with warnings.catch_warnings():  # "quantiles select the same trials": equal shares
                warnings.simplefilter("ignore")
                imp = get_param_importances(self.study, evaluator=PedAnovaImportanceEvaluator())
        except Exception:  # too few distinct values, a degenerate space: say nothing
            return None
        return {k: round(float(v), 6) for k, v in sorted(imp.items())}


def _grid_class() -> Any:
    from optuna.samplers import GridSampler

    class Grid(GridSampler):
        """Optuna's grid sampler, minus its ``study.stop()`` when the grid is used up: the
        sweep's budget (capped at the grid's size) ends the search, outside ``optimize``."""

        def after_trial(self, study: Any, trial: Any, state: Any, values: Any) -> None:
            return None

    return Grid


def _Grid(*args: Any, **kw: Any) -> Any:  # noqa: N802 (a class, built when Optuna is there)
    return _grid_class()(*args, **kw)


def _tree_value(data: Any, d: Dimension, reg: Any) -> Any:
    """The value the tree itself gives a searched property (its default when it gives none)."""
    from b3py.runs.trials import _trees
    for t in _trees(data):
        for nid, n in (t.get("nodes") or {}).items():
            if isinstance(n, dict) and d.node in (nid, n.get("title")):
                props = n.get("properties") or {}
                if d.key in props:
                    return props[d.key]
                cls = reg.get(n.get("name")) if isinstance(n.get("name"), str) else None
                prop = next((p for p in getattr(cls, "props", ()) if p.key == d.key), None)
                return None if prop is None else prop.default
    return None


def _engine_kwargs(url: str) -> dict:
    # several processes may share one SQLite study (a second sweep of the same folder is refused
    # by the folder lock, but a reader such as --report may run beside a sweep)
    return {"connect_args": {"timeout": 60}} if url.startswith("sqlite") else {}


def _shown(url: str) -> str:
    """A storage URL without its password."""
    import re
    return re.sub(r"//([^:/@]+):[^@]*@", r"//\1:***@", url)


def sqlite_url(folder: Path) -> str:
    return f"sqlite:///{(folder / DB).resolve()}"


def open_study(storage: str) -> tuple[Spec, Any]:
    """The spec and tree data of the sweep stored at ``storage`` (``--resume`` / ``--report``):
    the tree file is read again and must still mean what it meant."""
    optuna = _import_optuna()
    try:
        summaries = optuna.study.get_all_study_summaries(storage=storage)
    except Exception as e:
        raise ConfigError(f"{_shown(storage)}: cannot open the study ({type(e).__name__}: "
                          f"{str(e).splitlines()[0][:200]})") from None
    attrs = next((s.user_attrs for s in summaries if s.study_name == STUDY), None)
    if not attrs or "identity" not in attrs:
        raise ConfigError(f"{_shown(storage)}: holds no b3py sweep")
    from b3py.classic.loader import LoadError, read_document
    from b3py.runs.trials import tree_digest
    tree = attrs.get("tree", "")
    try:
        data = read_document(tree).data
    except LoadError as e:
        raise ConfigError(f"{_shown(storage)}: the sweep's tree {tree}: "
                          f"{e.problems[0].message}") from None
    if tree_digest(data) != attrs["identity"].get("tree_digest"):
        raise ConfigError(f"{_shown(storage)}: the sweep's tree {tree} has changed since the "
                          "sweep started; its points no longer describe it")
    return Spec.from_identity(attrs["identity"], _shown(storage), tree, attrs.get("budget")), data
