"""Sweep files: reading one, its dimensions and defaults (``Spec``), and its checks as small
named rules (``RULES``), every problem of a file reported in one pass (``check_file``)."""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from b3py.base.errors import B3Error, ConfigError, Problem, pointer
from b3py.runs import scenarios


# ---- the sweep file ---------------------------------------------------------------------------
@dataclass
class Dimension:
    """One searched property: a range (float or int, log scale, step) or a list of choices."""

    node: str
    key: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    integer: bool = False
    choices: list | None = None

    @property
    def name(self) -> str:
        return f"{self.node}/{self.key}"

    def distribution(self) -> Any:
        from optuna import distributions as d
        if self.choices is not None:
            return d.CategoricalDistribution(self.choices)
        if self.integer:
            return d.IntDistribution(int(self.low), int(self.high), log=self.log,
                                     step=int(self.step or 1))
        return d.FloatDistribution(self.low, self.high, log=self.log, step=self.step)

    def grid_size(self) -> int | None:
        """How many values ``grid()`` takes, counted without listing them."""
        if self.choices is not None:
            return len(self.choices)
        if self.integer:
            return max(0, len(range(int(self.low), int(self.high) + 1, int(self.step or 1))))
        if self.step:
            return int(math.floor((self.high - self.low) / self.step + 1e-9)) + 1
        return None

    def grid(self) -> list | None:
        """The values a grid search takes (None: a continuous range has no grid)."""
        if self.choices is not None:
            return list(self.choices)
        if self.integer:
            return list(range(int(self.low), int(self.high) + 1, int(self.step or 1)))
        if self.step:
            n = int(math.floor((self.high - self.low) / self.step + 1e-9))
            return [round(self.low + i * self.step, 12) for i in range(n + 1)]
        return None


@dataclass
class Spec:
    """A sweep file, checked and with its defaults filled in."""

    file: str
    scenario: str
    tree: str
    space: list[Dimension]
    tree_name: str | None = None
    iterations: int = 400
    trials_per_point: int = 10
    seed: int = 0
    sampler: str = "tpe"
    startup_points: int = 8
    batch: int = 4
    objective: str = "mean"
    points: int = 20
    minutes: float | None = None
    train_seeds: list[int] = field(default_factory=lambda: [0])
    holdout_seeds: list[int] = field(default_factory=lambda: list(range(1, 11)))
    holdout_trials: int = 30
    prune_every: int | None = None
    prune_startup: int = 5
    nodes: tuple[str, ...] = ()
    declared: bool = False
    out: str | None = None  # the file's output folder, resolved

    def identity(self) -> dict:
        """What makes two sweeps the same sweep (the budget and the places are not part of it)."""
        d = asdict(self)
        for k in ("file", "points", "minutes", "out", "tree"):  # the tree: by its digest
            d.pop(k)
        d["nodes"] = list(self.nodes)
        return d

    @classmethod
    def from_identity(cls, ident: dict, file: str, tree: str, budget: dict | None) -> Spec:
        """The spec a study was started with (``--resume`` / ``--report`` of its folder)."""
        d = {k: v for k, v in ident.items() if k != "tree_digest"}
        d["tree"] = tree
        d["space"] = [Dimension(**x) for x in d["space"]]
        d["nodes"] = tuple(d.get("nodes") or ())
        budget = budget or {}
        return cls(file=file, points=budget.get("points", 20), minutes=budget.get("minutes"),
                   **d)

    @property
    def runs_per_point(self) -> int:
        return self.trials_per_point * len(self.train_seeds)

    def stages(self) -> list[tuple[int, int]]:
        """The point's runs in the chunks after which pruning may stop it."""
        n = self.runs_per_point
        step = self.prune_every or n
        return [(a, min(a + step, n)) for a in range(0, n, step)]


def _seeds(v: Any) -> list[int]:
    if isinstance(v, dict):
        return list(range(int(v["from"]), int(v["to"]) + 1))
    return [int(x) for x in v]


def _dimensions(cfg: dict) -> list[Dimension]:
    out = []
    for node, props in cfg["space"].items():
        for key, dim in props.items():
            if isinstance(dim, list):
                out.append(Dimension(node, key, choices=list(dim)))
            else:
                out.append(Dimension(node, key, low=dim["low"], high=dim["high"],
                                     log=bool(dim.get("log")), step=dim.get("step"),
                                     integer=bool(dim.get("int"))))
    return out


def read_spec(path: str | Path, trials_per_point: int | None = None,
              nodes: tuple[str, ...] = (), declared: bool = False,
              scenario: str | None = None) -> tuple[Spec, Any, list]:
    """The sweep file, checked against its schema and against what it names (the scenario,
    the tree, the nodes and properties of the space, the seeds), every problem in one pass.
    Returns the spec, the tree's data and the file's warnings; ConfigError lists the problems."""
    spec, data, warnings, probs = check_file(path, trials_per_point, nodes, declared, scenario)
    if probs:
        raise ConfigError("\n".join(str(p) for p in probs))
    assert spec is not None
    return spec, data, warnings


def check_file(path: str | Path, trials_per_point: int | None = None,
               nodes: tuple[str, ...] = (), declared: bool = False,
               scenario: str | None = None
               ) -> tuple[Spec | None, Any, list[Problem], list[Problem]]:
    """(spec, tree data, warnings, problems) of a sweep file; the spec is None when the file is
    too broken to make one. ``b3py validate`` reports the problems, ``read_spec`` raises them.
    ``scenario``: the command line's, which may be ``module:Class`` (a file's may not: a data
    file never runs code)."""
    from b3py.base import schemas
    from b3py.classic.loader import LoadError, read_document
    from b3py.runs import experiment
    from b3py.runs.scenarios import resolve_tree
    name = str(path)
    cfg, warnings = experiment.read(path)
    if not isinstance(cfg, dict):
        return None, None, warnings, [Problem(name, "", "expected a mapping of settings "
                                              "(scenario: fire-2, space: ...)")]
    probs = list(schemas.check(cfg, "sweep.schema.json", name))
    if probs:
        return None, None, warnings, probs
    scn_name = scenario or cfg.get("scenario")
    if not scn_name:
        return None, None, warnings, [Problem(name, "/scenario", "no scenario: give one here "
                                              "(fire-1, fire-2) or --scenario on the command "
                                              "line (also module:Class)")]
    try:
        scn = scenarios.make(scn_name, allow_import=scenario is not None)
    except B3Error as e:
        return None, None, warnings, [Problem(name if scenario is None else "--scenario",
                                              "/scenario" if scenario is None else "", str(e))]
    base = Path(path).resolve().parent
    tree = resolve_tree(cfg.get("tree"), base, scn_name)
    try:
        doc = read_document(tree)
    except LoadError as e:
        return None, None, warnings, [Problem(name, "/tree", f"{tree}: {e.problems[0].message}")]
    spec = Spec(file=name, scenario=scn_name, tree=str(Path(tree).resolve()),
                space=_dimensions(cfg), tree_name=cfg.get("tree_name"), nodes=tuple(nodes),
                declared=declared,
                out=os.path.normpath(base / cfg["out"]) if "out" in cfg else None)
    for key in ("iterations", "trials_per_point", "seed", "sampler", "startup_points", "batch",
                "objective", "holdout_trials"):
        if key in cfg:
            setattr(spec, key, cfg[key])
    if "episodes" in cfg:  # a gym scenario's trial is episodes, not ticks
        spec.iterations = cfg["episodes"]
    if trials_per_point is not None:
        spec.trials_per_point = trials_per_point
    budget = cfg.get("budget") or {}
    spec.minutes = budget.get("minutes")
    if "train_seeds" in cfg:
        spec.train_seeds = _seeds(cfg["train_seeds"])
    if "holdout_seeds" in cfg:
        spec.holdout_seeds = _seeds(cfg["holdout_seeds"])
    if "prune" in cfg:
        spec.prune_every = cfg["prune"]["every"]
        spec.prune_startup = cfg["prune"].get("startup_points", 5)
    from b3py.runs.trials import _registry
    reg = _registry(scn, spec.nodes)
    probs = [p for rule in RULES for p in rule(spec, cfg, doc.data, reg, scn)]
    grid = [d.grid() for d in spec.space] if spec.sampler == "grid" and not probs else None
    size = math.prod(len(g) for g in grid) if grid else None
    spec.points = budget.get("points", size or 20)
    if size is not None:
        spec.points = min(spec.points, size)
    return spec, doc.data, warnings, probs


# Each rule: (spec, raw file, tree data, registry, scenario) -> problems. Small and named, so a
# new check is a new function, and every problem of a file is reported in one pass.
def rule_space_nodes(spec: Spec, cfg: dict, data: Any, reg: Any, scn: Any) -> list[Problem]:
    """Every node of the space exists and has the properties named (as overrides would)."""
    from b3py.runs.trials import override_problems
    space = {d.node: {} for d in spec.space}
    for d in spec.space:
        space[d.node][d.key] = None
    return [Problem(p.file, "/space" + p.pointer.removeprefix("/overrides"), p.message)
            for p in override_problems(data, space, reg, spec.file)]


def rule_space_values(spec: Spec, cfg: dict, data: Any, reg: Any, scn: Any) -> list[Problem]:
    """Ranges are ordered, inside the property's own bounds, of its type; log ranges positive."""
    from b3py.core.properties import Boolean, Choice, Int, Number
    from b3py.runs.trials import _trees
    probs = []
    classes = {}
    for t in _trees(data):
        for nid, n in (t.get("nodes") or {}).items():
            if isinstance(n, dict) and isinstance(n.get("name"), str):
                cls = reg.get(n["name"])
                if cls is not None:
                    classes.setdefault(nid, cls)
                    classes.setdefault(n.get("title"), cls)
    for d in spec.space:
        where = pointer("space", d.node, d.key)
        cls = classes.get(d.node)
        prop = next((p for p in getattr(cls, "props", ()) if p.key == d.key), None)
        if d.choices is not None:
            if prop is None:
                continue
            for i, v in enumerate(d.choices):
                try:
                    prop.convert(v)
                except ValueError as e:
                    probs.append(Problem(spec.file, f"{where}/{i}", f"{cls.name}.{d.key}: {e}"))
            continue
        if d.low > d.high:
            probs.append(Problem(spec.file, where, f"low {d.low} is above high {d.high}"))
        if d.log and d.low <= 0:
            probs.append(Problem(spec.file, where + "/low",
                                 f"a log-scale range starts above 0, got {d.low}"))
        if d.log and d.step:
            probs.append(Problem(spec.file, where, "a range is either log-scale or stepped"))
        if prop is None:
            continue
        if isinstance(prop.type, (Boolean, Choice)):
            what = "true or false" if isinstance(prop.type, Boolean) else prop.type.describe()
            probs.append(Problem(spec.file, where, f"{cls.name}.{d.key} takes {what}: give the "
                                 "choices as a list, not a range"))
            continue
        if not isinstance(prop.type, (Int, Number)):
            probs.append(Problem(spec.file, where, f"{cls.name}.{d.key} is not a number "
                                 "property: give choices as a list"))
            continue
        if isinstance(prop.type, Int):
            d.integer = True
        if d.integer and (d.low != int(d.low) or d.high != int(d.high)):
            probs.append(Problem(spec.file, where, f"{cls.name}.{d.key} is an integer: low and "
                                 "high must be integers"))
        for end in ("low", "high"):
            v = getattr(d, end)
            try:
                prop.convert(v)
            except ValueError as e:
                probs.append(Problem(spec.file, f"{where}/{end}", f"{cls.name}.{d.key}: {e}"))
    return probs


def rule_seeds(spec: Spec, cfg: dict, data: Any, reg: Any, scn: Any) -> list[Problem]:
    """Held-out seeds are seeds the search never saw."""
    both = sorted(set(spec.train_seeds) & set(spec.holdout_seeds))
    if not both:
        return []
    return [Problem(spec.file, "/holdout_seeds", "the held-out seeds must not be training seeds: "
                    f"{', '.join(map(str, both[:10]))}{' …' if len(both) > 10 else ''} "
                    "in both (train_seeds: "
                    f"{', '.join(map(str, spec.train_seeds[:10]))})")]


def rule_objective(spec: Spec, cfg: dict, data: Any, reg: Any, scn: Any) -> list[Problem]:
    """The objective is `mean` or one of the scenario's behaviours."""
    import difflib
    names = ["mean", *scn.behaviours]
    if spec.objective in names:
        return []
    close = difflib.get_close_matches(spec.objective, names, n=2, cutoff=0.5)
    return [Problem(spec.file, "/objective", f"{spec.objective!r} is not an objective of "
                    f"{spec.scenario}" + (f"; did you mean {' or '.join(map(repr, close))}?"
                                          if close else "") +
                    f" (one of: {', '.join(map(repr, names))})")]


#: most points a grid search may have: Optuna's grid sampler lists every point up front
MAX_GRID_POINTS = 1_000_000


def rule_grid(spec: Spec, cfg: dict, data: Any, reg: Any, scn: Any) -> list[Problem]:
    """A grid search needs every dimension discrete (choices, integers, or a step), and a grid
    small enough to list (counted first: 12 dimensions of 100 values are 10^24 points)."""
    if spec.sampler != "grid":
        return []
    out = [Problem(spec.file, pointer("space", d.node, d.key), "a grid search needs choices, "
                   "an integer range or a `step` for every dimension")
           for d in spec.space if d.grid_size() is None and d.low is not None and d.low <= d.high]
    sizes = [d.grid_size() for d in spec.space]
    if not out and all(n is not None for n in sizes):
        total = math.prod(sizes)  # type: ignore[arg-type]
        if total > MAX_GRID_POINTS:
            shown = f"{total:,}" if total < 10 ** 15 else f"about 10^{len(str(total)) - 1}"
            out.append(Problem(spec.file, "/space", f"the grid has {shown} points ("
                               + " × ".join(str(n) for n in sizes) + f"), over the limit of "
                               f"{MAX_GRID_POINTS:,}: use fewer values, or sampler: tpe or random"))
    return out


def rule_out(spec: Spec, cfg: dict, data: Any, reg: Any, scn: Any) -> list[Problem]:
    """``out:`` names a folder inside the sweep file's folder."""
    from b3py.runs.experiment import out_problem
    p = out_problem(spec.file, cfg.get("out"), "sweep")
    return [p] if p else []


def rule_prune(spec: Spec, cfg: dict, data: Any, reg: Any, scn: Any) -> list[Problem]:
    if spec.prune_every and spec.prune_every >= spec.runs_per_point:
        return [Problem(spec.file, "/prune/every", f"{spec.prune_every} trials is a whole point "
                        f"({spec.runs_per_point} trials): nothing is left to prune")]
    return []


RULES: tuple[Callable[..., list[Problem]], ...] = (
    rule_space_nodes, rule_space_values, rule_seeds, rule_objective, rule_grid, rule_prune,
    rule_out)
