"""The code in the docs runs."""

from __future__ import annotations

import re

from helpers import ROOT

import b3py


def python_blocks(path):
    return re.findall(r"```python\n(.*?)```", (ROOT / path).read_text(), flags=re.S)


def test_cooldown_example_in_docs_nodes():
    ns: dict = {}
    exec(python_blocks("docs/nodes.md")[0], ns)
    now = [0]
    tree = b3py.load({"root": "c", "nodes": {
        "c": {"id": "c", "name": "Cooldown", "properties": {"seconds": 1}, "child": "s"},
        "s": {"id": "s", "name": "Succeeder"}}}, {"Cooldown": ns["Cooldown"]},
        clock=lambda: now[0])
    bb = b3py.Blackboard()
    got = []
    for t in (0, 500, 1000, 1500):
        now[0] = t
        got.append(tree.tick(None, bb))
    assert got == [b3py.SUCCESS, b3py.FAILURE, b3py.SUCCESS, b3py.FAILURE]
    assert tree.root.display_title() == "Cooldown 1s"


def test_readme_scenario_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    block = next(b for b in python_blocks("README.md") if "FireScenario" in b)
    exec(block, {})
    assert (tmp_path / "qtables.json").exists()
