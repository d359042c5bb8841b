"""Round 3 of the held-out checks (issue 20): no hang, no traceback, v2 files as users have
them. Each test failed before its fix. Time limits here are guards against hangs (generous, and
in CPU seconds where a command's own work is what is bounded), never measures."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import CPU_GUARD, DATA, run_cli

import b3py
from b3py import v2
from b3py.v2 import expr

B3PY = str(Path(sys.executable).parent / "b3py")
V2 = DATA / "behavior3-v2-samples"
ZF = V2 / "zhongfq-behavior3-ts@f905669" / "example"


def run(*args: str, timeout: float = 300, cwd: Path | None = None
        ) -> subprocess.CompletedProcess:
    return run_cli(*args, timeout=timeout, cwd=cwd)


def write(path: Path, data: object) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


# ---- hangs and unbounded work -----------------------------------------------------------------
def _cyclic(tmp_path: Path, kind: str) -> Path:
    if kind == "self":
        nodes = {"a": {"id": "a", "name": "Inverter", "title": "A", "child": "a"}}
    else:
        nodes = {"a": {"id": "a", "name": "Sequence", "title": "A", "children": ["b"]},
                 "b": {"id": "b", "name": "Inverter", "title": "B", "child": "c"},
                 "c": {"id": "c", "name": "Priority", "title": "C", "children": ["a"]}}
    return write(tmp_path / "cycle.json", {"version": "0.3.0", "scope": "tree", "id": "t",
                                           "title": "t", "root": "a", "properties": {},
                                           "nodes": nodes})


@pytest.mark.parametrize("kind", ["ring", "self"])
@pytest.mark.parametrize("cmd", [["validate"], ["show"], ["tick", "--ticks", "1"],
                                 ["trials", "--scenario", "fire-2", "--trials", "1", "--no-plot"]])
def test_a_cyclic_tree_is_an_error_naming_the_cycle_in_every_command(tmp_path, cmd, kind):
    f = _cyclic(tmp_path, kind)
    extra = ["--out", str(tmp_path / "o")] if cmd[0] == "trials" else []
    p = run(*cmd, str(f), *extra, timeout=60)
    assert p.returncode == 2, p.stdout + p.stderr
    out = p.stdout + p.stderr
    if kind == "ring":
        assert f"{f}:/nodes/c/children/0: cycle: node 'a' is its own ancestor " \
               "('a' → 'b' → 'c' → 'a')" in out
    else:
        assert f"{f}:/nodes/a/child: cycle: node 'a' is its own ancestor ('a' → 'a')" in out
    assert p.cpu < CPU_GUARD  # (a hang guard: it never ended before)


def test_a_cyclic_tree_from_python_is_a_load_error(tmp_path):
    f = _cyclic(tmp_path, "ring")
    errors, _, _ = b3py.loader.validate(str(f))
    assert [e.pointer for e in errors] == ["/nodes/c/children/0"]
    with pytest.raises(b3py.LoadError, match="cycle"):
        b3py.load(f)


def _v2(tmp_path: Path, root: dict, name: str = "t", **top) -> Path:
    return write(tmp_path / f"{name}.json", {"name": name, "root": root, **top})


def test_v2_tick_has_the_classic_tick_budget(tmp_path):
    f = _v2(tmp_path, {"id": 1, "name": "Repeat", "args": {"count": 1e15}, "children": [
        {"id": 2, "name": "Check", "args": {"value": "true"}}]}, "rep")
    tree = v2.load(f, tick_budget=10_000)
    assert tree.tick() == "error"
    assert tree.exhausted == ("the tick used up its budget of 10,000 node executions in tree "
                              "'rep' at Repeat#1: the tick ends with error (raise "
                              "Tree.tick_budget, or --tick-budget, if it is meant to run that long)")
    assert len(tree.stack) == 0
    # the budget is per tick: a tree that stays under it ticks on as before
    tree.tick_budget = 10 ** 9
    f2 = _v2(tmp_path, {"id": 1, "name": "Repeat", "args": {"count": 500}, "children": [
        {"id": 2, "name": "Check", "args": {"value": "true"}}]}, "ok")
    ok = v2.load(f2, tick_budget=500)  # 500 iterations of a 1-node child
    assert ok.tick() == "success" and ok.exhausted is None
    assert v2.load(f2, tick_budget=499).tick() == "error"
    # a loop inside a loop pays for its whole subtree on each outer iteration
    f3 = _v2(tmp_path, {"id": 1, "name": "Repeat", "args": {"count": 1e15}, "children": [
        {"id": 2, "name": "Repeat", "args": {"count": 1000}, "children": [
            {"id": 3, "name": "Check", "args": {"value": "true"}}]}]}, "nested")
    nested = v2.load(f3, tick_budget=100_000)
    assert nested.tick() == "error" and "at Repeat#1 > Repeat#2" in nested.exhausted
    p = run("tick", str(f), "--ticks", "2", "--tick-budget", "5000")
    assert p.returncode == 0 and [ln.split()[:3] for ln in p.stdout.splitlines()] == [
        ["tick", "1:", "error"], ["tick", "2:", "error"]]
    assert "tick 1: the tick used up its budget of 5,000 node executions in tree 'rep' at " \
           "Repeat#1:" in p.stderr
    p = run("tick", str(f), "--ticks", "1")  # the default budget ends it too
    assert p.returncode == 0 and "budget of 1,000,000 node executions" in p.stderr


def _exponential_v2(tmp_path: Path, files: int) -> Path:
    for k in range(files):
        if k == files - 1:
            root: dict = {"id": 1, "name": "Log", "args": {"message": "x"}}
        else:
            root = {"id": 1, "name": "Sequence", "children": [
                {"id": 2, "name": "Sequence", "path": f"t{k + 1}.json"},
                {"id": 3, "name": "Sequence", "path": f"t{k + 1}.json"}]}
        _v2(tmp_path, root, f"t{k}")
    return tmp_path / "t0.json"


@pytest.mark.parametrize("cmd", ["validate", "show", "tick"])
def test_v2_subtrees_expanding_past_the_limit_are_refused(tmp_path, cmd):
    f = _exponential_v2(tmp_path, 30)
    p = run(cmd, str(f), timeout=60)
    assert p.returncode == 2 if cmd != "show" else p.returncode in (0, 2)
    out = p.stdout + p.stderr
    assert f"{f}:/root/children/0/path: with its subtrees expanded the tree would have " \
           "1,073,741,823 nodes, over the limit of 1,000,000" in out
    assert p.cpu < CPU_GUARD  # (a hang guard)


def test_v2_max_nodes_is_an_option_and_a_parameter(tmp_path):
    f = _exponential_v2(tmp_path, 6)  # 63 nodes expanded
    assert run("validate", str(f)).returncode == 0
    p = run("validate", str(f), "--max-nodes", "50")
    assert p.returncode == 2 and "would have 63 nodes, over the limit of 50" in p.stdout
    with pytest.raises(b3py.LoadError, match="over the limit of 50"):
        v2.load(f, max_nodes=50)
    assert v2.load(f, max_nodes=63).tick() == "success"


def test_v2_imports_are_read_once_and_checked(tmp_path):
    wd = tmp_path / "wd"
    big = {"name": "big", "version": "2.1.0", "variables": {"imports": [], "locals": [
        {"name": f"v{i}", "desc": "x" * 80} for i in range(15000)]},
        "root": {"id": "1", "name": "Log", "args": {"message": "x"}}}
    write(wd / "big.json", big)
    write(tmp_path / "outside.json", {"name": "o", "root": {"id": "1", "name": "Log"}})
    (wd / "link.json").symlink_to(tmp_path / "outside.json")
    main = _v2(wd, {"id": "1", "name": "Log", "args": {"message": "x"}}, "main",
               version="2.1.0", variables={"imports": ["big.json"] * 2000 + [
                   "../outside.json", str(tmp_path / "outside.json"), "missing.json",
                   "link.json"], "locals": []})
    p = run("validate", str(main), timeout=60)
    out = p.stdout
    assert p.returncode == 2
    assert f"{main}:/variables/imports/2000: variable import '../outside.json' must be a .json " \
           f"file inside the work folder" in out
    assert f"{main}:/variables/imports/2001: variable import '{tmp_path / 'outside.json'}'" in out
    assert f"{main}:/variables/imports/2003: variable import 'link.json' must be" in out
    assert f"{main}:/variables/imports/2002: warning: variable import " in out
    assert "missing.json does not exist: its variables are not declared" in out
    assert "3 errors, 2 warnings" in out
    assert p.cpu < CPU_GUARD  # (a hang guard: 2,000 reads of 1.7 MB before)


def test_v2_expressions_are_ieee_doubles():
    sq = expr.Evaluator("x * x")
    v = {"x": 2}
    for _ in range(40):  # 2^(2^40): Python integers never finish; doubles reach Infinity
        v["x"] = sq.evaluate(v)
    assert v["x"] == float("inf")
    assert expr.Evaluator("x - 1").evaluate({"x": 10 ** 400}) == float("inf")
    assert expr.Evaluator("7 / 2").evaluate({}) == 3.5
    assert expr.Evaluator("6 / 2").evaluate({}) == 3 and type(expr.Evaluator("6/2").evaluate({})) is int
    got = expr.Evaluator("x * 2").evaluate({"x": 2 ** 60})
    assert got == 2.0 ** 61 and isinstance(got, float)  # past 2^53 a double, as JavaScript


def test_v2_expression_tokenizer_is_linear_and_nesting_is_bounded():
    terms = "+".join(["a"] * 100_000)
    assert len(expr.tokenize(terms)) == 199_999
    assert expr.Evaluator(terms).evaluate({"a": 1}) == 100_000
    with pytest.raises(expr.ExprError, match="nests parentheses and brackets deeper than 256 "
                                             "levels"):
        expr.tokenize("(" * 50_000 + "1" + ")" * 50_000)
    assert expr.Evaluator("(" * 256 + "1" + ")" * 256).evaluate({}) == 1
    with pytest.raises(expr.ExprError, match="unclosed quote"):
        expr.tokenize("'abc")
    with pytest.raises(expr.ExprError):
        expr.tokenize(" a")  # (as 1.3.0: leading blanks do not tokenize)


def _sweep_file(tmp_path: Path, **changes: str) -> Path:
    text = (Path(b3py.__file__).parent.parent / "trees" / "fire-2-sweep.yaml").read_text()
    text = text.replace("tree: fire-scenario-2.json", "tree: fire-scenario-2.json\n"
                        + "".join(f"{k}: {v}\n" for k, v in changes.items() if k != "space"))
    if "space" in changes:
        text = text[:text.index("space:")] + changes["space"]
    f = tmp_path / "in" / "s.yaml"
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_text(text)
    return f


def test_a_huge_sweep_grid_is_refused_before_optuna_sees_it(tmp_path):
    space = "space:\n  Choose a behaviour:\n" + "".join(
        f"    {k}: {{low: 0.001, high: 0.1, step: 0.001}}\n" for k in ("alpha", "epsilon")) + \
        "  Use extinguisher:\n" + "".join(
            f"    {k}: {{low: 0.001, high: 0.1, step: 0.001}}\n" for k in ("alpha", "epsilon"))
    f = _sweep_file(tmp_path, sampler="grid", space=space)
    f.write_text(f.read_text().replace("sampler: tpe\n", ""))
    p = run("sweep", str(f), "--out", str(tmp_path / "o"))
    assert p.returncode == 2
    assert f"{f}:/space: the grid has 100,000,000 points (100 × 100 × 100 × 100), over the " \
           "limit of 1,000,000" in p.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("kind", ["sweep", "experiment"])
def test_an_out_a_data_file_names_stays_inside_its_folder(tmp_path, kind):
    if kind == "sweep":
        f = _sweep_file(tmp_path, out="../x")
        cmd = ["sweep", str(f)]
    else:
        f = tmp_path / "in" / "e.yaml"
        f.parent.mkdir()
        f.write_text("scenario: fire-2\ntrials: 1\niterations: 5\nout: ../x\n")
        cmd = ["trials", str(f), "--no-plot"]
    for args in (cmd, ["validate", str(f)]):
        p = run(*args)
        assert p.returncode == 2, p.stdout + p.stderr
        assert f"{f}:/out: out: '../x' leads outside the {kind} file's folder" in p.stdout + p.stderr
    assert not (tmp_path / "x").exists()
    if kind == "experiment":  # inside the folder, and --out on the command line, are free
        f.write_text("scenario: fire-2\ntrials: 1\niterations: 5\nout: here\n")
        assert run("trials", str(f), "--no-plot", "--quiet").returncode == 0
        assert (f.parent / "here" / "report.json").is_file()
        f.write_text("scenario: fire-2\ntrials: 1\niterations: 5\n")
        assert run("trials", str(f), "--no-plot", "--quiet", "--out",
                   str(tmp_path / "x")).returncode == 0


# ---- v2 files as users have them ------------------------------------------------------------
def test_a_v2_tree_with_export_false_loads_validates_and_ticks(tmp_path):
    wd = tmp_path / "example"
    shutil.copytree(ZF, wd)
    f = wd / "test-parallel.json"
    data = json.loads(f.read_text())
    data["export"] = False
    f.write_text(json.dumps(data))
    tree = v2.load(f)
    assert tree.tick() == "running"
    assert run("validate", str(f)).returncode == 0
    p = run("tick", str(f), "--ticks", "2")
    assert p.returncode == 0 and p.stdout.splitlines()[-1].startswith("tick 2: running")
    p = run("build", str(f), "-o", str(tmp_path / "out"))
    assert p.returncode == 0
    assert f"skip: {f} (export: false)" in p.stdout
    assert 'the tree has "export": false (a tree in progress, which the editors\' build skips): ' \
           "nothing written" in p.stderr
    assert not list((tmp_path / "out").rglob("*.json"))


MOVE = '''
from b3py.v2.runtime import V2Node

class WalkTo(V2Node):
    name, type, children = "WalkTo", "Action", 0
    palette = {"desc": "walk", "input": ["target"], "args": [{"name": "speed", "type": "float"}]}

    def on_tick(self, tree, status):
        return "success"

NODES = {"WalkTo": WalkTo}
'''


@pytest.mark.parametrize("with_palette", [False, True])
def test_node_classes_given_in_python_are_palette_entries(tmp_path, with_palette):
    (tmp_path / "mynodes.py").write_text(MOVE)
    if with_palette:  # a palette file that does not name the class
        shutil.copy(ZF / "node-config.b3-setting", tmp_path / "node-config.b3-setting")
    f = _v2(tmp_path, {"id": 1, "name": "Sequence", "children": [
        {"id": 2, "name": "WalkTo", "args": {"speed": 2.0}, "input": ["target"]}]}, "walk")
    ns: dict = {}
    exec(MOVE, ns)
    tree = v2.load(f, nodes=ns["NODES"])
    assert tree.tick() == "success"
    for cmd in (["validate"], ["tick", "--ticks", "1"], ["show"]):
        p = run(*cmd, str(f), "--nodes", "mynodes:NODES", cwd=tmp_path)
        assert p.returncode == 0, p.stdout + p.stderr
        assert "WalkTo" not in p.stderr  # no "unknown node" about it
    # the class's declared argument types are checked as a palette's are
    bad = _v2(tmp_path, {"id": 1, "name": "WalkTo", "args": {"speed": "fast"}}, "bad")
    with pytest.raises(b3py.LoadError, match="speed"):
        v2.load(bad, nodes=ns["NODES"])
    p = run("validate", str(f), cwd=tmp_path)  # without the classes: still an error
    assert p.returncode == 2 and "WalkTo" in p.stdout


# ---- errors, not tracebacks ---------------------------------------------------------------
def test_ctrl_c_before_the_first_trial_finishes_leaves_the_folder_as_it_was(tmp_path):
    import signal
    out = tmp_path / "o"
    assert run("trials", "--scenario", "fire-2", "--trials", "2", "--iterations", "20",
               "--no-plot", "-q", "--out", str(out)).returncode == 0
    before = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    proc = subprocess.Popen([B3PY, "trials", "--scenario", "fire-2", "--trials", "1",
                             "--iterations", "50000000", "--no-plot", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready = proc.stderr.readline()  # the readiness line: the run has started
    assert ready == "trials: 0/1 started\n", ready
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyError" not in err
    assert f"interrupted before the first trial finished: nothing written ({out} is as it " \
           "was)" in err
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def _small_disk(tmp_path: Path, size: str = "48k") -> Path:
    """A real full disk: a small tmpfs (as root); else a file-size limit, which fails writes
    the same way (EFBIG instead of ENOSPC) in the child processes."""
    d = tmp_path / "disk"
    d.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(d)],
                       capture_output=True)
    if r.returncode != 0:
        pytest.fail("mounting a small tmpfs needs root: " + r.stderr.decode())
    return d


@pytest.fixture
def disk(tmp_path):
    d = _small_disk(tmp_path)
    yield d
    subprocess.run(["umount", str(d)], check=True)


@pytest.mark.parametrize("cmd, written", [
    (["tick", "--scenario", "fire-2", "--ticks", "400", "--trace", "{d}/t.jsonl"], "{d}/t.jsonl"),
    (["trials", "--scenario", "fire-2", "--trials", "4", "--iterations", "60", "--no-plot",
      "-q", "--out", "{d}/o"], "{d}/o/"),
    (["view", "{big}", "-o", "{d}/v.html"], "{d}/v.html"),
    (["build", str(V2 / "zhandouxiaojiji-behavior3editor@9d0261f" / "sample"), "-o",
      "{d}/b"], "{d}/b/"),
])
def test_a_full_disk_is_one_line_naming_the_file(tmp_path, disk, cmd, written):
    big = tmp_path / "big.jsonl"
    if "{big}" in cmd:
        assert run("tick", "--scenario", "fire-2", "--ticks", "300", "--trace",
                   str(big)).returncode == 0
    if cmd[0] == "build":  # fill the disk first, leaving less than the build needs
        (disk / "filler").write_bytes(b"x" * (44 * 1024))
    args = [a.format(d=disk, big=big) for a in cmd]
    p = run(*args)
    assert p.returncode == 1, p.stdout + p.stderr
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("error: " + written.format(d=disk)), p.stderr
    assert "No space left on device" in last
    assert not [f for f in disk.rglob(".*b3py-tmp-*")]  # no temp file left behind


@pytest.mark.parametrize("perform, why", [
    ("target.change_room", "FireWorld.change_room() cannot take the action as its one argument"),
    ("target.no_such_method", "the fire-2 world (FireWorld) has no method 'no_such_method'"),
])
def test_a_perform_method_that_cannot_take_the_action_fails_before_the_first_trial(
        tmp_path, perform, why):
    f = tmp_path / "e.yaml"
    f.write_text(f"scenario: fire-2\ntrials: 2\niterations: 50\nout: o\noverrides:\n"
                 f"  Use extinguisher:\n    perform: {perform}\n")
    p = run("trials", str(f), "--no-plot", "-q")
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"/properties/perform: LearningAction 'Use extinguisher': perform {perform!r}: " \
           in p.stderr and why in p.stderr
    assert "TypeError" not in p.stderr and not (tmp_path / "o" / "report.json").exists()


def test_a_state_from_a_subclass_observe_is_typed_like_one_from_the_sources():
    from b3py.learning import LearningComposite

    class Flip(LearningComposite):
        def observe(self, tick):
            return (True,) if tick.target["k"] % 2 else (1,)

    node = Flip([b3py.Succeeder(id="a"), b3py.Failer(id="b")], id="lc", reward="target.r",
                epsilon=0.2)
    tree = b3py.BehaviorTree(node)
    bb = b3py.Blackboard()
    for k in range(10):
        tree.tick({"k": k, "r": 1.0}, bb)
    assert len(node.q) == 2  # true and 1 are two states (Python's True == 1 merged them)
    shown = sorted(str(b3py.learning.plain(s)) for s in node.q)
    assert shown == ["[1]", "[True]"]
    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"q-{os.getpid()}.json"
    try:  # and they stay apart in the Q-table file
        b3py.qtable.save(tree, path)
        states = [s["state"] for s in json.loads(path.read_text())["nodes"]["lc"]["states"]]
        assert sorted(map(str, states)) == ["[1]", "[True]"]
    finally:
        path.unlink(missing_ok=True)


COIN = '''
from b3py.scenarios import Scenario


class World:
    def __init__(self, rng):
        self.rng, self.expected, self.first = rng, None, None
        self.returns, self.wins, self.reward = [], 0, 0.0

    def begin_tick(self):
        self.reward = 0.0

    def flip(self, side):
        win = (side == "heads") == (self.rng.random() < 0.8)
        self.reward = 1.0 if win else 0.0
        self.returns.append(self.reward)
        self.wins += win
        return True


class Coin(Scenario):
    """A biased coin; no expert policy (policy_ok as docs/scenarios.md's template)."""
    name = "coin"
    behaviours = ("flip",)

    def make_world(self, rng):
        return World(rng)

    def policy_ok(self, tree, world):
        return {}

    def measures(self, world):
        return {"mean return": sum(world.returns) / len(world.returns),
                "success rate": world.wins / len(world.returns)}
'''


def test_a_scenario_without_an_expert_says_so_and_reports_its_own_measures(tmp_path):
    (tmp_path / "coin.py").write_text(COIN)
    tree = b3py.BehaviorTree(b3py.LearningAction(id="la", title="Call", actions=["heads", "tails"],
                                                 perform="target.flip", reward="target.reward",
                                                 epsilon=0.1, alpha=0.2))
    b3py.save(tree, tmp_path / "coin.json")
    p = run("trials", "coin.json", "--scenario", "coin:Coin", "--trials", "5", "--iterations",
            "200", "--no-plot", "-q", "--out", "o", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "Greedy policies equal to the expert's" not in p.stdout
    assert "No expert policy to compare with: the coin:Coin scenario's policy_ok gives none." \
        in p.stdout
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    assert rep["policies_ok"] is None
    ms = rep["measures"]["learning"]
    want = [t["measures"] for t in rep["per_trial"]]
    assert ms["mean return"] == pytest.approx(sum(m["mean return"] for m in want) / 5)
    assert 0.6 < ms["success rate"] < 0.9  # it learns heads (0.8) from 0.5
    assert f"success rate {ms['success rate']:.3f}" in p.stdout
    assert rep["mean"]["learning"]["flip"] is None  # no expert's behaviour: no accuracy of 1.000
    assert "| b3py | – |" in p.stdout
    assert run("validate", "o/report.json", cwd=tmp_path).returncode == 0


def _data_tree(tmp_path: Path, root: dict) -> object:
    return v2.load(_v2(tmp_path, root, "data"))


@pytest.mark.parametrize("value, runs", [("abc", 3), ({"a": 1, "b": 2}, 0), (7, 0),
                                         ([1, 2], 2)])
def test_v2_foreach_coerces_as_javascript(tmp_path, value, runs):
    tree = _data_tree(tmp_path, {"id": 1, "name": "ForEach", "input": ["xs"],
                                 "output": ["x", "i"], "children": [
                                     {"id": 2, "name": "Check", "args": {"value": "true"}}]})
    tracer = b3py.Tracer()
    tree.trace(tracer)
    tree.blackboard.set("xs", value)
    assert tree.tick() == "success"
    assert sum(e[1] == "2" for e in tracer.events) == runs


@pytest.mark.parametrize("value, want", [([-3], 3), ("", 0), (" 12 ", 12), (True, 1),
                                         ("0x10", 16), ("abc", None), ({"a": 1}, None)])
def test_v2_math_converts_inputs_with_javascripts_number(tmp_path, value, want):
    tree = _data_tree(tmp_path, {"id": 1, "name": "Math", "args": {"op": "abs"},
                                 "input": ["v"], "output": ["out"]})
    logs: list = []
    tree.context.log = lambda level, line: logs.append(line)
    tree.blackboard.set("v", value)
    st = tree.tick()
    if want is None:
        assert st == "failure" and any("result is NaN: NaN" in line for line in logs), logs
    else:
        assert st == "success" and tree.blackboard.get("out") == want


def test_v2_math_overflow_and_infinity_as_javascript(tmp_path):
    tree = _data_tree(tmp_path, {"id": 1, "name": "Math", "args": {"op": "pow"},
                                 "input": ["a", "b"], "output": ["out"]})
    tree.blackboard.set("a", 10)
    tree.blackboard.set("b", 400)
    assert tree.tick() == "success" and tree.blackboard.get("out") == float("inf")
    floor = _data_tree(tmp_path, {"id": 1, "name": "Math", "args": {"op": "floor"},
                                  "input": ["a"], "output": ["out"]})
    floor.blackboard.set("a", "Infinity")
    assert floor.tick() == "success" and floor.blackboard.get("out") == float("inf")
