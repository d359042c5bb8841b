"""Self-describing traces: the header is enough to draw the tree; each tick line holds the
hook calls, node statuses, open nodes, blackboard changes, decisions and updates; the trace of a
trial is that trial; every line fits schemas/trace.schema.json and `validate` checks it."""

from __future__ import annotations

import json

from b3py.cli.main import cli
from click.testing import CliRunner
from helpers import masked_trace, sample

import b3py
from b3py import schemas


def lines(path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines()]


def test_header_describes_the_tree_as_loaded(tmp_path):
    tree = b3py.load(sample("editor-0.3.0_project_3-trees-subtree.json"), declared=True,
                     warn=False)
    path = tmp_path / "t.jsonl"
    with b3py.record(tree, str(path)) as rec:
        for _ in range(3):
            rec.tick()
    head, *ticks = lines(path)
    assert head["format"] == "b3py-trace" and head["version"] == 2
    assert head["file"].endswith("editor-0.3.0_project_3-trees-subtree.json")
    nodes = {n["id"]: n for n in head["tree"]["nodes"]}
    assert set(nodes) == {n.id for n in tree.nodes()}
    for n in tree.nodes():  # the structure, titles as shown, categories: enough to draw it
        kids = n.children or ([n.child] if n.child is not None else [])
        e = nodes[n.id]
        assert e["children"] == [k.id for k in kids] and e["title"] == n.display_title()
        assert e["category"] == n.category and e["name"] == type(n).name
    subs = [e for e in nodes.values() if "subtree" in e]
    assert subs and all(e["category"] == "tree" for e in subs)
    assert len(ticks) == 3 and [t["tick"] for t in ticks] == [1, 2, 3]
    for t in ticks:
        assert not list(schemas.check(t, "trace.schema.json", "t"))
        ticked = {e[1] for e in t["events"] if e[0] == "tick"}  # each visited node's status
        assert ticked and ticked <= set(nodes) and t["events"][-1][0] in ("exit", "close")
    assert not list(schemas.check(head, "trace.schema.json", "t"))


def test_a_trials_trace_is_that_trial(tmp_path):
    out = tmp_path / "o"
    r = CliRunner().invoke(cli, ["trials", "--scenario", "fire-2", "--trials", "3", "--iterations",
                                 "120", "--seed", "4", "--trace-trial", "1", "--no-plot", "-q",
                                 "--out", str(out)])
    assert r.exit_code == 0, r.output
    head, *ticks = lines(out / "trace-trial-001.jsonl")
    assert len(ticks) == 121 and ticks[-1]["closed"] and ticks[-1]["status"] == "CLOSED"
    learning = {e["id"]: e for e in head["tree"]["nodes"] if e.get("learning")}
    assert len(learning) == 2
    # replaying the trace's updates gives the trial's final Q-table, value for value
    q: dict = {}
    decisions = {nid: 0 for nid in learning}
    for t in ticks:
        for d in t.get("decisions", []):
            decisions[d["node"]] += 1
        for u in t.get("updates", []):
            q[(u["node"], json.dumps(u["state"]), u["choice"])] = u["new"]
    table = json.loads((out / "qtables" / "trial-001.json").read_text())
    for nid, entry in table["nodes"].items():
        assert entry["decisions"] == decisions[nid]
        for st in entry["states"]:
            for choice, v in zip(entry["actions"], st["q"]):
                key = (nid, json.dumps(st["state"]), choice)
                if key in q:
                    assert q[key] == v
                else:
                    assert v == 0.0  # never updated
    # the blackboard panel's data: node memory of the learning composite, tick by tick
    changes = [c for t in ticks for c in t.get("blackboard", [])]
    assert any(c["scope"] == "node" and c["key"] == "choice" for c in changes)
    assert all(isinstance(t["open"], list) for t in ticks)
    r = CliRunner().invoke(cli, ["validate", str(out / "trace-trial-001.jsonl")])
    assert r.exit_code == 0 and "ok (b3py trace)" in r.output
    r = CliRunner().invoke(cli, ["trials", "--scenario", "fire-2", "--trials", "3",
                                 "--trace-trial", "3", "--out", str(tmp_path / "p")])
    assert r.exit_code == 2 and "0 to 2" in r.output


def test_blackboard_changes_and_values_json_cannot_hold(tmp_path):
    class Note(b3py.Action):
        def tick(self, tick):
            tick.blackboard.set("count", (tick.blackboard.get("count") or 0) + 1)
            tick.blackboard.set("thing", object(), tick.tree.id)
            return b3py.SUCCESS

    tree = b3py.BehaviorTree(b3py.Sequence([Note()]))
    path = tmp_path / "t.jsonl"
    with b3py.record(tree, str(path)) as rec:
        rec.tick()
        rec.tick()
    _, t1, t2 = lines(path)
    c1 = {c["key"]: c for c in t1["blackboard"]}
    assert c1["count"]["value"] == 1 and c1["count"]["scope"] == "global"
    assert c1["thing"]["scope"] == "tree" and c1["thing"]["value"]["$unjsonable"] == "object"
    assert {c["key"] for c in t2["blackboard"]} >= {"count"}
    assert tree.tracer is None  # record() detaches its tracer


def test_a_mem_composites_running_child_is_in_the_trace(tmp_path):
    # kept in the node's open flag, shown as behavior3js's node-scope key runningChild
    from helpers import Script
    leaves = [Script(id="a", script=[1]), Script(id="b", script=[3, 1]),
              Script(id="c", script=[3, 1])]
    tree = b3py.BehaviorTree(b3py.MemSequence(leaves, id="m"))
    path = tmp_path / "t.jsonl"
    with b3py.record(tree, str(path)) as rec:
        for _ in range(4):
            rec.tick()
    _, *ticks = lines(path)
    seen = [[(c["node"], c["value"]) for c in t.get("blackboard", [])
             if c["key"] == "runningChild"] for t in ticks]
    assert seen == [[("m", 1)], [("m", 2)], [], [("m", 1)]]


def test_validate_reports_bad_trace_lines(tmp_path):
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"tick": 1, "status": "SUCCESS", "events": []}\n{"tick": 0, "events": 3}\nnot json\n')
    r = CliRunner().invoke(cli, ["validate", str(bad)])
    assert r.exit_code == 2
    assert f"{bad} line 1:/: a trace starts with its header" in r.output
    assert f"{bad} line 3:" in r.output and "invalid JSON" in r.output



def test_a_masked_decision_is_traced_with_what_the_mask_allowed(tmp_path):
    path = tmp_path / "t.jsonl"
    masked_trace(path, 6, epsilon=0.5)
    head, *ticks = lines(path)
    seen = [d for t in ticks for d in t["decisions"]]
    assert [d["allowed"] for d in seen] == [["a", "c"], ["b"]] * 3
    assert all(d["choice"] in d["allowed"] for d in seen)
    for t in ticks:
        assert not list(schemas.check(t, "trace.schema.json", "t"))
