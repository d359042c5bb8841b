"""The command line, through click's CliRunner: exit codes, messages, files written."""

from __future__ import annotations

import json

import pytest
from b3py.cli.main import cli
from b3py.trees import tree_path
from click.testing import CliRunner
from helpers import sample

import b3py


@pytest.fixture
def runner():
    return CliRunner()


def test_version_and_help(runner):
    r = runner.invoke(cli, ["--version"])
    assert r.exit_code == 0 and b3py.__version__ in r.output
    r = runner.invoke(cli, ["--help"])
    for cmd in ("validate", "show", "nodes", "tick", "trials", "qtable"):
        assert cmd in r.output
    for cmd in ("validate", "show", "nodes", "tick", "trials"):
        assert "Example" in runner.invoke(cli, [cmd, "--help"]).output


def test_validate_clean_warnings_errors(runner):
    r = runner.invoke(cli, ["validate", str(sample("editor-0.3.0_tree_empty.json"))])
    assert r.exit_code == 0 and "ok (editor-0.3 tree)" in r.output
    warn = str(sample("editor-0.3.0_tree_mouse-connected.json"))
    assert runner.invoke(cli, ["validate", warn]).exit_code == 0
    r = runner.invoke(cli, ["validate", "--strict", warn])
    assert r.exit_code == 1 and "not reachable" in r.output
    bad = str(sample("editor-0.3.0_tree_orphans-childless-decorator.json"))
    r = runner.invoke(cli, ["validate", bad])
    assert r.exit_code == 2 and f"{bad}:/nodes/" in r.output and "HasAmmo" in r.output
    assert runner.invoke(cli, ["validate", "--declared", bad]).exit_code == 0


def test_validate_json_format(runner, tmp_path):
    p = tmp_path / "t.json"
    p.write_text('{"root": "a", "nodes": {"a": {"id": "a", "name": "Sequnce"}}}')
    r = runner.invoke(cli, ["validate", "--format", "json", str(p)])
    assert r.exit_code == 2
    rows = json.loads(r.output)
    assert rows[0]["errors"][0]["pointer"] == "/nodes/a/name"
    assert "did you mean 'Sequence'" in rows[0]["errors"][0]["message"]


def test_validate_invalid_json_no_traceback(runner, tmp_path):
    p = tmp_path / "t.json"
    p.write_text("{")
    r = runner.invoke(cli, ["validate", str(p)])
    assert r.exit_code == 2 and "invalid JSON at line 1" in r.output
    assert "Traceback" not in r.output


def test_show_text_and_dot(runner):
    r = runner.invoke(cli, ["show", str(sample("editor-0.3.0_tree_all-builtin-nodes.json"))])
    assert r.exit_code == 0
    assert "Pause 250 ms" in r.output and "Repeat 4x" in r.output  # templates filled
    r = runner.invoke(cli, ["show", str(sample("editor-0.3.0_project_3-trees-subtree.json"))])
    assert "Flee" in r.output and "Run away at 2.5 m/s" in r.output  # subtree expanded
    r = runner.invoke(cli, ["show", str(tree_path("fire-scenario-2.json"))])
    assert r.output.count("◆") == 2  # learning nodes marked
    r = runner.invoke(cli, ["show", "--format", "dot", str(tree_path("fire-scenario-1.json"))])
    assert r.output.startswith("digraph") and "->" in r.output


def test_show_draws_a_node_whose_unknown_name_holds_a_nul(runner, tmp_path):
    """Found by the fuzz test: a stand-in class was named after the node, and type() refuses
    a NUL in a class name (a ValueError traceback)."""
    f = tmp_path / "t.json"
    f.write_text(json.dumps({"root": "a", "nodes": {
        "a": {"id": "a", "name": "Sequence", "children": ["b"]},
        "b": {"id": "b", "name": "My\u0000Action"}}}))
    r = runner.invoke(cli, ["show", str(f)])
    assert r.exit_code == 0, r.output
    assert "unknown node name 'My\\x00Action'" in r.output
    assert r.exception is None


def test_nodes_table_and_editor_export(runner, tmp_path):
    r = runner.invoke(cli, ["nodes"])
    assert "LearningAction" in r.output and "maxLoop" in r.output
    r = runner.invoke(cli, ["nodes", "--format", "editor"])
    data = json.loads(r.output)
    names = [d["name"] for d in data]
    assert "LearningComposite" in names and "Sequence" not in names
    la = next(d for d in data if d["name"] == "LearningAction")
    assert la["category"] == "action" and la["properties"]["epsilon"] == 0.1
    p = tmp_path / "nodes.json"
    p.write_text(r.output)
    assert b3py.read_node_list(p)[0]["scope"] == "node"  # reads back as a node list


def test_tick_with_trace(runner, tmp_path):
    trace = tmp_path / "t.jsonl"
    r = runner.invoke(cli, ["tick", str(sample("editor-0.3.0_tree_all-builtin-nodes.json")),
                            "--ticks", "3", "--trace", str(trace), "--clock-step", "100"])
    assert r.exit_code == 0 and r.stdout.splitlines()[0] == "tick 1: SUCCESS"
    lines = [json.loads(x) for x in trace.read_text().splitlines()]
    assert lines[0]["format"] == "b3py-trace"  # the header, then one line per tick
    assert len(lines) == 4 and lines[1]["events"][0][0] == "enter"
    from b3py import schemas
    for rec in lines:
        assert not list(schemas.check(rec, "trace.schema.json", "t"))


def test_tick_unknown_node_is_exit_2_with_hint(runner):
    r = runner.invoke(cli, ["tick", str(sample("editor-0.3.0_tree_orphans-childless-decorator.json"))])
    assert r.exit_code == 2 and "--declared" in r.output


def test_trials_writes_report_and_is_reproducible(runner, tmp_path):
    args = ["trials", str(tree_path("fire-scenario-1.json")), "--scenario", "fire-1",
            "--trials", "4", "--iterations", "150", "--seed", "3", "--baseline", "random"]
    r1 = runner.invoke(cli, [*args, "--out", str(tmp_path / "a")])
    assert r1.exit_code == 0, r1.output
    r2 = runner.invoke(cli, [*args, "--out", str(tmp_path / "b"), "--jobs", "2"])
    assert r2.exit_code == 0, r2.output
    a = json.loads((tmp_path / "a" / "report.json").read_text())
    b = json.loads((tmp_path / "b" / "report.json").read_text())
    for key in ("mean", "per_trial", "policies", "curves"):
        assert a[key] == b[key], key
    assert a["mean"]["learning"] == {"save victim": 1.0, "use extinguisher": 1.0,
                                     "change room": 1.0}
    from b3py import schemas
    assert not list(schemas.check(a, "report.schema.json", "report.json"))
    assert "| b3py | 1.000 | 1.000 | 1.000 |" in r1.output
    assert (tmp_path / "a" / "curves.csv").read_text().startswith("arm,node,iteration")
    assert len(list((tmp_path / "a" / "qtables").glob("*.json"))) == 4


def test_trials_experiment_yaml(runner, tmp_path):
    exp = tmp_path / "exp.yaml"
    exp.write_text("scenario: fire-2\ntrials: 2\niterations: 50\nseed: 1\nout: rep\n"
                   "overrides:\n  Use extinguisher:\n    epsilon: 0.2\n")
    r = runner.invoke(cli, ["trials", str(exp)])
    assert r.exit_code == 0, r.output
    rep = json.loads((tmp_path / "rep" / "report.json").read_text())
    assert rep["settings"]["overrides"] == {"Use extinguisher": {"epsilon": 0.2}}
    assert rep["settings"]["trials"] == 2


@pytest.mark.parametrize("text,needle", [
    ("scenario: fire-2\ntrails: 3\n", "unexpected key 'trails' (did you mean 'trials'?)"),
    ("scenario: fire-2\ntrials: -1\n", "/trials: must be ≥ 1"),
    ("scenario: fire-2\noverrides:\n  Nope:\n    epsilon: 0.1\n",
     "/overrides/Nope: no node has the title or id 'Nope'"),
    ("scenario: fire-2\noverrides:\n  Use extinguisher:\n    epsilon: 7\n", "epsilon"),
    ("scenario: fire-9\n", "did you mean"),
    ("scenario: [unclosed\n", "invalid YAML at line"),
])
def test_trials_bad_experiment(runner, tmp_path, text, needle):
    exp = tmp_path / "exp.yaml"
    exp.write_text(text)
    r = runner.invoke(cli, ["trials", str(exp)])
    assert r.exit_code == 2, r.output
    assert needle in r.output


def test_qtable_commands(runner, tmp_path):
    out = tmp_path / "o"
    runner.invoke(cli, ["trials", "--scenario", "fire-1", "--trials", "2", "--iterations", "120",
                        "--out", str(out)])
    q0, q1 = out / "qtables" / "trial-000.json", out / "qtables" / "trial-001.json"
    r = runner.invoke(cli, ["qtable", "show", str(q0)])
    assert r.exit_code == 0 and "Use extinguisher" in r.output and "*" in r.output
    assert runner.invoke(cli, ["qtable", "diff", str(q0), str(q0)]).output.strip() == "same"
    r = runner.invoke(cli, ["qtable", "diff", str(q0), str(q1)])
    assert r.exit_code == 1
    r = runner.invoke(cli, ["qtable", "reset", str(q0)])
    assert r.exit_code == 0 and "reset 1 node" in r.output
    assert "(empty)" in runner.invoke(cli, ["qtable", "show", str(q0)]).output
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "b3py-qtable"')
    r = runner.invoke(cli, ["qtable", "show", str(bad)])
    assert r.exit_code == 2 and "invalid JSON" in r.output


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_stops_cleanly_and_keeps_finished_trials(tmp_path, jobs):
    import os
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "o"
    code = ("import sys; from b3py.cli.main import main; sys.argv = ['b3py', 'trials', "
            f"'--scenario', 'fire-2', '--trials', '100000', '--jobs', '{jobs}', "
            f"'--out', {str(out)!r}]; main()")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env={**os.environ}, cwd=tmp_path,
                         start_new_session=True)
    ready = p.stderr.readline()  # the run has started (not Python's start-up)
    assert ready.startswith("trials: 0/"), ready
    time.sleep(1.0)  # trials take milliseconds: some finish, even on a busy machine
    os.killpg(p.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted" in stderr
    rep = json.loads((out / "report.json").read_text())
    assert rep["interrupted"] is True and rep["trials_done"] > 0
    assert len(list((out / "qtables").glob("*.json"))) == rep["trials_done"]


def test_tick_saves_and_reloads_q_tables(runner, tmp_path):
    tree = b3py.BehaviorTree(b3py.LearningAction(id="la", actions=["L", "R"], epsilon=0.5),
                             properties={"qtable": "brain.json"})
    path = tmp_path / "t.json"
    b3py.save(tree, path)
    r = runner.invoke(cli, ["tick", str(path), "--ticks", "5"])
    assert r.exit_code == 0 and "saved Q-tables" in r.output
    first = b3py.qtable.read(tmp_path / "brain.json")["nodes"]["la"]["decisions"]
    runner.invoke(cli, ["tick", str(path), "--ticks", "5"])
    assert b3py.qtable.read(tmp_path / "brain.json")["nodes"]["la"]["decisions"] == first + 5


def test_nodes_describes_one_node(runner):
    r = runner.invoke(cli, ["nodes", "LearningAction"])
    assert r.exit_code == 0
    assert "epsilon = 0.1  (a number, ≥ 0, ≤ 1)" in r.output
    r = runner.invoke(cli, ["nodes", "Repeatr"])
    assert r.exit_code == 2 and "did you mean 'Repeater'" in r.output


def test_a_node_can_keep_its_own_q_table_file(runner, tmp_path):
    own = b3py.LearningAction(id="own", actions=["L", "R"], epsilon=0.5, qtable="own.json")
    shared = b3py.LearningAction(id="shared", actions=["U", "D"], epsilon=0.5)
    tree = b3py.BehaviorTree(b3py.Sequence([own, shared]), properties={"qtable": "tree.json"})
    path = tmp_path / "t.json"
    b3py.save(tree, path)
    r = runner.invoke(cli, ["tick", str(path), "--ticks", "4"])
    assert r.exit_code == 0, r.output
    assert list(b3py.qtable.read(tmp_path / "own.json")["nodes"]) == ["own"]
    assert list(b3py.qtable.read(tmp_path / "tree.json")["nodes"]) == ["shared"]
    again = b3py.load(path)
    assert {n.id: n.decisions for n in b3py.learning.learning_nodes(again)} == \
        {"own": 4, "shared": 4}


def test_validate_knows_b3py_own_formats(runner, tmp_path):
    out = tmp_path / "o"
    runner.invoke(cli, ["trials", "--scenario", "fire-1", "--trials", "1", "--iterations", "50",
                        "--out", str(out)])
    r = runner.invoke(cli, ["validate", str(out / "report.json"),
                            str(out / "qtables" / "trial-000.json")])
    assert r.exit_code == 0 and "ok (b3py report)" in r.output and "ok (b3py Q-table)" in r.output
    exp = tmp_path / "e.yaml"
    exp.write_text("scenario: fire-1\ntrials: zero\n")
    r = runner.invoke(cli, ["validate", str(exp)])
    assert r.exit_code == 2 and f"{exp}:/trials: expected integer" in r.output


def test_the_command_gives_numpy_one_blas_thread_unless_the_user_chose():
    import os
    import subprocess
    import sys
    code = ("import os, sys; sys.argv = ['b3py', '--help']\n"
            "from b3py._entry import main\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "import numpy\nprint('threads', os.environ.get('OPENBLAS_NUM_THREADS'))")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.splitlines()[-1] == "threads 1", out.stderr
    out = subprocess.run([sys.executable, "-c", code], env={**env, "OPENBLAS_NUM_THREADS": "2"},
                         capture_output=True, text=True)
    assert out.stdout.splitlines()[-1] == "threads 2", out.stderr
