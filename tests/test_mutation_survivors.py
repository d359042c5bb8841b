"""Tests written from the mutation run (tools/mutation.py, issue 26): each asserts a behaviour
that a planted one-line defect left unchanged before, in a module where one wrong line changes
what a tree means."""

from __future__ import annotations

import pytest
from helpers import FakeClock, run_v2_oracle

import b3py
from b3py.v2.runtime import Context, Tree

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


# ---- b3py/core/composites.py (the seeded sample of 40, seed 1) --------------------------------
class _Returns(b3py.Action):
    """A leaf returning what its ``value`` property says (a status, or anything)."""

    name = "Returns"
    props = (b3py.Prop("value", b3py.Json(), 1),)

    def tick(self, tick):
        return self.value


def _parallel(statuses, **props):
    nodes = {"p": {"id": "p", "name": "Parallel", "properties": props,
                   "children": [f"c{i}" for i in range(len(statuses))]}}
    for i, s in enumerate(statuses):
        nodes[f"c{i}"] = {"id": f"c{i}", "name": "Returns", "properties": {"value": s}}
    return b3py.load({"root": "p", "nodes": nodes}, {"Returns": _Returns})


S, F, R, E = (int(x) for x in (b3py.SUCCESS, b3py.FAILURE, b3py.RUNNING, b3py.ERROR))


@pytest.mark.parametrize("statuses, props, want", [
    ([S, S, S], {"minSuccess": 1}, b3py.SUCCESS),       # more successes than needed
    ([F, F], {"minSuccess": 0}, b3py.SUCCESS),          # none needed: success at once
    ([F, R], {"minSuccess": 0, "minFailure": 1}, b3py.SUCCESS),
    ([S, F], {"minSuccess": -1}, b3py.FAILURE),         # all needed
    ([0, S], {}, b3py.ERROR),                           # not a status: an error, not a failure
    ([R, R], {"minSuccess": 1, "minFailure": 2}, b3py.RUNNING),
])
def test_parallel_counts_exactly(statuses, props, want):
    tree = _parallel(statuses, **props)
    assert tree.tick(None, b3py.Blackboard()) == want


@pytest.mark.parametrize("props, message", [
    ({"minFailure": 0}, "Parallel.minFailure: must be ≥ 1, got 0"),
    ({"minSuccess": -2}, "Parallel.minSuccess: must be ≥ -1, got -2"),
])
def test_parallel_refuses_counts_out_of_range(props, message):
    with pytest.raises(b3py.LoadError, match=message):
        _parallel([S], **props)


@pytest.mark.parametrize("name", ["MemSequence", "MemPriority"])
def test_a_mem_composite_ticked_without_its_driver_starts_at_its_first_child(name):
    """A user's composite may call a child's ``tick`` hook itself: with no open flag set, a
    Mem composite starts at its first child, not its last."""
    first = S if name == "MemSequence" else F
    ran = []

    class Log(b3py.Action):
        def tick(self, tick):
            ran.append(self.title)
            return b3py.RUNNING if self.title == "b" else first
    tree = b3py.BehaviorTree(getattr(b3py, name)(children=[Log(title="a"), Log(title="b"),
                                                           Log(title="c")]))
    from b3py.core.tick import Tick
    bb = b3py.Blackboard()
    assert tree.root.tick(Tick(tree, bb, None, tree.memory(bb))) == b3py.RUNNING
    assert ran == ["a", "b"]


@pytest.mark.parametrize("traced", [False, True])  # (compiled, and the generic driver)
@pytest.mark.parametrize("last", [F, E])
def test_a_wide_mem_sequence_that_ends_keeps_no_running_child(last, traced):
    """Past index 254 a MemSequence keeps its running child in the node's memory: a child that
    fails or errs there ends the node, and nothing is kept (only RUNNING is resumed)."""
    nodes = {"m": {"id": "m", "name": "MemSequence", "children": [f"c{i}" for i in range(300)]}}
    for i in range(300):
        nodes[f"c{i}"] = {"id": f"c{i}", "name": "Returns",
                          "properties": {"value": last if i == 280 else S}}
    tree = b3py.load({"root": "m", "nodes": nodes}, {"Returns": _Returns})
    if traced:
        tree.trace(b3py.Tracer())
    bb = b3py.Blackboard()
    assert tree.tick(None, bb) == last
    assert "runningChild" not in tree.memory(bb).nodes.get("m", {})


# ---- b3py/learning/nodes.py (the seeded sample of 40, seed 1) ---------------------------------
def test_typed_state_values_keep_their_json_types_nested_and_back():
    from b3py.learning.nodes import plain, state_key
    assert state_key([(True, 2.0)]) != state_key([(1, 2)])  # a pair inside is typed too
    assert plain(state_key([1.0, True, 3, [2.0, False]])) == [1.0, True, 3, [2.0, False]]
    assert type(plain(state_key([1.0]))[0]) is float


def _learner(epsilon, q=None, seed=0):
    from b3py.core.tick import Tick
    node = b3py.LearningAction(actions="a,b,c", perform="tree.act", state="", epsilon=epsilon)
    tree = b3py.BehaviorTree(node)
    node.seed(seed)
    bb = b3py.Blackboard()
    return node, Tick(tree, bb, None, tree.memory(bb))


def test_epsilon_is_the_share_of_exploring_decisions():
    node, t = _learner(0.3)
    seen = []
    node.listeners.append(lambda n, info: seen.append(info["explored"]))
    for _ in range(4000):
        node.decide(t, ())
    assert 0.27 < sum(seen) / len(seen) < 0.33


def test_greedy_ties_are_broken_between_equal_values_made_apart():
    node, t = _learner(0.0)
    node.q[()] = [float("1.5"), 0.75 * 2, 0.0]  # equal values, different float objects
    picks = {node.decide(t, ()) for _ in range(200)}
    assert picks == {0, 1}


def test_an_intra_option_update_reports_the_target_it_used():
    """Every traced update satisfies new = old + α(target − old)."""
    from b3py.runs import scenarios
    scn = scenarios.make("fire-2")
    tree = b3py.load(str(b3py.trees.tree_path("fire-scenario-2.json")),
                     b3py.Registry(scn.nodes()), seed=1)
    for n in b3py.learning.learning_nodes(tree):
        n.intraOption = True
    tr = b3py.Tracer()
    tree.trace(tr)
    world, bb = scn.reset(1), b3py.Blackboard()
    ups = []
    for _ in range(60):
        world.begin_tick()
        tree.tick(world, bb)
        ups += tr.updates
        tr.take()
    assert ups
    for u in ups:
        node = next(n for n in tree.nodes() if n.id == u["node"])
        assert u["new"] == pytest.approx(u["old"] + node.alpha * (u["target"] - u["old"]))


# ---- b3py/v2/nodes.py (the seeded sample of 40, seed 1) ---------------------------------------
def _v2_case(root, ticks=6, dt=0.5, events=None):
    return {"tree": {"name": "t", "root": root}, "ticks": ticks, "dt": dt, "events": events or {}}


def test_v2_delay_and_switch_corners_as_behavior3_1_3_0_does():
    """A Delay with no delay (0 s), and a Switch whose first cases' conditions fail (it must
    go on to the next case, each once), compared tick for tick with 1.3.0."""
    from test_v2_runtime import Gen, _compare, run_theirs
    g = Gen(5)
    log = lambda m: g.node("Log", args={"message": m, "level": "info"})  # noqa: E731
    cases = [
        _v2_case(g.node("Sequence", [g.node("Delay", [log("fired")]), log("after")])),
        _v2_case(g.node("Switch", [g.node("Case", [g.node("JustFailure"), log("a")]),
                                   g.node("Case", [g.node("JustFailure"), log("b")]),
                                   g.node("Case", [g.node("JustFailure"), log("c")]),
                                   g.node("Case", [g.node("JustSuccess"), log("d")])]), ticks=2),
        _v2_case(g.node("Switch", [g.node("Case", [g.node("JustFailure"), log("a")]),
                                   g.node("Case", [g.node("JustFailure"), log("b")]),
                                   g.node("Case", [g.node("Wait", args={"time": 0.5}),
                                                   log("c")])]), ticks=3),
        # a child's "error" ends a retry (the status read from a file: not an interned string)
        _v2_case(g.node("RetryUntilSuccess", [g.node("Script", args={"seq": ["running", "error"]},
                                                     output=["a"])], args={"count": 3}),
                 ticks=4),
        # a delayed child that runs: its stack is dropped after the callback
        _v2_case(g.node("Sequence", [g.node("Delay", [g.node("Script", args={
            "seq": ["running", "success"]}, output=["a"])], args={"delay": 0.5}), log("x")]),
            ticks=4),
    ]
    theirs = run_theirs(cases)
    assert all(t["ok"] for t in theirs), theirs
    assert not _compare(cases, theirs)
    lines = [x for t in theirs[0]["ticks"][:1] for x in t["lines"]]
    assert any("fired" in x for x in lines)  # (fired in the update after the first tick)
    assert theirs[1]["ticks"][0]["lines"] == ["behavior3 -> info: d "]
    assert [x for t in theirs[2]["ticks"] for x in t["lines"]] == ["behavior3 -> info: c "]


def test_v2_parallel_and_race_take_any_number_of_children():
    from b3py.v2.nodes import BUILTINS
    assert BUILTINS["Parallel"].descriptor()["children"] == -1
    assert BUILTINS["Race"].descriptor()["children"] == -1


def test_v2_builtins_declare_the_type_and_arity_behavior3_1_3_0_registers():
    """Every built-in's name, type and number of children (what a tree is warned about at
    load) as npm behavior3 1.3.0 registers them (Switch takes any number of Case children;
    Math declares none, so children under it are not warned about)."""
    from b3py.v2.nodes import BUILTINS
    theirs = run_v2_oracle("run_defs.mjs", None)
    assert sorted(theirs) == sorted(BUILTINS)
    ours = {k: {f: BUILTINS[k].descriptor().get(f) for f in ("name", "type", "children")}
            for k in theirs}
    want = {k: {f: d.get(f) for f in ("name", "type", "children")} for k, d in theirs.items()}
    assert ours == want


def test_v2_wait_random_spreads_on_both_sides_of_its_time():
    """``random: r`` moves the wait uniformly within ±r/2 of ``time`` (r = 2 here: with r = 1 a
    power in place of the product would change nothing)."""
    from b3py.v2.nodes import BUILTINS
    ends = []
    for seed in range(60):
        ctx = Context(dict(BUILTINS), seed=seed)
        root = ctx.create({"id": "1", "name": "Wait", "args": {"time": 1.0, "random": 2.0},
                           "input": [], "output": [], "children": []}, "t")
        tree = Tree(ctx, root, "t")
        tree.tick()
        ends.append(tree.blackboard.get(root.yield_key))
    assert min(ends) >= 0.0 and max(ends) <= 2.0
    assert min(ends) < 0.6 and max(ends) > 1.4


def test_v2_listen_puts_the_events_arguments_in_its_outputs():
    from b3py.v2.nodes import BUILTINS
    ctx = Context(dict(BUILTINS))
    root = ctx.create({"id": "1", "name": "Listen", "args": {"event": "hit"}, "input": [],
                       "output": ["who", "dmg", "kind", "none"],
                       "children": [{"id": "2", "name": "JustSuccess", "args": {}, "input": [],
                                     "output": [], "children": []}]}, "t")
    tree = Tree(ctx, root, "t")
    tree.tick()
    ctx.dispatch("hit", None, 7, "fire")
    bb = tree.blackboard
    assert (bb.get("dmg"), bb.get("kind"), bb.get("none")) == (7, "fire", None)


# ---- b3py/v2/runtime.py (the seeded sample of 40, seed 1) -------------------------------------
def _v2(cfg, lines=None, **ctx_kw):
    from b3py.v2.nodes import BUILTINS
    ctx = Context(dict(BUILTINS), log=(lambda lv, ln: lines.append((lv, ln))) if lines is not None
                  else None, **ctx_kw)
    return ctx, Tree(ctx, ctx.create(cfg, "t"), "t")


def _n(id_, name, children=(), **args):
    return {"id": id_, "name": name, "args": args, "input": [], "output": [],
            "children": list(children)}


def test_v2_timers_fire_in_time_order_and_equal_times_in_the_order_set():
    ctx, _ = _v2(_n("1", "JustSuccess"))
    fired = []
    ctx.delay(2, lambda: fired.append("two"), None)
    ctx.delay(1, lambda: fired.append("one"), None)
    ctx.delay(1, lambda: fired.append("one again"), None)
    ctx.update(5)
    assert fired == ["one", "one again", "two"]
    fired.clear()  # a later timer set after an earlier one goes behind it
    ctx.delay(1, lambda: fired.append("one"), None)
    ctx.delay(3, lambda: fired.append("three"), None)
    ctx.delay(2, lambda: fired.append("two"), None)
    ctx.update(1)
    assert fired == ["one"]
    ctx.update(1)
    assert fired == ["one", "two"]
    ctx.update(1)
    assert fired == ["one", "two", "three"]


def test_v2_trees_are_numbered_one_by_one_and_any_arity_is_not_warned_about():
    """A tree's id (in debug lines: tree_id) counts the trees made, as 1.3.0's does; a node
    declared with any number of children (-1: Sequence) loads with no warning."""
    lines = []
    ctx = Context(log=lambda level, line: lines.append(line))
    root = ctx.create(_n("1", "Sequence", [_n(str(i), "JustSuccess") for i in range(2, 6)]), "t")
    assert lines == []
    a, b = Tree(ctx, root, "t"), Tree(ctx, root, "t")
    assert b.id == a.id + 1


def test_v2_events_reach_their_own_target_and_off_removes_one_tag_only():
    ctx, _ = _v2(_n("1", "JustSuccess"))
    got = []
    ctx.on("hit", "a", lambda *x: got.append("a"), "tag-a")
    ctx.on("hit", "b", lambda *x: got.append("b"), "tag-b")
    ctx.dispatch("hit", "a")
    assert got == ["a"]
    ctx.on("hit", "a", lambda *x: got.append("a2"), "tag-b")
    ctx.off("hit", "tag-a")
    ctx.dispatch("hit", "a")
    assert got == ["a", "a2"]


def test_v2_children_counts_are_checked_as_1_3_0_does():
    lines = []
    _v2(_n("1", "Wait", [_n("2", "JustSuccess")], time=1), lines)
    assert lines[-1][1].endswith("no children is required")
    _v2(_n("1", "Invert", [_n("2", "JustSuccess"), _n("3", "JustFailure")]), lines)
    assert lines[-1][1].endswith("exactly 1 children")
    with pytest.raises(Exception, match="at least 1 children are required"):
        _v2(_n("1", "Invert"))


def test_v2_a_running_tree_interrupted_between_ticks_stops():
    _, tree = _v2(_n("1", "Sequence", [_n("2", "Wait", time=5)]))
    assert tree.tick() == "running" and len(tree.stack)
    tree.interrupt()
    assert tree.status == "interrupted" and not len(tree.stack)


def test_v2_a_detached_tracer_no_longer_collects_log_lines():
    lines = []
    _, tree = _v2(_n("1", "Log", message="hi", level="info"), lines)
    tr = b3py.Tracer()
    tree.trace(tr)
    tree.tick()
    assert [x["line"] for x in tr.logs] == ["behavior3 -> info: hi "]
    tree.trace(None)
    tree.tick()
    assert len(tr.logs) == 1 and len(lines) == 2  # (still logged: once a tick)


def test_v2_a_loop_past_its_budget_ends_the_tick_with_error_naming_the_path():
    _, tree = _v2(_n("1", "Sequence", [_n("2", "Repeat", [_n("3", "JustSuccess")], count=1000)]))
    tree.tick_budget = 50
    assert tree.tick() == "error"
    assert "budget of 50 node executions" in tree.exhausted
    assert "Sequence#1 > Repeat#2" in tree.exhausted


def test_v2_debug_logging_indents_each_node_by_its_depth():
    lines = []
    _, tree = _v2(_n("1", "Sequence", [_n("2", "JustSuccess")]), lines)
    tree.debug = True
    tree.tick()
    debug = [ln for _, ln in lines if "[DEBUG]" in ln]
    assert debug[0].startswith("[DEBUG] behavior3 ->  JustSuccess:")  # one level deep
    assert debug[1].startswith("[DEBUG] behavior3 -> Sequence:")


# ---- b3py/classic/formats.py (the seeded sample of 40, seed 1) --------------------------------
@pytest.mark.parametrize("data, fmt", [
    ({"root": "a", "nodes": {"a": {"id": "a", "name": "Succeeder"}}}, "behavior3js dump"),
    ({"id": "t", "root": "a", "nodes": {"a": {"id": "a", "name": "Succeeder", "parameters": {},
                                               "display": {"x": 0, "y": 0}}}}, "editor-0.1 tree"),
    ({"id": "t", "root": "a", "nodes": {"a": {"id": "a", "name": "Succeeder",
                                               "display": {"x": 0, "y": 0}}}}, "editor-0.3 tree"),
    ({"root": "a", "nodes": {}, "scope": "tree"}, "editor-0.3 tree"),
    ({"root": "a", "nodes": {}, "version": "0.3.0"}, "editor-0.3 tree"),
    ({"trees": []}, "editor-0.3 project"),            # no scope: its trees say it
    ({"scope": "project"}, "editor-0.3 project"),
])
def test_formats_are_told_apart_by_their_content(data, fmt):
    from b3py.classic.formats import detect
    assert detect(json_copy(data)) == fmt


def json_copy(data):
    """As read from a file: strings made by the JSON decoder, not the program's literals."""
    import json
    return json.loads(json.dumps(data))


def test_a_file_with_schema_problems_still_gets_its_structure_checked():
    """Cleaning entries that failed the schema keeps what is good in them: a valid id is still
    compared with its key, a bad custom_nodes entry is dropped, a number as a title is left
    out (no crash), in the same pass."""
    data = {"title": "t", "root": "a", "version": "0.3.0", "custom_nodes": ["oops"],
            "nodes": {"a": {"id": "b", "name": "Sequence", "title": 5, "children": []},
                      "o": {"id": "o", "name": "Succeeder", "title": 7}}}
    errors, warnings, _ = b3py.validate(json_copy(data))
    text = "\n".join(f"{p.pointer}: {p.message}" for p in errors)
    assert "/nodes/a/id: id 'b' differs from its key 'a'" in text
    assert "/custom_nodes/0" in text and "/nodes/a/title" in text
    # the orphan is named without the title the schema refused
    assert [w.message for w in warnings if w.pointer == "/nodes/o"] == [
        "'Succeeder' node is not reachable from the root (an orphan): it is kept but never ticked"]


def test_read_document_raises_on_schema_problems_unless_lenient():
    from b3py.classic.formats import read_document
    bad = {"root": "a", "version": "0.3.0", "nodes": {"a": {"id": "a", "name": 5}}}
    with pytest.raises(b3py.LoadError):
        read_document(json_copy(bad))
    assert read_document(json_copy(bad), lenient=True).problems


def test_a_v2_tree_given_to_the_classic_reader_says_its_version():
    from b3py.classic.formats import V2TreeFile, read_document
    with pytest.raises(V2TreeFile, match=r"format, version 2\.0\): "):
        read_document(json_copy({"version": "2.0", "name": "t", "root": {"id": "1",
                                                                          "name": "Sequence"}}))


# ---- b3py/learning/qtable.py (the seeded sample of 40, seed 1) --------------------------------
def _qfile(tmp_path, states, actions=("L", "R")):
    from b3py.learning import qtable
    tree = b3py.BehaviorTree(b3py.LearningAction(id="la", actions=list(actions)))
    f = tmp_path / "q.json"
    qtable.save(tree, f)
    import json
    data = json.loads(f.read_text())
    data["nodes"]["la"]["states"] = states
    f.write_text(json.dumps(data))
    return f


def _problems(f):
    import json

    from b3py.learning import qtable
    return qtable.check(json.loads(f.read_text()), str(f))


def test_a_q_table_takes_negative_and_nested_states_and_refuses_objects(tmp_path):
    ok = [{"state": [-1.5, -3, "x", None, True], "q": [-2.5, 0.5], "n": [1, 0]},
          {"state": [[[[[[[[[[1]]]]]]]]]], "q": [0, 1], "n": [0, 0]}]  # 10 lists deep: fine
    assert _problems(_qfile(tmp_path, ok)) == []
    deep = [{"state": [json_copy([[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]])], "q": [0, 1],
             "n": [0, 0]}]
    assert [p.message for p in _problems(_qfile(tmp_path, deep))] == [
        "the state nests lists more than 16 deep"]
    bad = [{"state": [{"a": 1}], "q": [0.5, 1], "n": [1, 1]}]
    probs = _problems(_qfile(tmp_path, bad))
    assert [(p.pointer, p.message) for p in probs] == [
        ("/nodes/la/states/0/state", "expected JSON scalars or lists of them, got dict")]


def test_q_table_problems_are_short_and_stop_past_a_hundred(tmp_path):
    long = [{"state": [], "q": ["x" * 500, 1], "n": [0, 0]}]
    (p,) = _problems(_qfile(tmp_path, long))
    assert p.message.startswith("expected a number, got 'xxx") and len(p.message) == 80
    many = [{"state": [], "q": ["a", 1], "n": [0, 0]} for _ in range(150)]
    assert len(_problems(_qfile(tmp_path, many))) == 101  # every problem up to the 101st


def test_q_table_labels_name_states_by_variable_and_short_ids_in_full():
    from b3py.learning.qtable import node_label, state_label
    assert state_label({"state_names": ["hp", "target.fire"]}, [3, "x"]) == 'hp=3, fire="x"'
    assert node_label("la", {"title": "T", "name": "LearningAction"}) == \
        "T  (LearningAction, id la)"
    long = "0123456789abcdef"
    assert node_label(long, {"name": "N"}) == f"{long}  (N, id 01234567…)"


def test_a_trees_own_q_table_file_is_in_its_folder_and_must_be_its_own(tmp_path):
    from b3py.learning import qtable
    a = b3py.BehaviorTree(b3py.LearningAction(id="la", actions=["L", "R"]),
                          properties={"qtable": "brain.json"})
    f = tmp_path / "a.json"
    b3py.save(a, f)
    tree = b3py.load(str(f))
    assert qtable.files(tree) == {tmp_path / "brain.json": [tree.root]}
    qtable.save_all(tree)
    other = b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder(),
                                             b3py.LearningAction(id="la", actions=["L", "R"])]),
                              properties={"qtable": "brain.json"})
    g = tmp_path / "b.json"
    b3py.save(other, g)
    with pytest.raises(qtable.QTableError, match="belongs to another tree structure"):
        qtable.load_all(b3py.load(str(g)))
