"""Writes the hostile test fixtures in tests/data/hostile/ (small files that once hung b3py,
exhausted memory, escaped their folder or ran code). Run from the repository root."""

from __future__ import annotations

import json
from pathlib import Path

OUT = Path(__file__).resolve().parent.parent / "tests" / "data" / "hostile"


def node(i: str, name: str, **kw) -> dict:
    return {"id": i, "name": name, "title": kw.pop("title", name), "description": "",
            "properties": kw.pop("properties", {}), "display": {"x": 0, "y": 0}, **kw}


def tree(tid: str, nodes: list[dict], root: str) -> dict:
    return {"version": "0.3.0", "scope": "tree", "id": tid, "title": tid, "description": "",
            "root": root, "properties": {}, "nodes": {n["id"]: n for n in nodes},
            "display": {"camera_x": 0, "camera_y": 0, "camera_z": 1, "x": 0, "y": 0}}


def project(trees: list[dict]) -> dict:
    return {"version": "0.3.0", "scope": "project", "selectedTree": trees[0]["id"],
            "trees": trees, "custom_nodes": []}


def exponential(levels: int) -> dict:
    """Tree k uses tree k+1 twice: 2^levels nodes once expanded."""
    trees = []
    for k in range(levels):
        nxt = f"t{k + 1}"
        if k == levels - 1:
            trees.append(tree(f"t{k}", [node("a", "Succeeder")], "a"))
        else:
            trees.append(tree(f"t{k}", [node("s", "Sequence", children=["x", "y"]),
                                        node("x", nxt), node("y", nxt)], "s"))
    return project(trees)


def chain(depth: int) -> dict:
    """Tree k uses tree k+1 once: a subtree chain ``depth`` deep."""
    trees = [tree(f"c{k}", [node("r", f"c{k + 1}")], "r") for k in range(depth - 1)]
    trees.append(tree(f"c{depth - 1}", [node("a", "Succeeder")], "a"))
    return project(trees)


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)

    def put(name: str, data: object) -> None:
        text = data if isinstance(data, str) else json.dumps(data, indent=1)
        (OUT / name).write_text(text, encoding="utf-8")

    put("exponential-30.json", exponential(30))
    put("exponential-16.json", exponential(16))
    put("subtree-chain-1000.json", chain(1000))
    put("subtree-chain-2500.json", chain(2500))
    put("repeater-forever-1e308.json", tree("rep", [
        node("a", "Repeater", title="Forever", properties={"maxLoop": 1e308}, child="b"),
        node("b", "Succeeder")], "a"))
    put("qtable-escape.json", {**tree("q", [node("a", "Succeeder")], "a"),
                               "properties": {"qtable": "../../../escaped/qt.json"}})
    put("qtable-absolute.json", {**tree("q", [node("a", "Succeeder")], "a"),
                                 "properties": {"qtable": "/dev/zero"}})
    put("dunder-source.json", tree("d", [node(
        "a", "LearningAction", properties={"actions": "A,B", "perform": "target.__init__",
                                           "state": "target.__class__"})], "a"))
    put("lone-surrogate.json", '{"version": "0.3.0", "scope": "tree", "id": "s", "title": "T", '
        '"description": "", "root": "a", "properties": {}, "nodes": {"a": {"id": "a", "name": '
        '"Succeeder", "title": "bad \\ud800 title", "description": "", "properties": {}, '
        '"display": {"x": 0, "y": 0}}}, "display": {}}')
    put("terminal-escape.json", tree("e", [node("a", "Succeeder", title="\x1b[2J\x1b[31mred")],
                                     "a"))
    put("duplicate-keys.json", '{"version": "0.3.0", "scope": "tree", "id": "k", "title": "T", '
        '"description": "", "root": "a", "properties": {}, "nodes": {"a": {"id": "a", "name": '
        '"Succeeder", "name": "Failer", "properties": {}, "display": {"x": 0, "y": 0}}}, '
        '"display": {}}')
    big = "1" + "0" * 400
    put("huge-integer.json", '{"version": "0.3.0", "scope": "tree", "id": "h", "title": "T", '
        '"description": "", "root": "a", "properties": {}, "nodes": {"a": {"id": "a", "name": '
        f'"Wait", "properties": {{"milliseconds": {big}}}, "display": {{"x": 0, "y": 0}}}}}}, '
        '"display": {}}')
    # experiment files
    lines = ["scenario: fire-2", "trials: 1", "iterations: 5", "overrides:",
             "  Use extinguisher: {epsilon: 0.1}",
             "  bomb: {a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]}"]
    for i in range(1, 12):  # "billion laughs": 9^12 strings once the aliases are expanded
        prev = f"*a{i - 1}"
        lines.append(f"  b{i}: &a{i} [{', '.join([prev] * 9)}]")
    put("yaml-bomb-overrides.yaml", "\n".join(lines) + "\n")
    put("yaml-deep.yaml", "scenario: fire-2\noverrides: " + "[" * 10000 + "]" * 10000 + "\n")
    put("yaml-code.yaml", "scenario: os:abort\n")
    put("yaml-duplicate.yaml", "scenario: fire-2\ntrials: 2\ntrials: 3\n")
    (OUT / "yaml-latin1.yaml").write_bytes("scenario: fire-2\n# caf\xe9\n".encode("latin-1"))
    # Q-tables
    deep = 1
    for _ in range(200):
        deep = [deep]
    put("qtable-deep-state.json", {
        "format": "b3py-qtable", "version": 1,
        "tree": {"title": "T", "id": None, "fingerprint": "sha256:" + "0" * 64},
        "nodes": {"la": {"name": "LearningAction", "title": "L", "actions": ["A"],
                         "states": [{"state": [deep], "q": [0.0], "n": [0]}]}}})
    (OUT / "qtable-huge-values.json").write_text(
        '{"format": "b3py-qtable", "version": 1, "tree": {"title": "T", "id": null, '
        '"fingerprint": "sha256:' + "0" * 64 + '"}, "nodes": {"la": {"name": "LearningAction", '
        '"title": "L", "actions": ["A", "B"], "states": [{"state": [' + big + '], "q": [' + big
        + ', 1e400], "n": [0, 0]}]}}}')


if __name__ == "__main__":
    main()
