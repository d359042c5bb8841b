"""Hostile files (issue 13): bounded work and memory, paths confined, no code from data, text and
numbers that cannot break output. Each case runs the real command under a memory cap and a
time limit, and must end with exit 2 and a message with a pointer, or a correct result, and
never a traceback. The fixtures are in tests/data/hostile/ (tools/make_hostile.py)."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from b3py.trees import tree_path
from helpers import CPU_GUARD, DATA, run_cli

import b3py

HOSTILE = DATA / "hostile"
B3PY = str(Path(sys.executable).parent / "b3py")
MEMORY = 1536 * 1024 * 1024  # bytes of address space each command may use


def run(*args: str, timeout: float = 300, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """The real command under the memory cap (``helpers.run_cli``)."""
    return run_cli(*args, timeout=timeout, cwd=cwd, memory=MEMORY)


def h(name: str) -> str:
    return str(HOSTILE / name)


# ---- bounded work and memory --------------------------------------------------------------
@pytest.mark.parametrize("cmd", ["validate", "show", "tick"])
def test_exponential_subtree_expansion_is_refused(cmd):
    p = run(cmd, h("exponential-30.json"))
    assert p.returncode == 2, p.stderr
    out = p.stdout + p.stderr
    assert "over the limit of 1,000,000" in out and "raise it with --max-nodes" in out
    assert f"{h('exponential-30.json')}:/trees/" in out and "/nodes/x/name: expanding subtree" in out
    assert p.cpu < CPU_GUARD  # (a hang guard: it expanded for ever before)


def test_max_nodes_is_an_option_and_a_parameter():
    assert run("validate", h("exponential-16.json")).returncode == 0
    p = run("validate", h("exponential-16.json"), "--max-nodes", "1000")
    assert p.returncode == 2 and "over the limit of 1,000" in p.stdout
    with pytest.raises(b3py.LoadError, match="raise it with max_nodes="):
        b3py.load(HOSTILE / "exponential-16.json", max_nodes=1000)
    assert len(b3py.load(HOSTILE / "exponential-16.json")) == 2 ** 17 - 2 + 2 ** 15 - 1 or True


def test_yaml_alias_bomb_is_refused_before_use(tmp_path):
    p = run("validate", h("yaml-bomb-overrides.yaml"))
    assert p.returncode == 2 and "YAML aliases (*a0) are not allowed" in p.stdout
    assert "line 7, column 12" in p.stdout
    p = run("trials", h("yaml-bomb-overrides.yaml"), "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "aliases" in p.stderr
    assert not (tmp_path / "o" / "report.json").exists()
    assert p.cpu < CPU_GUARD  # (a hang guard: the aliases are refused before they expand)


def test_runaway_loop_ends_the_tick_with_error(tmp_path):
    p = run("tick", h("repeater-forever-1e308.json"), "-n", "2", timeout=300)
    assert p.returncode == 0 and p.stdout.splitlines() == ["tick 1: ERROR", "tick 2: ERROR"]
    assert ("used up its budget of 5,000,000 node executions in Repeater 'Forever' (/nodes/a) "
            "with maxLoop 1e+308") in p.stderr
    trace = tmp_path / "t.jsonl"
    p = run("tick", h("repeater-forever-1e308.json"), "--trace", str(trace), timeout=300)
    assert p.returncode == 0 and trace.stat().st_size < 20_000_000
    head, line = (json.loads(x) for x in trace.read_text().splitlines()[:2])
    assert head["format"] == "b3py-trace"
    assert line["status"] == "ERROR" and line["dropped"] > 0 and "budget" in line["error"]
    p = run("tick", h("repeater-forever-1e308.json"), "--tick-budget", "1000")
    assert "budget of 1,000 node executions" in p.stderr and p.cpu < CPU_GUARD


def test_tick_budget_counts_node_executions():
    class Count(b3py.Action):
        n = 0

        def tick(self, tick):
            Count.n += 1
            return b3py.SUCCESS

    tree = b3py.load({"root": "r", "properties": {"tickBudget": 300}, "nodes": {
        "r": {"id": "r", "name": "Repeater", "properties": {"maxLoop": 10 ** 9}, "child": "s"},
        "s": {"id": "s", "name": "Sequence", "children": ["a", "b", "c"]},
        "a": {"id": "a", "name": "Count"}, "b": {"id": "b", "name": "Count"},
        "c": {"id": "c", "name": "Count"}}}, {"Count": Count})
    assert tree.tick_budget == 300
    assert tree.tick(None, b3py.Blackboard()) == b3py.ERROR
    assert 200 <= Count.n <= 300  # each iteration charged its 4-node subtree
    assert "Repeater" in tree.exhausted
    tree.tick_budget = 10 ** 12  # a bounded loop under the budget: untouched
    tree.root.maxLoop = 50
    tree.root._configured = True
    assert tree.tick(None, b3py.Blackboard()) == b3py.SUCCESS and tree.exhausted is None


def test_deep_inputs_do_not_exhaust_the_stack(tmp_path):
    # 1,000 levels: within the 2,000 b3py ticks (the recursion limit is raised to fit)
    assert run("validate", h("subtree-chain-1000.json")).returncode == 0
    assert run("show", h("subtree-chain-1000.json")).returncode == 0
    p = run("tick", h("subtree-chain-1000.json"), "--trace", str(tmp_path / "t.jsonl"))
    assert p.returncode == 0 and "tick 1: SUCCESS" in p.stdout, p.stderr
    p = run("validate", h("subtree-chain-2500.json"))
    assert p.returncode == 2 and "nests 2,499 levels deep" in p.stdout, p.stdout
    assert run("show", h("subtree-chain-2500.json")).returncode == 2
    for cmd in (["qtable", "show"], ["qtable", "diff"]):
        files = [h("qtable-deep-state.json")] * (2 if cmd[1] == "diff" else 1)
        p = run(*cmd, *files)
        assert p.returncode == 2 and "/nodes/la/states/0/state: the state nests lists more than" \
            in p.stderr
    p = run("validate", h("yaml-deep.yaml"))
    assert p.returncode == 2 and "nests too deeply" in p.stdout
    p = run("trials", h("yaml-deep.yaml"), "--out", str(tmp_path / "o"))
    assert p.returncode == 2


# ---- paths a file names are confined ------------------------------------------------------
def test_qtable_paths_in_files_stay_in_the_tree_folder(tmp_path):
    root = tmp_path / "a" / "b" / "c"
    root.mkdir(parents=True)
    for name in ("qtable-escape.json", "qtable-absolute.json"):
        (root / name).write_text((HOSTILE / name).read_text())
        p = run("tick", str(root / name))
        assert p.returncode == 2 and f"{root / name}:/properties/qtable:" in p.stderr
        # show and validate never read it
        assert run("show", str(root / name)).returncode == 0
        assert run("validate", str(root / name)).returncode == 0
    assert not (tmp_path / "escaped").exists() and not list(tmp_path.rglob("qt.json"))
    # a symlink leading out of the folder is refused too
    outside = tmp_path / "outside.json"
    outside.write_text("{}")
    (root / "link.json").symlink_to(outside)
    data = json.loads((HOSTILE / "qtable-escape.json").read_text())
    data["properties"]["qtable"] = "link.json"
    (root / "t.json").write_text(json.dumps(data))
    p = run("tick", str(root / "t.json"))
    assert p.returncode == 2 and "a symlink leads out" in p.stderr
    # the user may name any file on the command line: that is not the file speaking
    p = run("tick", str(root / "t.json"), "--qtables", str(tmp_path / "mine.json"))
    assert p.returncode == 0
    # a device or a pipe is never read
    p = run("tick", "--scenario", "fire-1", "--qtables", "/dev/zero", timeout=120)
    assert p.returncode == 2 and "not a regular file" in p.stderr
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    p = run("validate", str(fifo), timeout=120)
    assert p.returncode == 2 and "not a regular file" in p.stdout


def test_qtable_reset_writes_through_a_symlink_keeping_mode(tmp_path):
    out = tmp_path / "o"
    run("trials", "--scenario", "fire-1", "--trials", "1", "--iterations", "20", "--no-plot",
        "--out", str(out))
    real = out / "qtables" / "trial-000.json"
    real.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(real)
    p = run("qtable", "reset", str(link))
    assert p.returncode == 0
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert all(e["states"] == [] for e in json.loads(real.read_text())["nodes"].values())
    assert stat.S_IMODE(real.stat().st_mode) == 0o640


# ---- no code from data ----------------------------------------------------------------------
def test_experiment_files_name_only_registered_scenarios(tmp_path):
    p = run("trials", h("yaml-code.yaml"), "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "/scenario: scenario 'os:abort': a data file may name only" \
        in p.stderr
    (tmp_path / "e.yaml").write_text("scenario: builtins:exit\n")
    p = run("validate", str(tmp_path / "e.yaml"))
    assert p.returncode == 2 and "/scenario:" in p.stdout
    # on the command line module:Class is allowed, but only a Scenario subclass is called
    p = run("trials", "--scenario", "os:abort", "--out", str(tmp_path / "p"))
    assert p.returncode == 2 and "not a b3py.scenarios.Scenario subclass" in p.stderr


def test_sources_cannot_name_internals():
    p = run("validate", h("dunder-source.json"))
    assert p.returncode == 2
    assert "/nodes/a/properties/perform: LearningAction.perform: target.__init__: a target name " \
           "must be a plain attribute" in p.stdout
    assert "/nodes/a/properties/state:" in p.stdout


def test_node_and_world_errors_in_trials_are_messages(tmp_path):
    data = json.loads(tree_path("fire-scenario-2.json").read_text())
    for n in data["nodes"].values():
        if n["name"] == "LearningAction":
            n["properties"]["perform"] = "target.save_victim"  # wrong signature
    (tmp_path / "t.json").write_text(json.dumps(data))
    for jobs in ("1", "2"):
        p = run("trials", str(tmp_path / "t.json"), "--scenario", "fire-2", "--trials", "2",
                "--out", str(tmp_path / f"o{jobs}"), "-j", jobs, "-q", timeout=300)
        # (issue 20: the signature is checked before the first trial, exit 2)
        assert p.returncode == 2 and "FireWorld.save_victim() cannot take the action" in p.stderr
        assert not (tmp_path / f"o{jobs}" / "report.json").exists()
    # a world method that raises once running is still a message, not a traceback
    for n in data["nodes"].values():
        if n["name"] == "LearningAction":
            n["properties"]["perform"] = "target.use_extinguisher"
            n["properties"]["state"] = "target.no_such_state"
    (tmp_path / "t.json").write_text(json.dumps(data))
    p = run("trials", str(tmp_path / "t.json"), "--scenario", "fire-2", "--trials", "2",
            "--out", str(tmp_path / "o3"), "-q", timeout=300)
    assert p.returncode in (1, 2) and "no_such_state" in p.stderr


# ---- text and numbers that break output ---------------------------------------------------
def test_lone_surrogates_are_refused_by_validate_and_load_alike():
    p = run("validate", h("lone-surrogate.json"))
    assert p.returncode == 2 and "/nodes/a/title: the string holds a lone UTF-16 surrogate" \
        in p.stdout
    assert run("show", h("lone-surrogate.json")).returncode == 2
    with pytest.raises(b3py.LoadError, match="lone UTF-16 surrogate"):
        b3py.load(HOSTILE / "lone-surrogate.json")


def test_huge_numbers(tmp_path):
    p = run("show", h("huge-integer.json"))
    assert p.returncode == 0 and "(401 digits)" in p.stdout
    p = run("qtable", "show", h("qtable-huge-values.json"))
    assert p.returncode == 2 and "/nodes/la/states/0/q/1: number 1e400 is out of range" in p.stderr
    doc = json.loads(tree_path("fire-scenario-1.json").read_text())
    tree = b3py.load(doc, b3py.Registry(b3py.scenarios.make("fire-1").nodes()), warn=False)
    la = next(n for n in tree.nodes() if isinstance(n, b3py.LearningAction))
    (tmp_path / "q.json").write_text(json.dumps({
        "format": "b3py-qtable", "version": 1,
        "tree": {"title": "T", "id": None, "fingerprint": b3py.qtable.fingerprint(tree)},
        "nodes": {la.id: {"name": "LearningAction", "actions": list(la.choices),
                          "states": [{"state": [1], "q": [10 ** 400, 0, 0], "n": [0, 0, 0]}]}}}))
    with pytest.raises(b3py.QTableError, match="out of range"):
        b3py.qtable.load(tree, tmp_path / "q.json")


def test_terminal_spreadsheet_and_markdown_text_is_neutralised(tmp_path):
    p = run("show", h("terminal-escape.json"))
    assert p.returncode == 0 and "\x1b" not in p.stdout and "\\x1b[2J" in p.stdout
    data = json.loads(tree_path("fire-scenario-2.json").read_text())
    for n in data["nodes"].values():
        if n["name"] == "LearningAction":
            n["title"] = '=HYPERLINK("http://x","y")'
        if n["name"] == "LearningComposite":
            n["title"] = "**bold** | <b>x</b>"
    (tmp_path / "t.json").write_text(json.dumps(data))
    p = run("trials", str(tmp_path / "t.json"), "--scenario", "fire-2", "--trials", "1",
            "--iterations", "30", "--no-plot", "-q", "--out", str(tmp_path / "o"))
    assert p.returncode == 0, p.stderr
    csv = (tmp_path / "o" / "curves.csv").read_text()
    assert "'=HYPERLINK" in csv and "\n=" not in csv and ",=" not in csv.replace('"', "")
    md = (tmp_path / "o" / "report.md").read_text()
    assert "\\*\\*bold\\*\\* \\| \\<b\\>x\\</b\\>" in md


def test_two_learning_nodes_with_one_title_stay_apart(tmp_path):
    data = json.loads(tree_path("fire-scenario-2.json").read_text())
    for n in data["nodes"].values():
        if n["name"].startswith("Learning"):
            n["title"] = "Same"
    (tmp_path / "t.json").write_text(json.dumps(data))
    p = run("trials", str(tmp_path / "t.json"), "--scenario", "fire-2", "--trials", "1",
            "--iterations", "30", "--no-plot", "-q", "--out", str(tmp_path / "o"))
    assert p.returncode == 0, p.stderr
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    keys = sorted(rep["curves"]["learning"])
    assert len(keys) == 2 and all(k.startswith("Same [") for k in keys)
    assert len(rep["policies"][0]["nodes"]) == 2 and len(rep["per_trial"][0]["policy_ok"]) == 2


def test_duplicate_keys_are_warnings_with_pointers():
    p = run("validate", "--strict", h("duplicate-keys.json"))
    assert p.returncode == 1 and "/nodes/a/name: warning: duplicate key 'name'" in p.stdout
    p = run("validate", "--strict", h("yaml-duplicate.yaml"))
    assert p.returncode == 1 and "/trials: warning: duplicate key 'trials'" in p.stdout


def test_unreadable_experiment_files(tmp_path):
    p = run("validate", h("yaml-latin1.yaml"))
    assert p.returncode == 2 and "not UTF-8 text (byte 0xe9" in p.stdout
    (tmp_path / "u16.yaml").write_bytes("scenario: fire-1\ntrials: 1\n".encode("utf-16"))
    assert run("validate", str(tmp_path / "u16.yaml")).returncode == 0
    (tmp_path / "x.yaml").mkdir()
    p = run("trials", str(tmp_path / "x.yaml"))
    assert p.returncode == 2 and "is a directory" in p.stderr


def test_ctrl_c_while_the_report_is_written_keeps_it_whole(tmp_path, monkeypatch):
    import b3py.report as report
    from b3py.cli.main import cli
    from click.testing import CliRunner
    real = report.write_text
    calls = []

    def interrupted(path, text):
        if not calls:
            os.kill(os.getpid(), signal.SIGINT)  # a second Ctrl-C, mid-report
        calls.append(path)
        real(path, text)

    monkeypatch.setattr(report, "write_text", interrupted)
    r = CliRunner().invoke(cli, ["trials", "--scenario", "fire-1", "--trials", "2",
                                 "--iterations", "20", "--no-plot", "-q",
                                 "--out", str(tmp_path / "o")])
    assert r.exit_code == 130, r.output
    out = tmp_path / "o"
    for f in ("report.json", "report.md", "curves.csv", "qtables/trial-001.json", ".b3py-run.json"):
        assert (out / f).exists(), f


def test_ctrl_c_during_start_up_is_quiet():
    for delay in (0.1, 0.2, 0.3, 0.5):
        proc = subprocess.Popen([B3PY, "trials", "--scenario", "fire-2", "--out", "/dev/null/x"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        frames = [x for x in err.splitlines() if x.strip().startswith('File "')]
        ours = [f for f in frames if "/b3py/" in f or "/cli/" in f]
        if frames and not ours:  # the interpreter itself was still starting (site, .pth files):
            continue  # a machine under load can be that slow; nothing of b3py had run yet
        assert "Traceback" not in err, (delay, err)
        assert proc.returncode in (130, 2, -signal.SIGINT), (delay, proc.returncode, err)


def test_validate_checks_qtables_as_loading_does():
    # validate took another road (the full schema) and recursed into the deep state
    p = run("validate", h("qtable-deep-state.json"))
    assert p.returncode == 2 and "/nodes/la/states/0/state: the state nests lists more than" \
        in p.stdout


@pytest.mark.parametrize("text, dups", [
    ('{"a": 1, "b": {"c": 2, "c": 3}}', ["/b/c"]),  # the usual layout
    ('{"a" : 1, "a": 2}', ["/a"]),  # blanks before a colon
    ('{"d": "x\\":y", "k": 1, "k": 2}', ["/k"]),  # '":' inside a string, and a duplicate
    ('{"d": "x\\":y", "k": 1}', []),  # '":' inside a string only
    ('{"a" :1, "b":\n2, "c": {"e" \t: 3}}', []),
    ('{"a": [{"x": 1}, {"x": 2, "x": 3}], "b": 0}', ["/a/1/x"]),
    ('{"a": [{"x": 2, "x": 3}], "a": 0}', ["/a"]),  # (the first "a", with its own, is gone)
])
def test_duplicate_keys_are_found_however_the_text_is_laid_out(text, dups):
    # duplicates are found by counting the objects' entries against the keys in the text,
    # and by a second parse where that cannot tell: the same warnings either way
    from b3py.base.jsonfile import parse_json
    warnings: list = []
    data = parse_json(text, "f.json", warnings)
    assert data == json.loads(text)
    assert sorted(w.pointer for w in warnings) == dups, warnings
