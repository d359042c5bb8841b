"""Helpers for the tests: sample paths, scripted leaves, random trees, the behavior3js oracle."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

import b3py

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
SAMPLES = DATA / "behavior3-samples"  # copies of the shared samples, with their provenance
ORACLE = Path(__file__).resolve().parent / "oracle"


def sample(name: str) -> Path:
    p = SAMPLES / name
    assert p.exists(), f"missing sample {p}"
    return p


class Script(b3py.Action):
    """A leaf whose statuses follow ``properties.script`` in turn, one per tick() call."""

    props = (b3py.Prop("script", b3py.Json(), [1]),)

    def __init__(self, **kw):
        super().__init__(**kw)
        self.k = 0

    def tick(self, tick):
        s = self.script[self.k % len(self.script)]
        self.k += 1
        return s


class FakeClock:
    def __init__(self, now: int = 0):
        self.now = now

    def __call__(self) -> int:
        return self.now


def trace_run(tree: b3py.BehaviorTree, ticks: int, clock: FakeClock | None = None,
              step: int = 10) -> list[dict]:
    tr = b3py.Tracer()
    tree.trace(tr)
    bb = b3py.Blackboard()
    out = []
    for _ in range(ticks):
        if clock is not None:
            clock.now += step
        s = tree.tick(None, bb)
        ev, _ = tr.take()
        out.append({"status": b3py.status.status_name(s), "events": ev})
    return out


COMPOSITES = ["Sequence", "Priority", "MemSequence", "MemPriority"]
DECORATORS = ["Inverter", "Limiter", "MaxTime", "Repeater", "RepeatUntilFailure",
              "RepeatUntilSuccess"]
LEAVES = ["Succeeder", "Failer", "Runner", "Error", "Wait"]


def random_tree(rng: np.random.Generator, max_depth: int = 5) -> dict:
    """A behavior3js-loadable tree over every core node, with scripted leaves."""
    nodes: dict[str, dict] = {}

    def make(depth: int) -> str:
        nid = f"n{len(nodes)}"
        spec: dict = {"id": nid, "properties": {}}
        nodes[nid] = spec
        r = rng.random()
        if depth >= max_depth or r < 0.35:
            if rng.random() < 0.6:
                spec["name"] = "Script"
                n = int(rng.integers(1, 5))
                spec["properties"]["script"] = [int(x) for x in rng.choice(
                    [1, 2, 3, 4], size=n, p=[0.36, 0.3, 0.3, 0.04])]
            else:
                spec["name"] = str(rng.choice(LEAVES))
                if spec["name"] == "Wait":  # (20 and 30: the clock's 10 ms steps land on them)
                    spec["properties"]["milliseconds"] = int(rng.choice([0, 10, 20, 25, 30]))
        elif r < 0.7:
            spec["name"] = str(rng.choice(COMPOSITES))
            spec["children"] = [make(depth + 1) for _ in range(int(rng.integers(0, 4)))]
        else:
            name = str(rng.choice(DECORATORS))
            spec["name"] = name
            if name == "MaxTime":  # limits the 10 ms clock steps land on, and ones between
                spec["properties"]["maxTime"] = int(rng.choice([5, 10, 15, 20, 25, 30]))
            elif name != "Inverter":
                spec["properties"]["maxLoop"] = int(rng.choice([1, 2, 3]))
            if rng.random() < 0.95:
                spec["child"] = make(depth + 1)
        return nid

    root = make(0)
    return {"title": "random", "root": root, "nodes": nodes}


def have_oracle() -> bool:
    return shutil.which("node") is not None and (ORACLE / "node_modules" / "behavior3js").is_dir()


def run_oracle(cases: list[dict], mode: str) -> list[list[dict]]:
    """Run cases in behavior3js; fails (never skips) when Node.js or the package is missing."""
    assert shutil.which("node"), "Node.js is required for the oracle tests"
    assert (ORACLE / "node_modules" / "behavior3js").is_dir(), (
        "behavior3js is not installed: run `npm ci --prefix tests/oracle`")
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as fh:
        json.dump(cases, fh)
        path = fh.name
    try:
        out = subprocess.run(["node", str(ORACLE / "run_b3js.js"), path, mode],
                             capture_output=True, text=True, check=True, timeout=300)
    finally:
        os.unlink(path)
    return json.loads(out.stdout)


def run_v2_oracle(script: str, payload: object, timeout: float = 600) -> object:
    """Run one of tests/oracle's scripts for npm behavior3 1.3.0 (``run_v2.mjs``,
    ``run_expr.mjs``, ``run_eval.mjs``) on ``payload``; fails (never skips) when it is missing."""
    assert shutil.which("node"), "Node.js is required for the oracle tests"
    mjs = ORACLE / "b3v2.mjs"
    assert mjs.exists(), f"{mjs} is missing: run `npm ci --prefix tests/oracle` (README set-up)"
    p = subprocess.run(["node", str(ORACLE / script)], input=json.dumps(payload),
                       capture_output=True, text=True, timeout=timeout, cwd=ORACLE)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


class MaskedWorld:
    """A target whose action mask allows a and c, then b, turn about (``target.allowed``)."""

    def __init__(self) -> None:
        self.n = 0

    @property
    def allowed(self):
        return ("b",) if self.n % 2 else frozenset("ac")

    def act(self, a: str):
        self.n += 1
        return b3py.SUCCESS


def masked_trace(path: Path, ticks: int, **props) -> None:
    """Record ``ticks`` ticks of one masked learning action over a, b, c into ``path``."""
    la = b3py.LearningAction(id="la", actions="a,b,c", perform="target.act",
                             allowed="target.allowed", episodic=False, **props)
    world = MaskedWorld()
    with b3py.record(b3py.BehaviorTree(la, id="t"), str(path)) as rec:
        for _ in range(ticks):
            rec.tick(world)


def draw(node: b3py.BaseNode, indent: str = "") -> str:
    """The tree as text, printed by failing tests."""
    kids = node.children or ([node.child] if node.child is not None else [])
    props = {k: v for k, v in node.properties.items()}
    line = f"{indent}{type(node).name} {node.id} {props if props else ''}\n"
    return line + "".join(draw(k, indent + "  ") for k in kids)


def json_paths(obj, pre=()):
    """Every path (tuple of keys/indices) inside a JSON value, the root's () first."""
    yield pre
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from json_paths(v, (*pre, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from json_paths(v, (*pre, i))


def mutate(data, pick: int, value, op: str) -> bool:
    """Mutate ``data`` in place at the pick-th path: "set" it to ``value``, "del" it, or "ref"
    (set it to some string key found in the document). False when there is nothing to mutate."""
    ps = [p for p in json_paths(data) if p]
    if not ps:
        return False
    p = ps[pick % len(ps)]
    parent = data
    for k in p[:-1]:
        parent = parent[k]
    if op == "del":
        del parent[p[-1]]
    elif op == "ref":
        keys = [q[-1] for q in json_paths(data) if q and isinstance(q[-1], str)]
        parent[p[-1]] = keys[pick % len(keys)] if keys else value
    else:
        parent[p[-1]] = value
    return True


#: a hang guard for commands whose own work is bounded: CPU seconds (a busy machine does not
#: inflate them), far above what the command needs (a fraction of a second), far below a hang
CPU_GUARD = 60.0


def run_cli(*args: str, timeout: float = 300, cwd: Path | None = None, memory: int | None = None,
            ) -> subprocess.CompletedProcess:
    """The real ``b3py`` command of this environment, no traceback allowed. ``timeout`` only
    guards against a hang (generous: a busy machine is slow); ``memory``: a cap on its address
    space; ``p.cpu``: the CPU seconds it used (its own work, not the machine's load)."""
    import resource
    import sys

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run([str(Path(sys.executable).parent / "b3py"), *args], capture_output=True,
                       text=True, timeout=timeout, cwd=cwd,
                       preexec_fn=cap if memory else None,
                       env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    p.cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)  # type: ignore[attr-defined]
    assert "Traceback" not in p.stderr + p.stdout, p.stderr
    return p
