"""Tests written from the mutation run (tools/mutation.py, issue 26): each asserts a behaviour
that a planted one-line defect left unchanged before, in a module where one wrong line changes
what a tree means."""

from __future__ import annotations

import pytest
from helpers import FakeClock

import b3py

LEAVES = ["Succeeder", "Failer", "Runner", "Error", "Wait"]


@pytest.mark.parametrize("name", LEAVES)
def test_a_declaration_that_names_a_built_in_leaf_is_a_warning_not_an_error(name):
    """A custom_nodes entry declaring a built-in leaf as a composite: the built-in runs, and
    the file is told so with a warning (a class of the user's own would be an error)."""
    data = {"root": "a", "nodes": {"a": {"id": "a", "name": name, "properties": {}}},
            "custom_nodes": [{"name": name, "category": "composite"}]}
    errors, warnings, _ = b3py.validate(data)
    assert errors == []
    assert [w.group for w in warnings] == ["shadowed declaration"]
    assert f"{name!r} is b3py's built-in action" in warnings[0].message


def test_wait_defaults_to_zero_milliseconds():
    clock = FakeClock(100)
    tree = b3py.load({"root": "w", "nodes": {"w": {"id": "w", "name": "Wait"}}}, clock=clock)
    bb = b3py.Blackboard()
    assert tree.tick(None, bb) == b3py.RUNNING  # no time has passed: 0 ms not yet over
    clock.now += 1
    assert tree.tick(None, bb) == b3py.SUCCESS  # more than 0 ms: done


def test_wait_refuses_a_negative_time():
    with pytest.raises(b3py.LoadError, match=r"Wait\.milliseconds: must be ≥ 0, got -5"):
        b3py.load({"root": "w", "nodes": {"w": {"id": "w", "name": "Wait",
                                                "properties": {"milliseconds": -5}}}})
    b3py.load({"root": "w", "nodes": {"w": {"id": "w", "name": "Wait",
                                            "properties": {"milliseconds": 0}}}})


# ---- v2 data nodes (b3py/v2/data_nodes.py) ---------------------------------------------------
def _math(tmp_path, op, values, seed=0):
    import json

    from b3py import v2
    f = tmp_path / f"{op}.json"
    f.write_text(json.dumps({"name": op, "root": {"id": 1, "name": "Math", "args": {"op": op},
                                                  "input": ["a", "b"], "output": ["out"]}}))
    tree = v2.load(f, seed=seed)
    logs = []
    tree.context.log = lambda level, line: logs.append(line)
    for k, v in zip("ab", values):
        tree.blackboard.set(k, v)
    return tree, logs


def test_v2_math_random_ints_and_floats_stay_in_their_range(tmp_path):
    tree, _ = _math(tmp_path, "randInt", [3, 5])
    seen = set()
    for _ in range(200):
        assert tree.tick() == "success"
        seen.add(tree.blackboard.get("out"))
    assert seen == {3, 4, 5}  # both ends, nothing outside
    tree, _ = _math(tmp_path, "randFloat", [2.0, 2.5])
    got = []
    for _ in range(200):
        assert tree.tick() == "success"
        got.append(tree.blackboard.get("out"))
    assert all(2.0 <= x < 2.5 for x in got) and max(got) - min(got) > 0.3


@pytest.mark.parametrize("op", ["randInt", "randFloat"])
def test_v2_math_random_refuses_a_minimum_over_the_maximum(tmp_path, op):
    tree, logs = _math(tmp_path, op, [5, 3])
    assert tree.tick() == "failure"
    assert any("minimum value cannot be greater than maximum value" in line for line in logs)
    tree, logs = _math(tmp_path, op, [4, 4])  # equal ends are a range of one
    assert tree.tick() == "success" and tree.blackboard.get("out") == 4


def test_v2_math_pow_overflows_to_a_signed_infinity(tmp_path):
    for base, exp, want in ((-10, 401, float("-inf")), (-10, 400, float("inf")),
                            (10, 401, float("inf")), (0.5, -2001, float("inf")),
                            (-0.5, 3, -0.125)):
        tree, _ = _math(tmp_path, "pow", [base, exp])
        assert tree.tick() == "success" and tree.blackboard.get("out") == want, (base, exp)


def test_v2_setfield_past_an_arrays_end_fills_holes(tmp_path):
    import json

    from b3py import v2
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"name": "s", "root": {"id": 1, "name": "SetField", "args": {
        "field": "3", "value": "z"}, "input": ["arr", "", ""]}}))
    tree = v2.load(f)
    tree.blackboard.set("arr", ["a"])
    assert tree.tick() == "success"
    assert tree.blackboard.get("arr") == ["a", None, None, "z"]


# ---- classic decorators (b3py/core/decorators.py) -------------------------------------------
@pytest.mark.parametrize("loop, child_status", [("Repeater", b3py.SUCCESS),
                                                ("RepeatUntilFailure", b3py.SUCCESS),
                                                ("RepeatUntilSuccess", b3py.FAILURE)])
@pytest.mark.parametrize("child_nodes", [1, 2])
def test_a_loop_charges_its_childs_size_per_iteration_to_the_budget(loop, child_status,
                                                                    child_nodes):
    """maxLoop iterations of a child of n nodes cost maxLoop × n; the tick ends with ERROR when
    the budget reaches 0, so it must exceed that cost by one."""
    leaf = b3py.Succeeder if child_status == b3py.SUCCESS else b3py.Failer

    def child():
        return leaf() if child_nodes == 1 else b3py.Sequence([leaf(), leaf()]) \
            if child_status == b3py.SUCCESS else b3py.Priority([leaf(), leaf()])
    cls = getattr(b3py, loop)
    cost = 4 * (1 if child_nodes == 1 else 3)  # (a composite of two leaves: three nodes)
    for budget, want_error in ((cost + 1, False), (cost, True), (cost - 1, True)):
        tree = b3py.BehaviorTree(cls(child(), maxLoop=4))
        tree.tick_budget = budget
        status = tree.tick(None, b3py.Blackboard())
        assert (status == b3py.ERROR) is want_error, (budget, status)
        assert (tree.exhausted is not None) is want_error


def _decorated(name, props, child, compat=None, names=None):
    nodes = {"d": {"id": "d", "name": name, "properties": props, "child": "c"},
             "c": {"id": "c", **child}}
    return b3py.load({"root": "d", "nodes": nodes}, names, compat=compat)


def test_maxtime_needs_its_time_and_a_negative_one_is_a_range_error():
    leaf = {"name": "Succeeder"}
    with pytest.raises(b3py.LoadError, match=r"maxTime parameter in MaxTime decorator is an "
                                             r"obligatory parameter \(milliseconds > 0, got 0\)"):
        _decorated("MaxTime", {}, leaf)
    with pytest.raises(b3py.LoadError, match=r"MaxTime\.maxTime: must be > 0, got -5$"):
        _decorated("MaxTime", {"maxTime": -5}, leaf)
    _decorated("MaxTime", {"maxTime": -5}, leaf, compat="behavior3js")  # (as behavior3js: loads)


def test_limiter_with_a_negative_count_in_compat_mode_never_ticks_its_child():
    from helpers import Script
    tree = _decorated("Limiter", {"maxLoop": -1}, {"name": "Script", "properties": {
        "script": [1]}}, compat="behavior3js", names={"Script": Script})
    bb = b3py.Blackboard()
    assert [tree.tick(None, bb) for _ in range(3)] == [b3py.FAILURE] * 3
    assert tree.root.child.k == 0


def test_a_repeater_without_max_loop_repeats_until_its_child_runs():
    from helpers import Script
    tree = _decorated("Repeater", {}, {"name": "Script", "properties": {"script": [1, 1, 3]}},
                      names={"Script": Script})
    assert tree.tick(None, b3py.Blackboard()) == b3py.RUNNING
    assert tree.root.child.k == 3  # SUCCESS, SUCCESS, then RUNNING ends the loop


def test_a_limiter_counts_completions_from_zero():
    tree = _decorated("Limiter", {"maxLoop": 2}, {"name": "Succeeder"})
    bb = b3py.Blackboard()
    assert [tree.tick(None, bb) for _ in range(3)] == [b3py.SUCCESS, b3py.SUCCESS, b3py.FAILURE]


def test_decorator_limits_at_their_edges():
    leaf = {"name": "Succeeder"}
    _decorated("MaxTime", {"maxTime": 1}, leaf)  # > 0 ms: 1 is allowed, and 0.5
    _decorated("MaxTime", {"maxTime": 0.5}, leaf)
    _decorated("Repeater", {"maxLoop": -1}, {"name": "Runner"})  # -1: forever
    with pytest.raises(b3py.LoadError, match=r"Repeater\.maxLoop: must be ≥ -1, got -2"):
        _decorated("Repeater", {"maxLoop": -2}, leaf)
    with pytest.raises(b3py.LoadError, match="maxLoop parameter in Limiter decorator is an "
                                             "obligatory parameter"):
        _decorated("Limiter", {"maxLoop": False}, leaf)


@pytest.mark.parametrize("inner, props, leaf", [
    ("Inverter", {}, "Failer"), ("Limiter", {"maxLoop": 2}, "Succeeder"),
    ("MaxTime", {"maxTime": 10}, "Succeeder"), ("Repeater", {"maxLoop": 2}, "Succeeder"),
    ("RepeatUntilFailure", {"maxLoop": 2}, "Succeeder"),
    ("RepeatUntilSuccess", {"maxLoop": 2}, "Failer")])
def test_a_forever_loop_over_any_built_in_decorator_is_seen_at_load(inner, props, leaf):
    """The loop analysis knows what each built-in decorator can return: a Repeater forever over
    one that can only complete is refused at load (a class of the user's own could do anything)."""
    nodes = {"r": {"id": "r", "name": "Repeater", "properties": {"maxLoop": -1}, "child": "d"},
             "d": {"id": "d", "name": inner, "properties": props, "child": "l"},
             "l": {"id": "l", "name": leaf}}
    errors, _, _ = b3py.validate({"root": "r", "nodes": nodes})
    assert any("would loop without end inside one tick" in e.message for e in errors), errors
