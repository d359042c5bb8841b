"""A newcomer's first hour (issue 8): each point a user met, through the CLI where it is a CLI
point. Every test here failed on 0.1.0."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from b3py.cli.main import cli
from b3py.trees import tree_path
from click.testing import CliRunner
from helpers import DATA, ROOT, SAMPLES, sample

import b3py

B3PY = str(Path(sys.executable).parent / "b3py")


@pytest.fixture
def runner():
    return CliRunner()


def tree_file(tmp_path: Path, nodes: dict, root: str = "r", name: str = "t.json",
              custom: list | None = None, **top) -> Path:
    """An editor 0.3.0 tree file from {key: (name, props, kids)}."""
    out = {}
    for k, (n, props, kids, *rest) in nodes.items():
        e = {"id": k, "name": n, "title": rest[0] if rest else n, "description": "",
             "properties": props, "display": {"x": 0, "y": 0}}
        if kids is not None:
            e["children" if isinstance(kids, list) else "child"] = kids
        out[k] = e
    doc = {"version": "0.3.0", "scope": "tree", "id": "tid", "title": "T", "description": "",
           "root": root, "properties": {}, "nodes": out, "display": {},
           "custom_nodes": custom or [], **top}
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


# ---- the README's two commands on a fresh machine ------------------------------------------
def test_the_samples_the_tests_read_are_in_the_repository():
    assert SAMPLES.is_relative_to(ROOT) and SAMPLES.parent == DATA
    for f in ("README.md", "LICENSES.md", "editor-0.3.0_tree_all-builtin-nodes.json"):
        assert (SAMPLES / f).is_file(), f
    used = set()
    for t in (ROOT / "tests").glob("*.py"):
        used |= set(__import__("re").findall(r'sample\("([^"]+)"\)', t.read_text()))
    assert used and all((SAMPLES / u).is_file() for u in used)
    assert "shared" not in (ROOT / ".ci" / "run").read_text()


# ---- nothing changes a file's meaning silently ---------------------------------------------
PARALLEL_DECL = [{"version": "0.3.0", "scope": "node", "name": "Parallel", "category": "composite",
                  "title": None, "description": None,
                  "properties": {"successes": 2, "failures": 1}}]


def test_a_declaration_a_builtin_shadows_is_a_warning_everywhere(runner, tmp_path):
    f = tree_file(tmp_path, {"r": ("Parallel", {"successes": 2}, ["a"]),
                             "a": ("Succeeder", {}, None)}, custom=PARALLEL_DECL)
    r = runner.invoke(cli, ["validate", str(f)])
    assert r.exit_code == 0
    assert f"{f}:/custom_nodes/0/name: warning: custom_nodes declares 'Parallel' as a composite " \
           "with properties 'successes', 'failures', but 'Parallel' is b3py's built-in" in r.output
    assert f"{f}:/nodes/r/properties/successes: warning: Parallel has no property 'successes'" \
        in r.output
    assert runner.invoke(cli, ["validate", "--strict", str(f)]).exit_code == 1
    for args in (["show", str(f)], ["tick", str(f)]):
        r = runner.invoke(cli, args)
        assert r.exit_code == 0 and "b3py's built-in" in r.stderr, (args, r.output)
    with pytest.warns(b3py.LoadWarning, match="b3py's built-in"):
        tree = b3py.load(f)
    assert any(p.pointer == "/custom_nodes/0/name" for p in tree.warnings)


def test_own_builtin_declarations_are_not_warned():
    # the shipped trees declare LearningAction/LearningComposite for the editor: that is fine
    from b3py.scenarios.fire import FireScenario
    tree = b3py.load(tree_path("fire-scenario-2.json"), b3py.Registry(FireScenario(2).nodes()))
    assert tree.warnings == []


def test_trials_prints_load_warnings(runner, tmp_path):
    data = json.loads(tree_path("fire-scenario-1.json").read_text())
    node = next(n for n in data["nodes"].values() if n["name"] == "LearningAction")
    node["properties"]["epsilonn"] = 0.1
    f = tmp_path / "t.json"
    f.write_text(json.dumps(data))
    r = runner.invoke(cli, ["trials", str(f), "--scenario", "fire-1", "--trials", "1",
                            "--iterations", "5", "--out", str(tmp_path / "o"), "--no-plot"])
    assert r.exit_code == 0, r.output
    assert "LearningAction has no property 'epsilonn'" in r.stderr


def old_file(tmp_path: Path) -> Path:
    p = tmp_path / "old.json"
    p.write_text(json.dumps({
        "title": "T", "description": "", "root": "r", "properties": {},
        "display": {"camera_x": 0, "camera_y": 0, "camera_z": 1, "x": 0, "y": 0},
        "nodes": {"r": {"id": "r", "name": "RepeatUntilSuccess", "title": "RUS", "description": "",
                        "display": {"x": 208, "y": -80}, "parameters": {"maxLoop": 3},
                        "properties": {}, "child": "f"},
                  "f": {"id": "f", "name": "Failer", "title": "F", "description": "",
                        "display": {"x": 416, "y": 0}, "parameters": {}, "properties": {}}},
        "custom_nodes": [{"name": "X", "title": "X", "category": "action"}]}))
    return p


def test_01x_parameters_are_read_in_the_default_mode(runner, tmp_path):
    f = old_file(tmp_path)
    tree = b3py.load(f)
    assert tree.root.maxLoop == 3
    assert tree.tick(None, b3py.Blackboard()) == b3py.FAILURE  # bounded: 3 failures, then FAILURE
    r = runner.invoke(cli, ["show", str(f)])
    assert "maxLoop=3" in r.stdout
    # compat keeps 0.2.2's reading (parameters ignored) and says so
    with pytest.raises(b3py.LoadError) as e:
        b3py.load(f, compat="behavior3js")
    assert "compat='behavior3js' ignores 0.1.x parameters" in e.value.show()
    # properties win over parameters
    d = json.loads(f.read_text())
    d["nodes"]["r"]["properties"] = {"maxLoop": 2}
    assert b3py.load(d).root.maxLoop == 2


def test_upgrade_writes_an_editor_030_file(runner, tmp_path):
    f = old_file(tmp_path)
    out = tmp_path / "new.json"
    r = runner.invoke(cli, ["upgrade", str(f), "-o", str(out)])
    assert r.exit_code == 0, r.output
    new = json.loads(out.read_text())
    ref = json.loads(sample("editor-0.3.0_tree_orphans-childless-decorator.json").read_text())
    assert list(new) == list(ref)  # the 0.3.0 export's keys, in its order
    assert new["version"] == "0.3.0" and new["scope"] == "tree"
    assert list(new["nodes"]["r"]) == ["id", "name", "title", "description", "properties",
                                       "display", "child"]
    assert new["nodes"]["r"]["properties"] == {"maxLoop": 3}
    assert "parameters" not in new["nodes"]["r"]
    assert new["nodes"]["r"]["display"] == {"x": 204, "y": -84}  # the editor's 12-px grid
    assert new["custom_nodes"][0] == {"version": "0.3.0", "scope": "node", "name": "X",
                                      "title": "X", "category": "action", "properties": {}} or \
        set(new["custom_nodes"][0]) == {"version", "scope", "name", "category", "title",
                                        "properties"}
    assert b3py.schemas.check is not None
    assert not list(b3py.schemas.check(new, "editor-tree-0.3.schema.json", "new.json"))
    # same meaning in both modes now
    for compat in (None, "behavior3js"):
        assert b3py.load(out, compat=compat, warn=False).root.maxLoop == 3
    # upgrading twice gives the same bytes; a 0.3.0 file is refused
    runner.invoke(cli, ["upgrade", str(f), "-o", str(tmp_path / "again.json")])
    assert (tmp_path / "again.json").read_bytes() == out.read_bytes()
    r = runner.invoke(cli, ["upgrade", str(out)])
    assert r.exit_code == 2 and "not an editor 0.1.x tree" in r.output


def test_misspelled_override_is_an_error_with_pointer_and_hint(runner, tmp_path):
    exp = tmp_path / "exp.yaml"
    exp.write_text("scenario: fire-2\ntrials: 1\niterations: 5\n"
                   "overrides:\n  Use extinguisher: {epsilonn: 0.1}\n")
    want = (f"{exp}:/overrides/Use extinguisher/epsilonn: LearningAction 'Use extinguisher' has "
            "no property 'epsilonn'; did you mean 'epsilon'")
    r = runner.invoke(cli, ["trials", str(exp), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and want in r.output
    assert not (tmp_path / "o" / "report.json").exists()
    r = runner.invoke(cli, ["validate", str(exp)])
    assert r.exit_code == 2 and want in r.output
    exp.write_text("scenario: fire-2\noverrides:\n  Use extinguisherr: {epsilon: 0.1}\n")
    r = runner.invoke(cli, ["validate", str(exp)])
    assert r.exit_code == 2 and "/overrides/Use extinguisherr: no node has the title or id" \
        in r.output and "did you mean 'Use extinguisher'" in r.output


def test_paper_row_only_beside_the_papers_experiment(runner, tmp_path):
    r = runner.invoke(cli, ["trials", str(tree_path("fire-scenario-1.json")), "--scenario",
                            "fire-2", "--trials", "2", "--iterations", "30", "--no-plot", "-q",
                            "--out", str(tmp_path / "a")])
    assert r.exit_code == 0, r.output
    assert "| paper |" not in r.stdout
    assert "not the scenario's shipped fire-scenario-2.json" in r.stdout
    assert "2 trials, not the paper's 30" in r.stdout
    rep = json.loads((tmp_path / "a" / "report.json").read_text())
    assert rep["paper"] is None and rep["paper_differences"]
    from b3py import scenarios, trials
    s = trials.Settings(tree=str(tree_path("fire-scenario-2.json")), scenario="fire-2")
    data = json.loads(tree_path("fire-scenario-2.json").read_text())
    assert trials.paper_differences(s, data, scenarios.make("fire-2")) == []
    s.overrides = {"Use extinguisher": {"epsilon": 0.3}}
    changed = trials.apply_overrides(data, s.overrides, "x")
    assert "overrides change it" in trials.paper_differences(s, changed, scenarios.make("fire-2"))[0]


def test_learning_states_keep_json_types(tmp_path):
    la = b3py.LearningAction(id="la", actions=["X", "Y"], state=["blackboard.s"],
                             perform="blackboard.did", epsilon=0.0)
    tree = b3py.BehaviorTree(la)
    bb = b3py.Blackboard()
    for v in (True, 1, 1.0, 2.5, "1", None, False, 0):
        bb.set("s", v)
        tree.tick(None, bb)
    assert len(la.q) == 8, list(la.q)
    b3py.qtable.save(tree, tmp_path / "q.json")
    states = [s["state"] for s in json.loads((tmp_path / "q.json").read_text())["nodes"]["la"]
              ["states"]]
    assert states == [[True], [1], [1.0], [2.5], ["1"], [None], [False], [0]]
    assert [type(s[0]) for s in states[:3]] == [bool, int, float]
    la.q.clear()
    b3py.qtable.load(tree, tmp_path / "q.json")
    assert len(la.q) == 8
    from b3py.learning import plain, state_key
    assert state_key([True]) != state_key([1]) != state_key([1.0])
    assert [plain(k) for k in la.q] == states


def test_reward_written_before_a_choice_is_not_credited_to_it():
    # rule 4: the preempting branch wrote 100 on the channel while no choice ran
    la = b3py.LearningAction(id="la", actions=["X"], reward="blackboard.r", alpha=1.0,
                             epsilon=0.0, perform="blackboard.did")
    tree = b3py.BehaviorTree(la)
    bb = b3py.Blackboard()
    bb.set("r", 100.0)
    tree.tick(None, bb)
    assert la.q[()] == [0.0]  # the choice earned nothing
    assert bb.get("r") == 0


# ---- errors that help, and never a traceback -----------------------------------------------
def test_output_paths_are_checked_before_any_work(runner, tmp_path):
    r = runner.invoke(cli, ["trials", "--scenario", "fire-1", "--trials", "200",
                            "--out", "/proc/nope/out"])
    assert r.exit_code == 2 and "--out /proc/nope/out: cannot write there" in r.output
    assert "Traceback" not in r.output and "trials:" not in r.output  # no trial ran
    r = runner.invoke(cli, ["tick", "--scenario", "fire-1", "--trace", "/proc/nope/t.jsonl"])
    assert r.exit_code == 2 and "--trace /proc/nope/t.jsonl: cannot write there" in r.output
    (tmp_path / "file").write_text("x")
    r = runner.invoke(cli, ["trials", "--scenario", "fire-1", "--out", str(tmp_path / "file")])
    assert r.exit_code == 2


def test_read_only_out_is_refused_first(runner, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):  # root writes anywhere: use a folder the kernel refuses
            target = "/proc/sys/b3py-out"
        else:
            target = str(ro / "out")
        r = runner.invoke(cli, ["trials", "--scenario", "fire-1", "--out", target])
        assert r.exit_code == 2 and "cannot write there" in r.output, r.output
    finally:
        ro.chmod(0o755)


def test_ascii_show_is_ascii_and_a_closed_pipe_is_quiet(tmp_path):
    out = subprocess.run([B3PY, "show", "--ascii", str(tree_path("fire-scenario-2.json"))],
                         capture_output=True, env={**os.environ, "PYTHONIOENCODING": "ascii"})
    assert out.returncode == 0, out.stderr
    out.stdout.decode("ascii")  # nothing but ASCII
    assert b"* Choose a behaviour" in out.stdout and b"alpha=0.3" in out.stdout
    # without --ascii on a cp1252 terminal: escaped, not a UnicodeEncodeError
    out = subprocess.run([B3PY, "show", str(tree_path("fire-scenario-2.json"))],
                         capture_output=True, env={**os.environ, "PYTHONIOENCODING": "cp1252"})
    assert out.returncode == 0 and b"Traceback" not in out.stderr
    for cmd in (f"{B3PY} nodes | head -1", f"{B3PY} tick --scenario fire-1 -n 5000 | head -1"):
        p = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True)
        assert p.returncode == 0 and p.stderr == "", (cmd, p.stderr)


def test_unknown_name_does_not_hide_property_errors(runner):
    f = ROOT / "examples" / "soldier-broken.json"
    r = runner.invoke(cli, ["validate", str(f)])
    assert r.exit_code == 2
    for ptr in ("/nodes/b1/name", "/nodes/b2/properties/maxLoop", "/nodes/b3/properties/maxTime"):
        assert f"{f}:{ptr}: " in r.output, ptr
    with pytest.raises(b3py.LoadError) as e:
        b3py.load(f)
    assert len(e.value.problems) == 3
    # the README shows this output
    readme = (ROOT / "README.md").read_text()
    rel = subprocess.run([B3PY, "validate", "examples/soldier-broken.json"], cwd=ROOT,
                         capture_output=True, text=True).stdout
    assert rel.strip() and rel.strip() in readme


def test_hints_fit_the_caller(runner, tmp_path):
    f = sample("editor-0.3.0_tree_orphans-childless-decorator.json")  # HasAmmo: declared only
    with pytest.raises(b3py.LoadError) as e:
        b3py.load(f)
    py = e.value.show()
    assert "names={'HasAmmo': YourClass}" in py and "declared=True" in py and "--" not in py
    cli_out = runner.invoke(cli, ["tick", str(f)]).output
    assert "--nodes module:attr" in cli_out and "--declared" in cli_out and "names=" not in cli_out
    r = runner.invoke(cli, ["trials", str(f), "--scenario", "fire-1", "--declared", "--trials", "1",
                            "--iterations", "3", "--out", str(tmp_path / "o"), "--no-plot"])
    assert r.exit_code == 0, r.output  # trials has --declared (and --nodes)
    r = runner.invoke(cli, ["trials", str(f), "--scenario", "fire-1", "--out",
                            str(tmp_path / "p")])
    assert r.exit_code == 2 and f"{f}:/nodes/" in r.output and "<data>" not in r.output
    with pytest.raises(b3py.LoadError) as e:
        b3py.load(sample("editor-0.3.0_nodes_custom-node-list.json"))
    assert "b3py.read_node_list()" in e.value.show()
    r = runner.invoke(cli, ["show", str(sample("editor-0.3.0_nodes_custom-node-list.json"))])
    assert "read_node_list" not in r.output


NODE_MODULE = '''
import b3py

class Near(b3py.Condition):
    def tick(self, tick):
        return b3py.SUCCESS

NODES = [Near]
'''


def test_nodes_from_the_current_folder_and_from_a_file(tmp_path, monkeypatch):
    (tmp_path / "mynodes.py").write_text(NODE_MODULE)
    (tmp_path / "broken.py").write_text("raise RuntimeError('boom')\n")
    f = tree_file(tmp_path, {"r": ("Near", {}, None)})
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    for spec in ("mynodes:NODES", "./mynodes.py:NODES", str(tmp_path / "mynodes.py") + ":NODES"):
        p = subprocess.run([B3PY, "tick", str(f), "--nodes", spec], cwd=tmp_path, env=env,
                           capture_output=True, text=True)
        assert p.returncode == 0 and "tick 1: SUCCESS" in p.stdout, (spec, p.stderr)
    p = subprocess.run([B3PY, "validate", str(f), "--nodes", "./broken.py:NODES"], cwd=tmp_path,
                       capture_output=True, text=True, env=env)
    assert p.returncode == 2 and "RuntimeError: boom" in p.stderr and "Traceback" not in p.stderr


def test_repeats_are_grouped_and_counted(runner, tmp_path):
    nodes = {"r": ("Sequence", {}, [f"n{i}" for i in range(40)])}
    for i in range(40):
        nodes[f"n{i}"] = (["Log", "Say", "Wait2"][i % 3], {}, None)
    nodes["o"] = ("Failer", {}, None, "Orphan failer")
    f = tree_file(tmp_path, nodes)
    r = runner.invoke(cli, ["validate", str(f)])
    lines = r.output.splitlines()
    assert r.exit_code == 2
    assert len(lines) < 10, r.output
    assert "3 unknown node names in 40 places: Log ×14, Say ×13, Wait2 ×13" in r.output
    assert "(and 13 more places)" in r.output
    assert "'Failer' node 'Orphan failer' is not reachable" in r.output
    assert lines[-1] == "40 errors, 1 warning in 1 file"


def test_show_draws_nodes_nobody_declared(runner, tmp_path):
    f = tree_file(tmp_path, {"r": ("MySelector", {}, ["a", "b"]), "a": ("Guard", {}, "c"),
                             "b": ("Walk", {"speed": 2}, None), "c": ("Succeeder", {}, None)})
    r = runner.invoke(cli, ["show", str(f)])
    assert r.exit_code == 0, r.output
    assert "└── MySelector  [MySelector]" in r.stdout and "Guard" in r.stdout
    assert "drawn as a composite" in r.stderr and "drawn as a decorator" in r.stderr


def test_commands_say_what_a_file_is(runner, tmp_path):
    runner.invoke(cli, ["trials", "--scenario", "fire-1", "--trials", "1", "--iterations", "5",
                        "--out", str(tmp_path / "o"), "--no-plot"])
    qt = tmp_path / "o" / "qtables" / "trial-000.json"
    rep = tmp_path / "o" / "report.json"
    exp = ROOT / "examples" / "experiment-fire-2.yaml"
    for f, what in ((qt, "a b3py Q-table file"), (rep, "a b3py trials report"),
                    (exp, "a b3py experiment file")):
        r = runner.invoke(cli, ["show", str(f)])
        assert r.exit_code == 2 and f"this is {what}, not a Behavior3 tree" in r.output, r.output
        assert len(r.output.splitlines()) == 1
    r = runner.invoke(cli, ["qtable", "show", str(tree_path("fire-scenario-2.json"))])
    assert r.exit_code == 2 and "this is a Behavior3 tree" in r.output and "b3py show" in r.output
    r = runner.invoke(cli, ["qtable", "show", str(rep)])
    assert r.exit_code == 2 and "this is a b3py trials report, not a Q-table" in r.output


# ---- nothing lost, nothing left inconsistent ----------------------------------------------
def test_out_folder_holds_exactly_one_run(runner, tmp_path):
    out = tmp_path / "o"
    base = ["trials", "--scenario", "fire-1", "--iterations", "5", "--no-plot", "-q",
            "--out", str(out)]
    assert runner.invoke(cli, [*base, "--trials", "6"]).exit_code == 0
    assert len(list((out / "qtables").iterdir())) == 6
    (out / "notes.txt").write_text("mine")  # a file of the user's inside
    assert runner.invoke(cli, [*base, "--trials", "2"]).exit_code == 0
    assert sorted(p.name for p in (out / "qtables").iterdir()) == ["trial-000.json",
                                                                   "trial-001.json"]
    assert (out / "notes.txt").read_text() == "mine"
    # a folder b3py did not write is refused unless --force; --force keeps the foreign files
    foreign = tmp_path / "f"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("x")
    r = runner.invoke(cli, [*base[:-1], str(foreign), "--trials", "1"])
    assert r.exit_code == 2 and "not written by b3py (thesis.tex)" in r.output
    r = runner.invoke(cli, [*base[:-1], str(foreign), "--trials", "1", "--force"])
    assert r.exit_code == 0 and (foreign / "thesis.tex").exists()


def test_a_second_run_into_the_same_out_is_refused(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (out / ".b3py-lock").write_text(str(holder.pid))
        (out / ".b3py-run.json").write_text('{"files": []}')
        p = subprocess.run([B3PY, "trials", "--scenario", "fire-1", "--out", str(out)],
                           capture_output=True, text=True)
        assert p.returncode == 2 and f"another b3py run (process {holder.pid})" in p.stderr
    finally:
        holder.kill()
        holder.wait()
    # the holder is gone: its lock is stale and the run proceeds
    p = subprocess.run([B3PY, "trials", "--scenario", "fire-1", "--trials", "1", "--iterations",
                        "5", "--no-plot", "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert not (out / ".b3py-lock").exists()


def test_stale_temp_files_are_cleaned_and_modes_kept(tmp_path):
    from b3py.atomic import write_json
    target = tmp_path / "q.json"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".q.json.b3py-tmp-{dead.pid}-abc123"
    stale.write_text("half")
    other = tmp_path / ".other.json.b3py-tmp-1-abc"  # another file's: untouched
    other.write_text("x")
    old = os.umask(0o022)
    try:
        write_json(target, {"a": 1})
        assert stat.S_IMODE(target.stat().st_mode) == 0o644
        target.chmod(0o640)
        write_json(target, {"a": 2})
        assert stat.S_IMODE(target.stat().st_mode) == 0o640
    finally:
        os.umask(old)
    assert not stale.exists() and other.exists()
    assert json.loads(target.read_text()) == {"a": 2}


def test_same_seed_same_report_files(runner, tmp_path):
    pytest.importorskip("matplotlib")
    args = ["trials", "--scenario", "fire-2", "--trials", "3", "--iterations", "60", "-q"]
    assert runner.invoke(cli, [*args, "--out", str(tmp_path / "a")]).exit_code == 0
    assert runner.invoke(cli, [*args, "--out", str(tmp_path / "b"), "-j", "2"]).exit_code == 0
    for f in ("curves.svg", "curves.png", "curves.csv", "report.md", "qtables/trial-002.json"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f
    a, b = (json.loads((tmp_path / x / "report.json").read_text()) for x in "ab")
    assert set(a["measured"]) == {"cpu_seconds", "wall_seconds"}
    a.pop("measured"), b.pop("measured")
    a["settings"].pop("jobs"), b["settings"].pop("jobs")
    assert a == b


# ---- things a user expects to be there ------------------------------------------------------
def test_tick_real_trees(runner, tmp_path):
    r = runner.invoke(cli, ["tick", "--scenario", "fire-2", "--ticks", "4"])
    assert r.exit_code == 0 and r.stdout.count("tick ") == 4, r.output
    f = tree_file(tmp_path, {"r": ("Sequence", {}, ["a", "b"]), "a": ("Near", {}, None),
                             "b": ("Say", {}, None)})
    mod = tmp_path / "nodes.py"
    mod.write_text('''
import b3py
class Near(b3py.Condition):
    def tick(self, tick):
        return b3py.SUCCESS if tick.target["distance"] < 5 else b3py.FAILURE
class Say(b3py.Action):
    def tick(self, tick):
        return b3py.SUCCESS if tick.blackboard.get("mood") == "happy" else b3py.FAILURE
NODES = [Near, Say]
''')
    (tmp_path / "near.json").write_text('{"distance": 2}')
    (tmp_path / "far.json").write_text('{"distance": 9}')
    (tmp_path / "bb.json").write_text('{"mood": "happy"}')
    base = ["tick", str(f), "--nodes", f"{mod}:NODES"]
    assert "SUCCESS" in runner.invoke(cli, [*base, "--target", str(tmp_path / "near.json"),
                                            "--blackboard", str(tmp_path / "bb.json")]).stdout
    assert "FAILURE" in runner.invoke(cli, [*base, "--target", str(tmp_path / "far.json"),
                                            "--blackboard", str(tmp_path / "bb.json")]).stdout
    assert "FAILURE" in runner.invoke(cli, [*base, "--target", str(tmp_path / "near.json")]).stdout
    (tmp_path / "list.json").write_text("[1]")
    r = runner.invoke(cli, [*base, "--target", str(tmp_path / "list.json")])
    assert r.exit_code == 2 and "--target must be a JSON object" in r.output


def test_progress_outside_a_terminal(tmp_path):
    p = subprocess.run([B3PY, "trials", "--scenario", "fire-1", "--trials", "20", "--iterations",
                        "5", "--no-plot", "--out", str(tmp_path / "a")], capture_output=True,
                       text=True)
    assert p.returncode == 0 and "trials: 2/20 done" in p.stderr and "trials: 20/20 done" in p.stderr
    p = subprocess.run([B3PY, "trials", "--scenario", "fire-1", "--trials", "20", "--iterations",
                        "5", "--no-plot", "-q", "--out", str(tmp_path / "b")], capture_output=True,
                       text=True)
    assert p.returncode == 0 and p.stderr == ""


def test_qtable_commands_speak_titles(runner, tmp_path):
    out = tmp_path / "o"
    runner.invoke(cli, ["trials", "--scenario", "fire-2", "--trials", "2", "--iterations", "80",
                        "--out", str(out), "--no-plot", "-q"])
    q0, q1 = out / "qtables" / "trial-000.json", out / "qtables" / "trial-001.json"
    r = runner.invoke(cli, ["qtable", "show", str(q0)])
    assert "Choose a behaviour  (LearningComposite" in r.stdout
    assert "Save victim" in r.stdout and "Change room" in r.stdout  # child titles, not ids
    assert "has_victim=true, has_fire=false" in r.stdout and "fire_type=1" in r.stdout
    r = runner.invoke(cli, ["qtable", "diff", str(q0), str(q1)])
    assert r.exit_code == 1 and "Use extinguisher  (LearningAction" in r.stdout
    assert "[fire_type=" in r.stdout
    nid = next(k for k, v in json.loads(q0.read_text())["nodes"].items()
               if v["title"] == "Use extinguisher")
    for sel in ("Use extinguisher", nid[:6]):
        r = runner.invoke(cli, ["qtable", "reset", str(q0), "--node", sel])
        assert r.exit_code == 0 and f"Use extinguisher ({nid})" in r.stdout, r.output
    r = runner.invoke(cli, ["qtable", "reset", str(q0), "--node", "Nope"])
    assert r.exit_code == 2 and "'Choose a behaviour'" in r.output


def test_no_plot_title_and_band(runner, tmp_path):
    pytest.importorskip("matplotlib")
    r = runner.invoke(cli, ["trials", "--scenario", "fire-1", "--trials", "3", "--iterations",
                            "40", "--seed", "7", "--no-plot", "-q", "--out", str(tmp_path / "a")])
    assert r.exit_code == 0 and "curves.png" not in r.stdout
    assert not (tmp_path / "a" / "curves.png").exists() and not (tmp_path / "a" / "curves.svg").exists()
    rep = json.loads((tmp_path / "a" / "report.json").read_text())
    band = rep["curves"]["learning"]["Use extinguisher"]["band"]
    assert len(band["p25"]) == 40 and all(lo <= hi for lo, hi in zip(band["p25"], band["p75"])
                                          if lo is not None and hi is not None)
    from b3py.report import plot_title
    assert plot_title(rep) == ("fire-1: 3 trials × 40 iterations, seed 7 (band: 25–75 % of "
                               "trials)")


def test_report_band_percentiles_are_numpys_bit_for_bit():
    import numpy as np
    from b3py.report import percentiles
    rng = np.random.default_rng(0)
    for n in range(1, 45):
        for k in range(12):  # continuous values and many ties
            m = rng.random((n, 5)) if k % 3 else rng.integers(0, 3, (n, 5)) / 3
            for qs in ((25, 75), (0, 50, 100), (33.3, 66.7)):
                assert np.array_equal(percentiles(m, qs), np.percentile(m, qs, axis=0)), (n, qs)


def test_example_experiment_ships_and_docs_cite_only_repository_files():
    import re
    exp = ROOT / "examples" / "experiment-fire-2.yaml"
    assert exp.is_file() and "trials examples/experiment-fire-2.yaml" in (ROOT / "README.md").read_text()
    missing = []
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        text = doc.read_text()
        # nothing cites the development folder of shared inputs beside the repository (an
        # upstream repository's own webview/shared/ path, quoted in a spec copy, is another
        # thing): the docs, like the tests, use only what the repository holds
        assert not re.search(r"(?<![\w/])shared/", text), doc
        for link in re.findall(r"\]\(([^)#\s]+)\)", text):
            if "://" not in link and not (doc.parent / link).exists():
                missing.append((doc.name, link))
        if doc.parent.name == "spec":  # copies of the specs: they cite upstream sources
            continue
        for path in re.findall(r"`([\w./-]+\.(?:json|yaml|py|md))`", text):
            candidates = [ROOT / path, doc.parent / path, ROOT / "trees" / path,
                          ROOT / "examples" / path]
            generated = path.startswith(("out/", "qtables")) or "trial-" in path or \
                path in {"report.json", "report.md", "curves.csv", "soldier-out.json",
                         "qtables.json", "nodes.json", "tree.json", "old.json", "new.json",
                         "experiment.yaml", "b3py-nodes.json", ".b3py-run.json",
                         "sweep.md", "sweep.json", "best.yaml", "sweep.yaml"}
            if not generated and not any(c.exists() for c in candidates):
                missing.append((doc.name, path))
    assert not missing, missing


def test_load_warning_is_a_python_warning_once_per_problem(tmp_path):
    f = tree_file(tmp_path, {"r": ("Wait", {"milisecond": 5}, None)})
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        tree = b3py.load(f)
    assert [str(x.message) for x in w] == [
        f"{f}:/nodes/r/properties/milisecond: warning: Wait has no property 'milisecond': nothing "
        "reads it (its properties: milliseconds)"]
    assert len(tree.warnings) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        b3py.load(f, warn=False)
