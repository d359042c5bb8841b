"""Loading every format, the shared samples, bad input reported in one pass, and writing."""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path

import pytest
from helpers import SAMPLES, mutate, sample

import b3py
from b3py import ERROR, FAILURE, RUNNING, SUCCESS


def ok(status=SUCCESS, category="action"):
    base = {"action": b3py.Action, "condition": b3py.Condition,
            "composite": b3py.Composite, "decorator": b3py.Decorator}[category]
    return type(f"Dummy{category}", (base,), {"tick": lambda self, tick: status})


def dummies(names_categories):
    return {n: ok(SUCCESS, c) for n, c in names_categories.items()}


def tick_once(tree):
    return tree.tick(None, b3py.Blackboard())


class TestSamples:
    def test_every_sample_is_covered(self):
        files = sorted(p.name for p in SAMPLES.glob("*.json"))
        assert len(files) == 12

    def test_editor_01x_needs_its_custom_nodes_then_succeeds(self):
        path = sample("editor-0.1.x_tree_behavior3py-test_serialization.json")
        with pytest.raises(b3py.LoadError, match="'A'"):
            b3py.load(path)
        names = dummies({"A": "composite", "B": "decorator", "C": "condition", "D": "action"})
        assert tick_once(b3py.load(path, names)) == SUCCESS

    def test_pr49_fork_tree_runs(self):
        path = sample("editor-0.3.x-fork_tree_behavior3editor-pr49-b3.json")
        with pytest.raises(b3py.LoadError, match="TurnTarget"):
            b3py.load(path)
        data = json.loads(path.read_text())
        cats = {d["name"]: d["category"] for d in data["custom_nodes"]}
        tree = b3py.load(path, dummies(cats))
        assert tick_once(tree) == RUNNING
        assert any(n.name == "Wait" and n.milliseconds == 100 for n in tree.nodes())

    def test_handwritten_default_nodes_errors_through_priority(self):
        tree = b3py.load(sample("handwritten_behavior3js-test-serialization_load-default-nodes.json"))
        assert tick_once(tree) == ERROR

    def test_handwritten_custom_nodes_need_condition(self):
        path = sample("handwritten_behavior3js-test-serialization_load-custom-nodes.json")
        with pytest.raises(b3py.LoadError, match="Condition"):
            b3py.load(path)
        # the base Condition's tick returns nothing, as in JS: compat mode returns it, as
        # behavior3js does; the default mode says so (fix I)
        tree = b3py.load(path, {"Condition": b3py.Condition}, compat="behavior3js")
        assert tick_once(tree) is None
        tree = b3py.load(path, {"Condition": b3py.Condition})
        with pytest.raises(b3py.TreeError, match="returned None, not a status"):
            tick_once(tree)

    def test_all_builtin_nodes(self):
        tree = b3py.load(sample("editor-0.3.0_tree_all-builtin-nodes.json"))
        names = {type(n).name for n in tree.nodes()}
        assert len(names) == 15
        assert tree.properties == {"owner": "harness", "difficulty": 2}
        runner = next(n for n in tree.nodes() if n.name == "Runner")
        assert runner.properties["flag"] == "true" and runner.properties["blank"] is None
        top = tree.root
        assert [c.name for c in top.children] == ["RepeatUntilSuccess", "Sequence", "MaxTime",
                                                  "RepeatUntilFailure"]
        assert tick_once(tree) == SUCCESS  # RepeatUntilSuccess → Succeeder "Done"

    def test_project_selected_tree_and_subtrees(self):
        path = sample("editor-0.3.0_project_3-trees-subtree.json")
        data = json.loads(path.read_text())
        cats = {d["name"]: d["category"] for d in data["custom_nodes"]}
        tree = b3py.load(path, dummies(cats))
        assert tree.title == "Soldier"
        subs = [n for n in tree.nodes() if isinstance(n, b3py.SubTree)]
        assert len(subs) == 2 and all(s.child is not None for s in subs)
        assert tick_once(tree) == SUCCESS
        flee = b3py.load(path, dummies(cats), tree="Flee")
        assert flee.title == "Flee"
        with pytest.raises(b3py.LoadError, match="matches no tree"):
            b3py.load(path, dummies(cats), tree="Nope")

    @pytest.mark.parametrize("compat", [None, "behavior3js"])
    def test_project_with_forward_subtree_reference(self, compat):
        tree = b3py.load(sample("editor-0.3.0_project_forward-subtree-ref.json"), compat=compat)
        assert tree.title == "Main"
        assert tick_once(tree) == FAILURE  # Sequence[Sub → Succeeder, Failer]

    @pytest.mark.parametrize("compat", [None, "behavior3js"])
    def test_each_subtree_reference_is_its_own_instance(self, compat):
        proj = {"scope": "project", "selectedTree": "main", "trees": [
            {"id": "sub", "title": "Sub", "root": "r", "nodes": {
                "r": {"id": "r", "name": "MemSequence", "children": ["w", "s"]},
                "w": {"id": "w", "name": "Runner"}, "s": {"id": "s", "name": "Succeeder"}}},
            {"id": "main", "title": "Main", "root": "p", "nodes": {
                "p": {"id": "p", "name": "Parallel", "children": ["a", "b"]},
                "a": {"id": "a", "name": "sub"}, "b": {"id": "b", "name": "sub"}}}]}
        tree = b3py.load(proj, compat=compat)
        ids = [n.id for n in tree.nodes()]
        assert "a/r" in ids and "b/r" in ids and len(ids) == len(set(ids)) == 9
        bb = b3py.Blackboard()
        assert tree.tick(None, bb) == RUNNING
        assert bb.get("isOpen", tree.id, "a/w") and bb.get("isOpen", tree.id, "b/w")

    def test_node_list(self):
        decls = b3py.read_node_list(sample("editor-0.3.0_nodes_custom-node-list.json"))
        assert [d["name"] for d in decls] == ["Parallel", "Shoot", "Say", "HasAmmo", "Wander",
                                              "Cooldown"]
        with pytest.raises(b3py.LoadError, match="node list"):
            b3py.load(sample("editor-0.3.0_nodes_custom-node-list.json"))

    def test_orphans_and_childless_decorator(self):
        path = sample("editor-0.3.0_tree_orphans-childless-decorator.json")
        tree = b3py.load(path, {"HasAmmo": ok(SUCCESS, "condition")})
        assert tick_once(tree) == ERROR  # Inverter without child
        assert sum("orphan" in w.message for w in tree.warnings) == 5

    def test_empty_and_disconnected_cycle_load_and_tick_error(self):
        for name in ("editor-0.3.0_tree_empty.json", "editor-0.3.0_tree_disconnected-cycle.json"):
            tree = b3py.load(sample(name))
            assert len(tree) == 0 and tick_once(tree) == ERROR

    def test_mouse_connected(self):
        tree = b3py.load(sample("editor-0.3.0_tree_mouse-connected.json"))
        assert [c.name for c in tree.root.children] == ["Sequence", "Sequence", "Inverter"]
        assert tick_once(tree) == SUCCESS

    def test_b3_wrapper(self, tmp_path):
        proj = json.loads(sample("editor-0.3.0_project_forward-subtree-ref.json").read_text())
        p = tmp_path / "game.b3"
        p.write_text(json.dumps({"name": "game", "description": "", "data": proj, "path": str(p)}))
        assert tick_once(b3py.load(p)) == FAILURE


def problems(data, names=None, **kw):
    with pytest.raises(b3py.LoadError) as ei:
        b3py.load(data, names, **kw)
    return ei.value.problems


def tree_of(nodes, root="a"):
    return {"version": "0.3.0", "scope": "tree", "root": root, "nodes": nodes}


class TestBadInput:
    def test_invalid_json_has_line_and_column(self, tmp_path):
        p = tmp_path / "bad.json"
        p.write_text('{\n  "root": "a",\n  "nodes": {,}\n}')
        (pr,) = problems(p)
        assert pr.file == str(p) and "line 3, column 13" in pr.message

    def test_missing_file(self):
        (pr,) = problems("/nonexistent/tree.json")
        assert "no such file" in pr.message

    def test_wrong_types_are_all_reported_with_pointers(self):
        data = tree_of({"a": {"id": "a", "name": 5, "children": "b"},
                        "b": {"id": "b", "name": "Succeeder", "title": 3}})
        got = {(p.pointer, p.message) for p in problems(data)}
        assert ("/nodes/a/name", "expected string, got 5") in got
        assert ("/nodes/a/children", 'expected array or null, got "b"') in got
        assert ("/nodes/b/title", "expected string or null, got 3") in got

    def test_unknown_name_suggests(self):
        (pr,) = problems(tree_of({"a": {"id": "a", "name": "Sequnce"}}))
        assert pr.pointer == "/nodes/a/name" and "did you mean 'Sequence'" in pr.message

    def test_declared_category_must_match_registered_class(self):
        data = tree_of({"a": {"id": "a", "name": "Shoot"}})
        data["custom_nodes"] = [{"name": "Shoot", "category": "condition"}]
        (pr,) = problems(data, {"Shoot": ok()})
        assert "declared in custom_nodes as a condition" in pr.message

    def test_structure_defects_in_one_pass(self):
        data = tree_of({
            "a": {"id": "a", "name": "Sequence", "children": ["b", "zz", "c"]},
            "b": {"id": "b", "name": "Inverter", "children": ["c"]},
            "c": {"id": "c", "name": "Succeeder", "child": "b"},
            "d": {"id": "d", "name": "Priority", "children": ["c"]},
            "e": {"id": "e", "name": "MaxTime", "properties": {"maxTime": 0}, "child": "f"},
            "f": {"id": "f", "name": "Succeeder"},
        })
        got = {p.pointer: p.message for p in problems(data)}
        assert "no node with id 'zz'" in got["/nodes/a/children/1"]
        assert "only composites have children" in got["/nodes/b/children"]
        assert "only decorators have a child" in got["/nodes/c/child"]
        assert "two parents" in got["/nodes/d/children/0"]

    def test_dangling_root(self):
        (pr,) = problems(tree_of({"a": {"id": "a", "name": "Succeeder"}}, root="x"))
        assert pr.pointer == "/root"

    def test_cycle(self):
        data = tree_of({"a": {"id": "a", "name": "Sequence", "children": ["b"]},
                        "b": {"id": "b", "name": "Inverter", "child": "a"}})
        # a has parent b, and is the root: reachable cycle
        msgs = [p.message for p in problems(data)]
        assert any("cycle" in m for m in msgs)

    def test_subtree_cycle(self):
        proj = {"scope": "project", "selectedTree": "t1", "trees": [
            {"id": "t1", "title": "One", "root": "a", "nodes": {"a": {"id": "a", "name": "t2"}}},
            {"id": "t2", "title": "Two", "root": "b", "nodes": {"b": {"id": "b", "name": "t1"}}}]}
        msgs = [p.message for p in problems(proj)]
        assert any("subtree reference cycle" in m for m in msgs)

    def test_property_out_of_range(self):
        data = tree_of({"a": {"id": "a", "name": "MaxTime", "properties": {"maxTime": 0},
                              "child": "b"}, "b": {"id": "b", "name": "Succeeder"}})
        (pr,) = problems(data)
        assert pr.pointer == "/nodes/a/properties/maxTime"
        assert "obligatory" in pr.message
        data["nodes"]["a"]["properties"]["maxTime"] = "soon"
        (pr,) = problems(data)
        assert "expected a number" in pr.message

    def test_editor_default_maxtime_zero_is_an_error_in_compat_too(self):
        data = tree_of({"a": {"id": "a", "name": "MaxTime", "properties": {"maxTime": 0}}})
        assert problems(data, compat="behavior3js")[0].pointer == "/nodes/a/properties/maxTime"

    def test_forever_repeater_over_succeeder(self):
        data = tree_of({"a": {"id": "a", "name": "Repeater", "properties": {"maxLoop": -1},
                              "child": "b"}, "b": {"id": "b", "name": "Succeeder"}})
        (pr,) = problems(data)
        assert pr.pointer == "/nodes/a/properties/maxLoop" and "without end" in pr.message
        data["nodes"]["b"]["name"] = "Runner"
        assert tick_once(b3py.load(data)) == RUNNING
        data["nodes"]["a"]["name"] = "RepeatUntilFailure"
        data["nodes"]["b"]["name"] = "Succeeder"
        assert "without end" in problems(data)[0].message

    def test_forever_repeater_over_a_subtree_that_only_succeeds(self):
        # the subtree's statuses come from its own tree (validated first, whatever the order
        # in the file); a tree nobody uses as a subtree is not analysed for it
        inner = {"id": "B", "title": "B", "root": "x",
                 "nodes": {"x": {"id": "x", "name": "Sequence", "children": ["y"]},
                           "y": {"id": "y", "name": "Succeeder"}}}
        outer = {"id": "A", "title": "A", "root": "r",
                 "nodes": {"r": {"id": "r", "name": "Repeater", "properties": {"maxLoop": -1},
                                 "child": "s"}, "s": {"id": "s", "name": "B"}}}
        for trees, at in (([outer, inner], 0), ([inner, outer], 1)):
            proj = {"version": "0.3.0", "scope": "project", "selectedTree": "A",
                    "trees": trees, "custom_nodes": []}
            errors, _, _ = b3py.validate(json.dumps(proj))
            assert [(p.pointer, "without end" in p.message) for p in errors] == [
                (f"/trees/{at}/nodes/r/properties/maxLoop", True)], errors
            inner["nodes"]["y"]["name"] = "Runner"  # now the loop can end (RUNNING)
            assert b3py.validate(json.dumps(proj))[0] == []
            inner["nodes"]["y"]["name"] = "Succeeder"

    def test_too_deep(self):
        n = b3py.loader.max_depth() + 5
        nodes = {f"n{i}": {"id": f"n{i}", "name": "Inverter", "child": f"n{i+1}"}
                 for i in range(n)}
        nodes[f"n{n}"] = {"id": f"n{n}", "name": "Succeeder"}
        (pr,) = problems(tree_of(nodes, "n0"))
        assert "levels deep" in pr.message

    def test_not_a_behavior3_file(self):
        (pr,) = problems({"hello": 1})
        assert "not a Behavior3 file" in pr.message

    def test_constructor_failure_is_reported_not_raised(self):
        class Boom(b3py.Action):
            def __init__(self, **kw):
                raise ZeroDivisionError("nope")
        (pr,) = problems(tree_of({"a": {"id": "a", "name": "Boom"}}), {"Boom": Boom})
        assert "ZeroDivisionError" in pr.message

    def test_validate_reports_warnings_and_errors(self):
        errors, warnings, fmt = b3py.validate(
            sample("editor-0.3.0_tree_orphans-childless-decorator.json"))
        assert fmt == "editor-0.3 tree"
        assert [e.pointer for e in errors] == ["/nodes/" + next(
            k for k, v in json.loads(sample("editor-0.3.0_tree_orphans-childless-decorator.json")
                                     .read_text())["nodes"].items() if v["name"] == "HasAmmo")
            + "/name"]
        assert len(warnings) == 5
        errors, _, _ = b3py.validate(sample("editor-0.3.0_tree_orphans-childless-decorator.json"),
                                     declared=True)
        assert errors == []


class TestWriting:
    @pytest.mark.parametrize("name", ["editor-0.3.0_tree_all-builtin-nodes.json",
                                      "editor-0.3.0_tree_mouse-connected.json",
                                      "editor-0.3.0_tree_orphans-childless-decorator.json",
                                      "editor-0.3.0_project_3-trees-subtree.json",
                                      "editor-0.1.x_tree_behavior3py-test_serialization.json"])
    def test_round_trip(self, name, tmp_path):
        src = b3py.load(sample(name), declared=True)
        out = tmp_path / "out.json"
        b3py.save(src, out)
        again = b3py.load(out, declared=True)
        assert self.shape(again) == self.shape(src)
        data = json.loads(out.read_text())
        trees = data["trees"] if data["scope"] == "project" else [data]
        for t in trees:
            assert all("display" in n for n in t["nodes"].values())
        if "orphans" in name:
            orig = json.loads(sample(name).read_text())
            assert set(data["nodes"]) == set(orig["nodes"])
        if "all-builtin" in name:
            orig = json.loads(sample(name).read_text())
            for k, n in orig["nodes"].items():
                assert data["nodes"][k]["display"] == n["display"]
                assert data["nodes"][k].get("children") == n.get("children")
                assert data["nodes"][k]["properties"] == n["properties"]
        b3py.save(again, tmp_path / "again.json")
        assert json.loads((tmp_path / "again.json").read_text()) == data

    @staticmethod
    def shape(tree):
        return [(type(n).name, n.id, n.title, n.description, n.properties,
                 [c.id for c in n.children], n.child.id if n.child else None)
                for n in tree.nodes()]

    def test_python_built_tree_gets_a_layout(self):
        tree = b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder(), b3py.Inverter(b3py.Failer())]))
        d = tree.dump()
        assert d["version"] == "0.3.0" and d["scope"] == "tree"
        ys = [d["nodes"][c]["display"]["y"] for c in d["nodes"][d["root"]]["children"]]
        assert ys == sorted(ys) and len(set(ys)) == 2
        assert all(n["display"]["x"] % 12 == 0 for n in d["nodes"].values())
        assert tick_once(b3py.load(d)) == SUCCESS  # Inverter(Failer) succeeds

    def test_custom_nodes_are_declared(self):
        data = tree_of({"a": {"id": "a", "name": "Parallel", "children": []}})
        d = b3py.load(data).dump()
        assert [c["name"] for c in d["custom_nodes"]] == ["Parallel"]
        assert d["custom_nodes"][0]["properties"] == {"minSuccess": -1, "minFailure": 1}

    def test_project_dump_lists_used_trees_first(self):
        tree = b3py.load(sample("editor-0.3.0_project_forward-subtree-ref.json"))
        d = tree.dump()
        assert d["scope"] == "project"
        assert [t["title"] for t in d["trees"]] == ["Sub", "Main"]
        assert d["selectedTree"] == d["trees"][-1]["id"]


def test_mutated_editor_files_raise_only_b3py_errors(tmp_path):
    """Fuzz: mutations of real editor files never leak a foreign exception from validate, load,
    drawing, dump, save (and reloading what was saved), ticking or Q-table round trips."""
    from b3py.display import dot, render
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
    out = tmp_path / "saved.json"
    qt_out = tmp_path / "qtables.json"

    bases = [json.loads(sample(n).read_text()) for n in (
        "editor-0.3.0_tree_all-builtin-nodes.json", "editor-0.3.0_project_3-trees-subtree.json",
        "editor-0.1.x_tree_behavior3py-test_serialization.json",
        "editor-0.3.0_tree_orphans-childless-decorator.json")]
    # the hostile shapes of issue 13 as seeds too (parsed by Python's json: surrogates and all)
    hostile = Path(__file__).resolve().parent / "data" / "hostile"
    bases += [json.loads((hostile / n).read_text()) for n in (
        "dunder-source.json", "terminal-escape.json", "huge-integer.json", "duplicate-keys.json",
        "lone-surrogate.json", "qtable-escape.json", "repeater-forever-1e308.json")]
    import importlib.util
    spec = importlib.util.spec_from_file_location("make_hostile", hostile.parents[2] / "tools" /
                                                  "make_hostile.py")
    make_hostile = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_hostile)
    bases += [make_hostile.exponential(6), make_hostile.chain(12)]
    values = st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.floats(),
                       st.sampled_from([10 ** 400, -(10 ** 400), 1e308, "\x1b[2J", "y"]),
                       st.text(max_size=5), st.lists(st.text(max_size=3), max_size=3),
                       st.dictionaries(st.sampled_from(["x", "y", "z"]), st.integers(), max_size=2))

    # the same examples on every run (CI must not turn red on a draw); B3PY_FUZZ_RANDOM=1 explores
    @settings(max_examples=int(os.environ.get("B3PY_FUZZ", 300)), deadline=None,
              derandomize=not os.environ.get("B3PY_FUZZ_RANDOM"),
              suppress_health_check=list(HealthCheck))
    @given(st.integers(0, len(bases) - 1), st.lists(st.tuples(st.integers(0, 10**6), values,
                                                               st.sampled_from(["set", "del", "ref"])),
                                                     min_size=1, max_size=4),
           st.booleans())
    def check(which, muts, compat):
        data = copy.deepcopy(bases[which])
        for pick, value, op in muts:  # "ref" points a reference at some other node id
            if not mutate(data, pick, value, op):
                break
        errors, warnings, _ = b3py.validate(data, declared=compat)  # never raises
        try:  # show's path: unknown names drawn as stand-ins
            drawn = b3py.load(data, declared=True, draw=True, warn=False, qtables=False)
            render(drawn)
            render(drawn, ascii_only=True)
            dot(drawn)
        except b3py.B3Error:
            pass
        try:
            tree = b3py.load(data, declared=True, compat="behavior3js" if compat else None,
                             warn=False, qtables=False)
        except b3py.B3Error:
            return
        render(tree)
        tree.dump()
        try:
            b3py.save(tree, out)
        except b3py.B3Error:
            pass
        else:
            again = b3py.load(out, declared=True, warn=False, qtables=False,  # what we wrote loads
                              compat="behavior3js" if compat else None)
            assert render(again)
        tree.tick_budget = 10_000  # the 1e308 Repeater: a short budget keeps the fuzz fast
        bb = b3py.Blackboard()
        for _ in range(3):
            tree.tick(None, bb)
        b3py.qtable.save(tree, qt_out)
        b3py.qtable.load(tree, qt_out)

    check()


def test_entry_point_plugins_are_registered(monkeypatch):
    import importlib.metadata as md

    class Plugged(b3py.Action):
        def tick(self, tick):
            return SUCCESS

    class EP:
        name, value = "demo", "demo.nodes:NODES"

        def load(self):
            return [Plugged]

    monkeypatch.setattr(md, "entry_points", lambda group=None: [EP()] if group == "b3py.nodes"
                        else [])
    tree = b3py.load({"root": "a", "nodes": {"a": {"id": "a", "name": "Plugged"}}})
    assert tick_once(tree) == SUCCESS


def test_one_tree_serves_many_agents_without_copies():
    tree = b3py.BehaviorTree(b3py.Sequence([b3py.MemSequence([b3py.Runner()])]))
    boards = [b3py.Blackboard() for _ in range(1000)]
    for bb in boards:
        assert tree.tick(None, bb) == RUNNING
    assert len(tree) == 3
    mem = boards[0]._trees[tree.id]
    assert len(mem.flags) == 3 and len(mem.open_nodes) == 3


def test_schema_and_structure_problems_in_one_pass():
    data = tree_of({"a": {"id": "a", "name": "Sequence", "children": ["b", "c"], "title": 7},
                    "b": {"id": "b", "name": 3},
                    "c": {"id": "c", "name": "Sequnce"}})
    got = {p.pointer: p.message for p in problems(data)}
    assert got["/nodes/a/title"] == "expected string or null, got 7"
    assert got["/nodes/b/name"] == "expected string, got 3"
    assert "did you mean 'Sequence'" in got["/nodes/c/name"]
    assert len(got) == 3  # the bad-named node b is not reported again as a dangling child


def test_declared_properties_cannot_hide_node_methods():
    data = tree_of({"a": {"id": "a", "name": "Gate", "properties": {"check": 1, "open": 2}}})
    data["custom_nodes"] = [{"name": "Gate", "category": "action",
                             "properties": {"check": 0, "open": 0, "width": 3}}]
    tree = b3py.load(data, declared=True)
    assert tick_once(tree) == SUCCESS
    assert tree.root.width == 3 and tree.root.properties["check"] == 1
    with pytest.raises(b3py.RegistryError, match="reserved"):
        class Bad(b3py.Action):
            props = (b3py.Prop("check"),)


def test_deep_trees_tick_traced_and_untraced():
    """A 1,500-level MemSequence chain (over the interpreter's default recursion limit of 1,000
    frames) ticks in both drivers; the tree raises the limit to what its depth needs."""
    import sys

    class Alternate(b3py.Action):
        def tick(self, tick):
            mem = tick.memory(self)
            mem["k"] = mem.get("k", 0) + 1
            return b3py.RUNNING if mem["k"] % 2 else b3py.SUCCESS

    def chain(depth):
        node = Alternate()
        for _ in range(depth):
            node = b3py.MemSequence([Alternate(), node])
        return node

    plain, traced = b3py.BehaviorTree(chain(1500)), b3py.BehaviorTree(chain(1500))
    tr = b3py.Tracer()
    traced.trace(tr)
    assert sys.getrecursionlimit() >= 3 * 1501
    a, b = b3py.Blackboard(), b3py.Blackboard()
    got = [(plain.tick(None, a), traced.tick(None, b)) for _ in range(6)]
    assert all(x == y for x, y in got) and {x for x, _ in got} == {b3py.RUNNING}
