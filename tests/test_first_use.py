"""Points met by using b3py as a newcomer would (stop 36): each test failed before its fix."""

from __future__ import annotations

import json
import re

import click
import pytest
from b3py.cli.main import cli
from click.testing import CliRunner
from helpers import ROOT


@pytest.fixture
def runner():
    return CliRunner()


def _commands(group: click.Group, path: tuple[str, ...] = ()):
    for name, cmd in group.commands.items():
        yield (*path, name), cmd
        if isinstance(cmd, click.Group):
            yield from _commands(cmd, (*path, name))


def test_every_file_a_help_example_names_ships(runner):
    missing = []
    for path, _cmd in _commands(cli):
        out = runner.invoke(cli, [*path, "--help"], terminal_width=200).output
        for name in re.findall(r"(?<![\w/.-])((?:trees|examples)/[\w.*-]+)", out):
            if not list(ROOT.glob(name)):
                missing.append((" ".join(path), name))
    assert not missing, missing


def test_a_missing_file_is_named_without_a_pointer(runner, tmp_path):
    gone = str(tmp_path / "gone.json")
    for args in (["show", gone], ["validate", gone], ["tick", gone],
                 ["qtable", "show", gone]):
        r = runner.invoke(cli, args)
        assert r.exit_code == 2, (args, r.output)
        assert f"{gone}: no such file" in r.output, (args, r.output)
        assert f"{gone}:/" not in r.output, (args, r.output)


def test_qtable_show_and_diff_list_states_in_value_order(runner, tmp_path):
    """States were listed in the order the agent met them (show) or as JSON text (diff: 10
    before 2); both now sort by value, and diff lists nodes in the file's order."""
    import json

    def doc(q10: float) -> dict:
        hp = {"alpha": 0.3, "gamma": 0.9, "epsilon": 0.1}
        return {"format": "b3py-qtable", "version": 1,
                "tree": {"title": "T", "id": "t", "fingerprint": "sha256:" + "0" * 64},
                "nodes": {
                    "zz": {"name": "LearningAction", "title": "First", "kind": "actions",
                           "actions": ["a", "b"], "state_names": ["target.n"],
                           "hyperparameters": hp, "decisions": 3,
                           "states": [{"state": [10], "q": [q10, 0.0], "n": [1, 0]},
                                      {"state": [2], "q": [1.0, 0.0], "n": [1, 0]},
                                      {"state": [True], "q": [1.0, 0.0], "n": [1, 0]}]},
                    "aa": {"name": "LearningAction", "title": "Second", "kind": "actions",
                           "actions": ["a", "b"], "state_names": ["target.n"],
                           "hyperparameters": hp, "decisions": 1,
                           "states": [{"state": [3], "q": [q10, 0.0], "n": [1, 0]}]}}}

    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(doc(1.0)))
    b.write_text(json.dumps(doc(2.0)))
    r = runner.invoke(cli, ["qtable", "show", str(a)])
    assert r.exit_code == 0, r.output
    rows = [line.split()[0] for line in r.output.splitlines() if line.strip().startswith("n=")]
    assert rows == ["n=true", "n=2", "n=10", "n=3"], r.output
    r = runner.invoke(cli, ["qtable", "diff", str(a), str(b)])
    assert r.exit_code == 1, r.output
    lines = r.output.splitlines()
    assert [line.split()[0] for line in lines] == ["First", "Second"], r.output
    assert "[n=10]" in lines[0] and "[n=3]" in lines[1], r.output


def test_a_v2_node_with_fewer_children_than_its_class_takes_is_found_by_validate(runner):
    """The editors' sample test-vars.json has a Listen (a decorator: one child) with none. Its
    palette entry does not say how many children Listen takes, so `validate` passed it, and
    `tick` then failed at load with behavior3 1.3.0's own words and no place ("/")."""
    from helpers import DATA

    from b3py import v2
    from b3py.base.errors import LoadError
    f = DATA / "behavior3-v2-samples" / "codetypess-vscode-behavior3@c4779a0" / "sample" / \
        "vars" / "test-vars.json"
    r = runner.invoke(cli, ["validate", str(f)])
    assert r.exit_code == 2, r.output
    assert f"{f}:/root/children/9/children: Listen takes 1 child, got 0" in r.output, r.output
    with pytest.raises(LoadError) as e:
        v2.load(f, declared=True)
    assert [p.pointer for p in e.value.problems] == ["/root/children/9/children"], e.value
    assert v2.open_tree(f).problems == []  # (the editors' own check: they build it)


def test_nodes_takes_a_module_or_file_alone(runner, tmp_path, monkeypatch):
    """`--nodes soldier_nodes.py` was refused (expected module:attribute): a file of node
    classes alone now gives its NODES, or else every node class it defines."""
    import shutil
    ex = ROOT / "examples"
    for f in ("soldier.json", "soldier_nodes.py", "near.json"):
        shutil.copy(ex / f, tmp_path / f)
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(cli, ["tick", "soldier.json", "--nodes", "soldier_nodes.py", "-n", "2",
                            "--target", "near.json"])
    assert r.exit_code == 0, r.output
    (tmp_path / "mine.py").write_text(
        "import b3py\n"
        "from b3py import Action as Base\n"  # (an imported class is not one of the module's)
        "class Hop(b3py.Action):\n"
        "    def tick(self, tick):\n        return b3py.FAILURE\n"
        "class Helper:\n    pass\n")
    tree = tmp_path / "hop.json"
    tree.write_text(json.dumps({"title": "t", "root": "a", "nodes": {
        "a": {"id": "a", "name": "Hop", "properties": {}}}}))
    r = runner.invoke(cli, ["tick", str(tree), "--nodes", "mine"])
    assert r.exit_code == 0 and "tick 1: FAILURE" in r.output, r.output
    r = runner.invoke(cli, ["nodes", "--nodes", "./mine.py"])
    assert r.exit_code == 0 and "Hop" in r.output and "Helper" not in r.output, r.output
    (tmp_path / "empty.py").write_text("x = 1\n")
    r = runner.invoke(cli, ["validate", str(tree), "--nodes", "empty.py"])
    assert r.exit_code == 2 and "'empty.py' defines no node class" in r.output, r.output


def test_a_q_table_of_an_edited_tree_is_rebound_keeping_what_did_not_change(runner, tmp_path):
    """The fingerprint error said "reset it with `b3py qtable reset`", which keeps the old
    fingerprint: the same error again. `qtable rebind` gives the file the edited tree's
    fingerprint, keeping the tables of the learning nodes that did not change."""
    from b3py.learning import qtable as qt
    from b3py.runs.trees import tree_path
    old = tmp_path / "q.json"
    r = runner.invoke(cli, ["tick", "--scenario", "fire-2", "-n", "60", "--qtables", str(old)])
    assert r.exit_code == 0, r.output
    before = json.loads(old.read_text())
    data = json.loads(tree_path("fire-scenario-2.json").read_text())
    root = data["nodes"][data["root"]]
    root["children"] = root["children"][:2]  # (the composite loses a choice)
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(data))
    tick = ["tick", str(edited), "--scenario", "fire-2", "-n", "3", "--qtables", str(old)]
    r = runner.invoke(cli, tick)
    assert r.exit_code == 2 and "`b3py qtable rebind FILE --tree TREE`" in r.output, r.output
    old.chmod(0o640)
    r = runner.invoke(cli, ["qtable", "rebind", str(old), "--tree", str(edited), "--scenario",
                            "fire-2"])
    assert r.exit_code == 0, r.output
    assert "kept 1: Use extinguisher" in r.output and "emptied 1: Choose a behaviour" in r.output
    after = json.loads(old.read_text())
    assert old.stat().st_mode & 0o777 == 0o640
    (kept,) = [i for i, e in after["nodes"].items() if e["title"] == "Use extinguisher"]
    (emptied,) = [i for i, e in after["nodes"].items() if e["title"] == "Choose a behaviour"]
    assert after["nodes"][kept]["states"] == before["nodes"][kept]["states"] != []
    assert after["nodes"][emptied]["states"] == [] and after["nodes"][emptied]["decisions"] == 0
    assert after["tree"]["fingerprint"] != before["tree"]["fingerprint"]
    assert runner.invoke(cli, tick).exit_code == 0
    # from Python: the same, and the hint says so
    import b3py
    from b3py.runs.scenarios.fire import FireScenario
    tree = b3py.load(edited, b3py.Registry(FireScenario(2).nodes()))
    other = tmp_path / "other.json"
    other.write_text(json.dumps(before))
    with pytest.raises(qt.QTableError, match=r"b3py\.qtable\.rebind\(path, tree\)"):
        qt.load(tree, other)
    assert qt.rebind(other, tree) == {"kept": [kept], "emptied": [emptied], "dropped": []}
    qt.load(tree, other)


def test_a_v2_expression_b3py_cannot_compile_is_an_error_where_it_is(runner, tmp_path):
    """validate called a bad Check expression a warning (the editors' checkExpr is off), and
    tick then refused the tree at load, at the pointer "/", the message said twice."""
    f = tmp_path / "t.json"
    f.write_text(json.dumps({"name": "t", "root": {"id": 1, "name": "Sequence", "children": [
        {"id": 2, "name": "Check", "args": {"value": "a +* 2"}},
        {"id": 3, "name": "Log", "args": {"message": "hi"}}]}}))
    where = f"{f}:/root/children/0/args/value: Check.value (expr): not enough operands"
    for args in (["validate", str(f)], ["tick", str(f)]):
        r = runner.invoke(cli, args)
        assert r.exit_code == 2 and where in r.output, (args, r.output)
        assert "invalid expression: a +* 2 (invalid expression" not in r.output, r.output
    r = runner.invoke(cli, ["show", str(f)])  # (the editors' own check: a warning)
    assert r.exit_code == 0 and f"{f}:/root/children/0/args/value: warning: Check.value" in \
        r.output, r.output


def test_a_node_that_raises_or_forgets_its_return_is_named(runner, tmp_path, monkeypatch):
    """A tick that raised was reported as "a node raised KeyError" (which node?), and a tick
    without its return printed "tick 1: None" and exit 0."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.py").write_text(
        "import b3py\n"
        "class Boom(b3py.Action):\n    def tick(self, tick):\n        return {}['x']\n"
        "class Quiet(b3py.Action):\n    def tick(self, tick):\n        tick.target\n")

    def tree(leaf):
        f = tmp_path / f"{leaf}.json"
        f.write_text(json.dumps({"title": "t", "root": "a", "nodes": {
            "a": {"id": "a", "name": "Sequence", "children": ["b"]},
            "b": {"id": "b", "name": leaf, "title": "the leaf"}}}))
        return str(f)
    r = runner.invoke(cli, ["tick", tree("Boom"), "--nodes", "mine.py"])
    assert r.exit_code == 1 and "raised KeyError: 'x' in <Boom 'the leaf' id=b> at /nodes/b" \
        in r.output, r.output
    r = runner.invoke(cli, ["trials", tree("Boom"), "--nodes", "mine.py", "--scenario", "fire-2",
                            "--trials", "1", "--iterations", "2", "-q", "--out", "o"])
    assert r.exit_code == 1 and "in <Boom 'the leaf' id=b> at /nodes/b" in r.output, r.output
    r = runner.invoke(cli, ["tick", tree("Quiet"), "--nodes", "mine.py"])
    assert r.exit_code == 1 and "returned None, not a status" in r.output, r.output


def test_validate_checks_a_gym_report(runner, tmp_path):
    """`validate` of a gym trials report said "not a Behavior3 file"; its schema ships."""
    out = tmp_path / "o"
    r = runner.invoke(cli, ["trials", "--scenario", "gym:CliffWalking-v1", "--episodes", "5",
                            "--trials", "1", "--eval-every", "5", "--out", str(out), "-q",
                            "--no-plot"])
    assert r.exit_code == 0, r.output
    rep = out / "report.json"
    r = runner.invoke(cli, ["validate", str(rep)])
    assert r.exit_code == 0 and "ok (b3py gym report)" in r.output, r.output
    data = json.loads(rep.read_text())
    data["arms"]["tree"]["final_mean"] = "x"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    r = runner.invoke(cli, ["validate", str(bad)])
    assert r.exit_code == 2 and f"{bad}:/arms/tree/final_mean: expected number or null" in \
        r.output, r.output
    r = runner.invoke(cli, ["show", str(rep)])
    assert r.exit_code == 2 and "this is a b3py trials report of a gym scenario" in r.output


def test_build_counts_a_tree_it_could_not_read(runner, tmp_path):
    """A workspace with an unreadable tree said "2 errors ... in 5 files" for six files."""
    import shutil

    from helpers import DATA
    ws = tmp_path / "ws"
    shutil.copytree(DATA / "behavior3-v2-samples" / "zhandouxiaojiji-behavior3editor@9d0261f" /
                    "sample", ws)
    (ws / "vars" / "broken.json").write_text('{"name": "x", "root": {')
    r = runner.invoke(cli, ["build", str(ws / "workspace.b3-workspace"), "-o", str(tmp_path / "o")])
    assert r.exit_code == 2, r.output
    assert "built 5 tree(s), skipped 0, 1 not read (errors above); 1 error, 0 warnings in 6 " \
        "files" in r.output, r.output
    assert f"{ws / 'vars' / 'broken.json'}:/: invalid JSON" in r.output


def test_tick_says_when_qtables_has_nothing_to_save(runner, tmp_path):
    """`tick --qtables q.json` of a tree without learning nodes said nothing and wrote nothing
    (classic), or wrote an empty table (v2)."""
    from helpers import DATA
    tree = tmp_path / "t.json"
    tree.write_text(json.dumps({"title": "t", "root": "a", "nodes": {
        "a": {"id": "a", "name": "Succeeder"}}}))
    v2_tree = DATA / "behavior3-v2-samples" / "zhongfq-behavior3-ts@f905669" / "example" / \
        "test-parallel.json"
    for f in (tree, v2_tree):
        q = tmp_path / "q.json"
        r = runner.invoke(cli, ["tick", str(f), "--qtables", str(q)])
        assert r.exit_code == 0, r.output
        assert f"no Q-table written to {q}: the tree has no learning node" in r.output, r.output
        assert not q.exists()
    q = tmp_path / "q.json"
    r = runner.invoke(cli, ["tick", "--scenario", "fire-2", "--qtables", str(q)])
    assert r.exit_code == 0 and f"saved Q-tables to {q}" in r.output and q.exists()


def test_a_file_that_is_not_json_text_says_so(runner, tmp_path):
    """A PNG gave Python's codec message; a CSV "Expecting value" at line 1, column 1."""
    png = tmp_path / "a.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n")
    csv = tmp_path / "points.csv"
    csv.write_text("number,value\n0,1\n")
    r = runner.invoke(cli, ["validate", str(png), str(csv)])
    assert r.exit_code == 2, r.output
    assert f"{png}: not UTF-8 text (byte 0x89 at offset 0): expected a JSON file" in r.output
    assert "codec" not in r.output
    assert f"{csv}:/: invalid JSON at line 1, column 1: Expecting value (it does not start " \
        "like JSON, with { or [: is it a JSON file?)" in r.output, r.output
    bad = tmp_path / "t.json"
    bad.write_text('{"a": 1,}')  # (a JSON file with a defect: no such hint)
    r = runner.invoke(cli, ["validate", str(bad)])
    assert "line 1, column 9" in r.output and "does not start like JSON" not in r.output


def test_tick_without_a_tree_for_its_scenario_says_how_to_give_one(runner):
    r = runner.invoke(cli, ["tick", "--scenario", "gym:CartPole-v1"])
    assert r.exit_code == 2 and "b3py ships no tree for gym:CartPole-v1: give one (b3py tick " \
        "TREE --scenario gym:CartPole-v1)" in r.output, r.output
