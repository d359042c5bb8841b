"""The code in the docs runs."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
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


# ---- every block meant to run runs, as a newcomer on a fresh clone would run it ---------------

DOCS = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))]
SKIP = "<!-- docs-test: not run ("


def blocks(path: str) -> list[tuple[str, str, str | None]]:
    """(language, code, why not run) of every python and bash block, in order."""
    text = (ROOT / path).read_text()
    out = []
    for m in re.finditer(r"```(python|bash)\n(.*?)```", text, flags=re.S):
        # (the line before the fence; a block in a list item is indented)
        before = text[:m.start()].rstrip(" \n").rsplit("\n", 1)[-1].strip()
        why = before[len(SKIP):].rstrip(") ->") if before.startswith(SKIP) else None
        out.append((m.group(1), m.group(2), why))
    return out


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    """The repository's files (what a clone has: tracked and not ignored), with the venv."""
    dest = tmp_path_factory.mktemp("clone") / "b3py-clone"
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                           cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)
    (dest / ".venv").symlink_to(Path(sys.prefix))
    return dest


def test_every_skipped_block_says_why():
    for path in DOCS:
        for _lang, code, why in blocks(path):
            assert why is None or len(why) > 10, (path, code[:60])


@pytest.mark.parametrize("path", DOCS)
def test_the_code_blocks_of_the_docs_run(path, clone):
    env = {**os.environ, "PATH": f"{Path(sys.prefix) / 'bin'}:{os.environ['PATH']}",
           "PYTHONPATH": ""}
    ran = 0
    for lang, code, why in blocks(path):
        if why is not None:
            continue
        if lang == "python":
            cmd = [str(Path(sys.prefix) / "bin" / "python"), "-c", code]
        else:
            cmd = ["bash", "-e", "-o", "pipefail", "-c", code]
        p = subprocess.run(cmd, cwd=clone, env=env, capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, f"{path}: this {lang} block failed:\n{code}\n{p.stdout}\n{p.stderr}"
        assert "Traceback" not in p.stderr, (path, code, p.stderr)
        ran += 1
    assert ran == sum(why is None for _, _, why in blocks(path))


def test_the_readme_says_what_a_folder_named_b3py_beside_a_script_does():
    text = (ROOT / "README.md").read_text()
    assert "module 'b3py' has no attribute" in text


def test_the_trained_policy_example_in_docs_learning(tmp_path, monkeypatch):
    # docs/learning.md: a saved table, frozen, ticked for 100,000 agents sharing it
    import json

    import b3py.qtable
    import numpy as np

    import b3py.batch
    monkeypatch.chdir(tmp_path)
    (tmp_path / "npc.json").write_text(json.dumps({"title": "npc", "root": "la", "nodes": {
        "la": {"id": "la", "name": "LearningAction", "properties": {
            "actions": "fight,flee", "state": "target.hp", "reward": "target.reward",
            "perform": "target.act"}}}}))
    trained = b3py.load("npc.json")
    la = trained.find("la")
    for hp in range(4):
        la.q[(hp,)], la.n[(hp,)] = ([1.0, 0.0] if hp > 1 else [0.0, 1.0]), [1, 1]
    b3py.qtable.save(trained, "npc.qtable.json")

    class World:
        def __init__(self, n):
            self.hp, self.reward, self.done = np.arange(n) % 4, np.zeros(n), {}

        def act(self, agents, actions):
            self.done.update(zip(agents.tolist(), actions.tolist()))
            return np.full(len(agents), int(b3py.SUCCESS), np.int8)

    ns = {"names": {}, "world": World(100_000)}
    exec(python_blocks("docs/learning.md")[-1], ns)
    assert (ns["statuses"] == b3py.SUCCESS).all()
    done = ns["world"].done
    assert len(done) == 100_000 and done[2] == "fight" and done[5] == "flee"
