"""One test per core node and per rule of semantics.md, in both modes where they agree."""

from __future__ import annotations

import pytest
from helpers import FakeClock, Script, trace_run

import b3py
from b3py import ERROR, FAILURE, RUNNING, SUCCESS

MODES = [None, "behavior3js"]
S, F, R, E = "SUCCESS", "FAILURE", "RUNNING", "ERROR"


def sc(*statuses, id=None):
    return Script(id=id, script=list(statuses))


def run(root, ticks=1, compat=None, clock=None):
    tree = b3py.BehaviorTree(root, compat=compat, clock=clock)
    bb = b3py.Blackboard()
    return [tree.tick(None, bb) for _ in range(ticks)]


def calls(trace, kinds=("open", "close")):
    return [[f"{e[0]}:{e[1]}" for e in t["events"] if e[0] in kinds] for t in trace]


@pytest.mark.parametrize("compat", MODES)
class TestCoreNodes:
    def test_leaves(self, compat):
        assert run(b3py.Succeeder(), compat=compat) == [SUCCESS]
        assert run(b3py.Failer(), compat=compat) == [FAILURE]
        assert run(b3py.Runner(), compat=compat) == [RUNNING]
        assert run(b3py.Error(), compat=compat) == [ERROR]

    def test_sequence(self, compat):
        assert run(b3py.Sequence([b3py.Succeeder(), b3py.Failer()]), compat=compat) == [FAILURE]
        assert run(b3py.Sequence([b3py.Succeeder(), b3py.Runner()]), compat=compat) == [RUNNING]
        assert run(b3py.Sequence([b3py.Error(), b3py.Succeeder()]), compat=compat) == [ERROR]
        assert run(b3py.Sequence([]), compat=compat) == [SUCCESS]

    def test_priority(self, compat):
        assert run(b3py.Priority([b3py.Failer(), b3py.Succeeder()]), compat=compat) == [SUCCESS]
        assert run(b3py.Priority([b3py.Failer(), b3py.Failer()]), compat=compat) == [FAILURE]
        assert run(b3py.Priority([b3py.Error(), b3py.Succeeder()]), compat=compat) == [ERROR]
        assert run(b3py.Priority([]), compat=compat) == [FAILURE]

    def test_mem_sequence_resumes_from_running_child(self, compat):
        a, b, c = sc(1, id="a"), sc(3, 1, id="b"), sc(1, id="c")
        tree = b3py.BehaviorTree(b3py.MemSequence([a, b, c], id="m"), compat=compat)
        trace = trace_run(tree, 2)
        assert [t["status"] for t in trace] == [R, S]
        assert ["enter", "a"] not in trace[1]["events"]
        assert a.k == 1 and b.k == 2 and c.k == 1

    def test_mem_priority_resumes_from_running_child(self, compat):
        a, b = sc(2, id="a"), sc(3, 1, id="b")
        tree = b3py.BehaviorTree(b3py.MemPriority([a, b]), compat=compat)
        assert [t["status"] for t in trace_run(tree, 2)] == [R, S]
        assert a.k == 1
        assert run(b3py.MemPriority([]), compat=compat) == [FAILURE]
        assert run(b3py.MemSequence([]), compat=compat) == [SUCCESS]

    @pytest.mark.parametrize("compiled", [True, False])
    def test_mem_running_child_reads_and_writes_through_the_blackboard(self, compat, compiled):
        # the running child lives in the node's open flag; behavior3js's key still reads it
        a, b, c = sc(1, id="a"), sc(3, 1, id="b"), sc(1, id="c")
        m = b3py.MemSequence([a, b, c], id="m")
        tree = b3py.BehaviorTree(b3py.Sequence([m], id="top"), compat=compat)
        tree.compiled = compiled
        tree._wire()
        bb = b3py.Blackboard()
        assert tree.tick(None, bb) == RUNNING
        assert bb.get("runningChild", tree.id, "m") == 1
        bb.set("isOpen", True, tree.id, "m")  # (already open: the running child stays)
        assert bb.get("runningChild", tree.id, "m") == 1 and bb.get("isOpen", tree.id, "m")
        bb.set("runningChild", 2, tree.id, "m")  # resume at c
        assert tree.tick(None, bb) == SUCCESS
        assert (a.k, b.k, c.k) == (1, 1, 1)
        assert bb.get("isOpen", tree.id, "m") is False
        assert bb.get("runningChild", tree.id, "m") is None  # closed: nothing kept
        assert tree.memory(bb).nodes == {}  # no per-agent dict for it

    @pytest.mark.parametrize("compiled", [True, False])
    @pytest.mark.parametrize("cls", ["MemSequence", "MemPriority"])
    def test_mem_composite_resumes_past_the_flag_byte(self, compat, compiled, cls):
        # from child 254 on the index does not fit the flag: it goes to node memory
        go_on = 1 if cls == "MemSequence" else 2
        for at in (3, 253, 254, 299):
            kids = [sc(go_on, id=f"k{j}") for j in range(300)]
            kids[at] = sc(3, 3, go_on, id=f"k{at}")
            tree = b3py.BehaviorTree(getattr(b3py, cls)(kids, id="m"), compat=compat)
            tree.compiled = compiled
            tree._wire()
            bb = b3py.Blackboard()
            assert [tree.tick(None, bb) for _ in range(3)] == [RUNNING, RUNNING, go_on]
            assert bb.get("runningChild", tree.id, "m") is None or at >= 254
            assert [k.k for k in kids] == [3 if j == at else 1 for j in range(300)], at
            tree.tick(None, bb)
            assert bb.get("runningChild", tree.id, "m") == at
            assert (kids[0].k, kids[at].k) == (2, 4)

    def test_a_subclass_of_mem_sequence_resumes_under_a_compiled_parent(self, compat):
        class Mine(b3py.MemSequence):
            pass

        a, b = sc(1, id="a"), sc(3, 3, 1, id="b")
        tree = b3py.BehaviorTree(b3py.Sequence([Mine([a, b])]), compat=compat)
        bb = b3py.Blackboard()
        assert [tree.tick(None, bb) for _ in range(3)] == [RUNNING, RUNNING, SUCCESS]
        assert (a.k, b.k) == (1, 3)

    def test_inverter(self, compat):
        assert run(b3py.Inverter(b3py.Succeeder()), compat=compat) == [FAILURE]
        assert run(b3py.Inverter(b3py.Failer()), compat=compat) == [SUCCESS]
        assert run(b3py.Inverter(b3py.Runner()), compat=compat) == [RUNNING]
        assert run(b3py.Inverter(b3py.Error()), compat=compat) == [ERROR]

    @pytest.mark.parametrize("cls", ["Inverter", "Limiter", "MaxTime", "Repeater",
                                     "RepeatUntilFailure", "RepeatUntilSuccess"])
    def test_decorator_without_child_is_error(self, compat, cls):
        kw = {"maxTime": 10} if cls == "MaxTime" else {}
        assert run(getattr(b3py, cls)(**kw), compat=compat) == [ERROR]

    def test_repeater_loops_inside_one_tick(self, compat):
        f = sc(2)
        assert run(b3py.Repeater(f, maxLoop=3), compat=compat) == [FAILURE]
        assert f.k == 3
        s = sc(1, 3)
        tree = b3py.BehaviorTree(b3py.Repeater(s, maxLoop=3), compat=compat)
        bb = b3py.Blackboard()
        assert tree.tick(None, bb) == RUNNING
        assert s.k == 2  # S counted, then R leaves the loop

    def test_repeat_until_failure_and_success(self, compat):
        assert run(b3py.RepeatUntilFailure(sc(1, 1, 2), maxLoop=-1), compat=compat) == [FAILURE]
        assert run(b3py.RepeatUntilFailure(sc(1), maxLoop=2), compat=compat) == [SUCCESS]
        assert run(b3py.RepeatUntilSuccess(sc(2, 2, 1), maxLoop=-1), compat=compat) == [SUCCESS]
        assert run(b3py.RepeatUntilSuccess(sc(2), maxLoop=2), compat=compat) == [FAILURE]
        # the reference's RUS(2) on F,R then F: RUNNING (i=1), then FAILURE
        assert run(b3py.RepeatUntilSuccess(sc(2, 3, 2), maxLoop=2), 2, compat=compat) == \
            [RUNNING, FAILURE]

    def test_wait_reads_the_tree_clock_with_strict_greater(self, compat):
        clock = FakeClock(100)
        tree = b3py.BehaviorTree(b3py.Wait(milliseconds=20), compat=compat, clock=clock)
        bb = b3py.Blackboard()
        got = []
        for dt in (0, 10, 10, 1):
            clock.now += dt
            got.append(tree.tick(None, bb))
        assert got == [RUNNING, RUNNING, RUNNING, SUCCESS]  # 20 is not > 20; 21 is
        clock2 = FakeClock(0)
        assert run(b3py.Wait(milliseconds=0), 1, compat, clock2) == [RUNNING]  # Wait(0)

    def test_maxtime_samples_time_before_its_child(self, compat):
        clock = FakeClock(0)

        class Slow(b3py.Action):
            def tick(self, tick):
                clock.now += 50  # time passes while the child runs
                return RUNNING

        tree = b3py.BehaviorTree(b3py.MaxTime(Slow(), maxTime=60), compat=compat, clock=clock)
        bb = b3py.Blackboard()
        assert [tree.tick(None, bb) for _ in range(3)] == [RUNNING, RUNNING, FAILURE]

    def test_parallel(self, compat):
        P = b3py.Parallel
        assert run(P([b3py.Succeeder(), b3py.Succeeder()]), compat=compat) == [SUCCESS]
        assert run(P([b3py.Succeeder(), b3py.Runner()]), compat=compat) == [RUNNING]
        assert run(P([b3py.Failer(), b3py.Runner()]), compat=compat) == [FAILURE]
        assert run(P([b3py.Succeeder(), b3py.Error()]), compat=compat) == [ERROR]
        assert run(P([b3py.Succeeder(), b3py.Runner()], minSuccess=1), compat=compat) == [SUCCESS]
        assert run(P([b3py.Failer(), b3py.Failer(), b3py.Runner()], minFailure=3),
                   compat=compat) == [RUNNING]

    def test_blackboard_scopes(self, compat):
        bb = b3py.Blackboard()
        bb.set("k", 1)
        bb.set("k", 2, "t")
        bb.set("k", 3, "t", "n")
        assert (bb.get("k"), bb.get("k", "t"), bb.get("k", "t", "n")) == (1, 2, 3)
        assert bb.get("k", "", "n") == 1  # falsy scopes mean "no scope", as in behavior3js
        assert bb.get("missing") is None
        assert bb.get("openNodes", "fresh-tree") == []

    def test_driver_order_enter_open_tick_close_exit(self, compat):
        tree = b3py.BehaviorTree(b3py.Sequence([sc(1, id="a")], id="s"), compat=compat)
        ev = trace_run(tree, 1)[0]["events"]
        assert ev == [["enter", "s"], ["open", "s"], ["enter", "a"], ["open", "a"],
                      ["tick", "a", S], ["close", "a"], ["exit", "a"], ["tick", "s", S],
                      ["close", "s"], ["exit", "s"]]

    def test_abandoned_branch_closes_after_new_branch_opens(self, compat):
        # rule kept in both modes: cleanup runs after the root's exit, deepest first
        cond = sc(1, 2, id="cond")
        r1 = sc(3, id="r1")
        tree = b3py.BehaviorTree(
            b3py.Priority([b3py.Sequence([cond, b3py.Sequence([r1], id="seq2")], id="seq1"),
                           sc(3, id="r2")], id="p"), compat=compat)
        t2 = trace_run(tree, 2)[1]["events"]
        names = [f"{e[0]}:{e[1]}" for e in t2]
        assert names.index("open:r2") < names.index("close:r1")
        assert names[-2:] == ["close:r1", "close:seq2"]
        assert names.index("exit:p") < names.index("close:r1")

    def test_one_tree_many_agents(self, compat):
        r = sc(3, 1)  # the script counter is per node, the open flags per blackboard
        tree = b3py.BehaviorTree(b3py.MemSequence([r]), compat=compat)
        a, b = b3py.Blackboard(), b3py.Blackboard()
        tree.tick(None, a)
        assert a.get("isOpen", tree.id, r.id) is True
        assert b.get("isOpen", tree.id, r.id) is None or b.get("isOpen", tree.id, r.id) is False

    def test_tick_without_blackboard_is_a_clear_error(self, compat):
        tree = b3py.BehaviorTree(b3py.Succeeder(), compat=compat)
        with pytest.raises(b3py.TreeError, match="blackboard"):
            tree.tick(None, None)


class TestFixes:
    """Each fix of semantics.md: the default fixes it, compat reproduces the defect."""

    def skip_tree(self, compat):
        a = sc(2, 3, 2, id="a")
        w = b3py.Runner(id="w")
        return b3py.BehaviorTree(b3py.Priority([a, w], id="p"), compat=compat), w

    def test_A_first_divergent_node_is_closed(self):
        tree, _ = self.skip_tree(None)
        t = calls(trace_run(tree, 3))
        assert "close:w" in t[1]  # A returns RUNNING on tick 2: w is abandoned and closed
        assert "open:w" in t[2]  # and re-opened on tick 3

    def test_A_compat_skips_the_close_and_the_reopen(self):
        tree, _ = self.skip_tree("behavior3js")
        t = calls(trace_run(tree, 3))
        assert "close:w" not in t[1]
        assert "open:w" not in t[2]

    def test_B_each_activation_closed_once(self):
        for compat, closes in ((None, 1), ("behavior3js", 2)):
            b = sc(3, 1, id="b")
            tree = b3py.BehaviorTree(b3py.Sequence([sc(1, id="a"), b], id="s"), compat=compat)
            t = calls(trace_run(tree, 2))
            assert t[1].count("close:b") == closes, compat
            assert t[1].count("close:s") == closes, compat

    def test_C_finishing_node_closes_open_descendants_first(self):
        clock = FakeClock(0)
        tree = b3py.BehaviorTree(b3py.MaxTime(b3py.Runner(id="r"), id="m", maxTime=10),
                                 clock=clock)
        trace = trace_run(tree, 3, clock, step=30)
        t = calls(trace)
        assert trace[1]["status"] == F
        assert t[1] == ["close:r", "close:m"]
        assert t[2] == ["open:m", "open:r"]

    def test_C_compat_closes_the_child_in_cleanup_instead(self):
        clock = FakeClock(0)
        tree = b3py.BehaviorTree(b3py.MaxTime(b3py.Runner(id="r"), id="m", maxTime=10),
                                 clock=clock, compat="behavior3js")
        t = calls(trace_run(tree, 2, clock, step=30))
        assert t[1] == ["close:m", "close:r"]

    def test_C_parallel_closes_running_children_when_it_finishes(self):
        tree = b3py.BehaviorTree(b3py.Parallel([b3py.Runner(id="r"), sc(3, 2, id="x")],
                                               id="par", minFailure=1))
        trace = trace_run(tree, 2)
        assert trace[1]["status"] == F
        assert calls(trace)[1] == ["close:x", "close:r", "close:par"]

    def test_D_limiter_limits_across_activations(self):
        for compat, want in ((None, [SUCCESS, SUCCESS, FAILURE, FAILURE]),
                             ("behavior3js", [SUCCESS] * 4)):
            child = sc(1)
            assert run(b3py.Limiter(child, maxLoop=2), 4, compat) == want
            assert child.k == (2 if compat is None else 4)

    def test_E_bad_parameters_are_load_errors(self):
        for compat in MODES:
            with pytest.raises(b3py.TreeError, match="maxTime"):
                b3py.BehaviorTree(b3py.MaxTime(b3py.Succeeder(), maxTime=0), compat=compat)
            with pytest.raises(b3py.TreeError, match="maxLoop"):
                b3py.BehaviorTree(b3py.Limiter(b3py.Succeeder(), maxLoop=0), compat=compat)

    def test_repeater_maxloop_zero(self):
        with pytest.raises(b3py.TreeError, match="maxLoop"):
            b3py.BehaviorTree(b3py.Repeater(b3py.Succeeder(), maxLoop=0))
        tree = b3py.BehaviorTree(b3py.Repeater(sc(1, 1, 3), maxLoop=0), compat="behavior3js")
        assert tree.root.maxLoop == -1  # JS22: maxLoop || -1

    def test_G_clock_is_injectable(self):
        clock = FakeClock(0)
        tree = b3py.BehaviorTree(b3py.Wait(milliseconds=1000), clock=clock)
        bb = b3py.Blackboard()
        assert tree.tick(None, bb) == RUNNING
        clock.now = 1001
        assert tree.tick(None, bb) == SUCCESS

    def test_close_closes_every_open_node_deepest_first(self):
        tree = b3py.BehaviorTree(b3py.Sequence([b3py.Runner(id="r")], id="s"))
        tr = b3py.Tracer()
        tree.trace(tr)
        bb = b3py.Blackboard()
        tree.tick(None, bb)
        tr.take()
        tree.close(None, bb)
        assert tr.take()[0] == [["close", "r"], ["close", "s"]]
        assert bb.get("openNodes", tree.id) == []

    def test_status_returned_as_is_even_if_not_a_status(self):
        # behavior3js passes a tick's undefined up as is, and its tree returns it (compat);
        # by default the tree's tick says so (fix I: a Python tick without its return)
        class Weird(b3py.Action):
            def tick(self, tick):
                return None
        tree = b3py.Priority([Weird(), b3py.Succeeder()])
        assert run(tree, compat="behavior3js") == [None]
        with pytest.raises(b3py.TreeError, match="tick returned None, not a status.*forget"):
            run(b3py.Priority([Weird(), b3py.Succeeder()]))

        class Numbered(b3py.Action):  # (a number equal to a status is one, as in behavior3js)
            def tick(self, tick):
                return 1
        assert run(b3py.Sequence([Numbered()])) == [1]


class TestCustomNodes:
    def test_registry_name_defaults_to_class_name(self):
        class MyThing(b3py.Action):
            pass

        class Named(b3py.Action):
            name = "Other"
        assert MyThing.name == "MyThing" and Named.name == "Other"

    def test_properties_merge_over_declared_defaults(self):
        class Shoot(b3py.Action):
            props = (b3py.Prop("power", b3py.Number(), 2.5), b3py.Prop("tag", b3py.String(), "x"))

            def tick(self, tick):
                return SUCCESS if self.power > 3 else FAILURE
        tree = b3py.load({"root": "a", "nodes": {"a": {"id": "a", "name": "Shoot",
                                                        "properties": {"power": "4"}}}},
                         {"Shoot": Shoot})
        node = tree.root
        assert node.properties == {"power": "4", "tag": "x"}
        assert node.power == 4
        assert tree.tick(None, b3py.Blackboard()) == SUCCESS

    def test_reserved_property_names_are_refused(self):
        with pytest.raises(b3py.RegistryError):
            class Bad(b3py.Action):
                props = (b3py.Prop("title"),)

    def test_hooks_and_tick_api(self):
        seen = []

        class Probe(b3py.Action):
            def open(self, tick):
                seen.append(("open", tick.tree.id == tree.id, tick.target))

            def tick(self, tick):
                tick.blackboard.set("hits", (tick.blackboard.get("hits") or 0) + 1)
                return SUCCESS
        tree = b3py.BehaviorTree(Probe())
        bb = b3py.Blackboard()
        tree.tick("agent-7", bb)
        assert seen == [("open", True, "agent-7")]
        assert bb.get("hits") == 1

    def test_title_templates(self):
        node = b3py.Repeater(b3py.Succeeder(), maxLoop=3)
        assert node.display_title() == "Repeat 3x"


class TestTickObjects:
    """An agent's next tick reuses its Tick when nothing else held it at the end of its tick
    (cheaper than a new one); a node that keeps one keeps it as it was, a tick inside a tick
    of the same agent gets its own, and between ticks the Tick holds neither the blackboard
    (no cycle) nor the target."""

    def test_a_tick_nobody_kept_is_reused(self):
        ids = []

        class Look(b3py.Action):
            def tick(self, tick):
                ids.append((id(tick), tick.target, tick.blackboard is bb, len(tick.open_nodes)))
                return SUCCESS

        tree = b3py.BehaviorTree(b3py.Sequence([Look()]))
        bb = b3py.Blackboard()
        for target in "abc":
            tree.tick(target, bb)
        assert len({i for i, *_ in ids}) == 1, ids
        spare = bb._trees[tree.id].tick  # (ids alone: a new Tick may reuse a freed address)
        assert id(spare) == ids[0][0] and spare.blackboard is None and spare.target is None
        assert [rest for _, *rest in ids] == [[t, True, 2] for t in "abc"]

    def test_an_error_in_a_tick_leaves_the_next_tick_whole(self):
        calls = []

        class Boom(b3py.Action):
            def tick(self, tick):
                calls.append((tick.target, tick.blackboard is bb, len(tick.open_nodes)))
                if tick.target == "boom":
                    raise RuntimeError("boom")
                return SUCCESS

        tree = b3py.BehaviorTree(b3py.Sequence([Boom()]))
        bb = b3py.Blackboard()
        tree.tick("a", bb)
        with pytest.raises(RuntimeError):
            tree.tick("boom", bb)
        assert tree.tick("b", bb) == SUCCESS
        assert calls[-1] == ("b", True, 2)

    def test_a_dropped_target_is_freed_after_the_tick(self):
        import gc
        import weakref

        class World:
            pass

        tree = b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder(), b3py.Runner()]))
        bb = b3py.Blackboard()
        was = gc.isenabled()
        gc.disable()
        try:
            w = World()
            tree.tick(w, bb)
            gone = weakref.ref(w)
            del w
            assert gone() is None  # the agent's memory (its spare Tick) does not hold it
        finally:
            if was:
                gc.enable()

    def test_a_kept_tick_is_left_as_it_was(self):
        seen, kept = [], []

        class Look(b3py.Action):
            def tick(self, tick):
                seen.append((id(tick), tick.target, len(tick.open_nodes)))
                if tick.target == "keep":
                    kept.append(tick)
                return SUCCESS

        tree = b3py.BehaviorTree(b3py.Sequence([Look()]))
        bb = b3py.Blackboard()
        for target in ("a", "b", "keep", "c", "d"):
            assert tree.tick(target, bb) == SUCCESS
        assert kept[0].target == "keep" and kept[0].blackboard is bb
        assert [t for _, t, _ in seen] == ["a", "b", "keep", "c", "d"]
        assert {n for _, _, n in seen} == {2}  # a fresh open-node stack each tick

    def test_a_tick_inside_a_tick_of_the_same_agent_gets_its_own(self):
        log = []

        class Again(b3py.Action):
            def tick(self, tick):
                if tick.target < 2:
                    tick.tree.tick(tick.target + 1, tick.blackboard)
                log.append((tick.target, tick.budget > 0))
                return SUCCESS

        tree = b3py.BehaviorTree(Again())
        bb = b3py.Blackboard()
        assert tree.tick(0, bb) == SUCCESS
        assert tree.tick(0, bb) == SUCCESS
        assert log == [(2, True), (1, True), (0, True)] * 2

    def test_a_tracer_attached_between_ticks_is_the_ticks_tracer(self):
        got = []

        class Look(b3py.Action):
            def tick(self, tick):
                got.append(tick.tracer)
                return SUCCESS

        tree = b3py.BehaviorTree(Look())
        bb = b3py.Blackboard()
        tree.tick(None, bb)
        tr = b3py.Tracer()
        tree.trace(tr)
        tree.tick(None, bb)
        tree.trace(None)
        tree.tick(None, bb)
        assert got == [None, tr, None]

    def test_an_agents_memory_is_freed_without_the_cyclic_gc(self):
        # games often run with gc disabled: a dropped blackboard must not sit in a cycle
        import gc
        import weakref

        tree = b3py.BehaviorTree(b3py.Sequence([b3py.MemSequence([b3py.Runner()]),
                                                 b3py.Succeeder()]))
        bb = b3py.Blackboard()
        was = gc.isenabled()
        gc.disable()
        try:
            for _ in range(3):
                tree.tick(object(), bb)
            gone = weakref.ref(bb)
            del bb
            assert gone() is None
        finally:
            if was:
                gc.enable()


def test_a_copied_agent_memory_makes_its_own_tick():
    import copy

    tree = b3py.BehaviorTree(b3py.MemSequence([b3py.Runner()]))
    bb = b3py.Blackboard()
    tree.tick(None, bb)
    mem = bb._trees[tree.id]
    assert mem.tick is not None
    for c in (copy.copy(mem), copy.deepcopy(mem)):
        assert c.tick is None and c.flags == mem.flags and c.index == mem.index
    # a snapshot of the agent: its own flags and memory, naming the tree's own nodes (deep
    # copying it used to copy the tree's nodes half-way and raise)
    twin = copy.deepcopy(bb)
    tm = twin._trees[tree.id]
    assert tm.tick is None and tm.flags is not mem.flags and tm.nodes is not mem.nodes
    assert tm.open_nodes == mem.open_nodes and tm.open_nodes[0] is tree.root
    assert tree.tick(None, twin) == RUNNING and bytes(tm.flags) == bytes(mem.flags)


@pytest.mark.parametrize("order", ["tree first", "blackboard first", "blackboard alone"])
def test_a_copied_agent_closes_the_nodes_of_the_tree_it_is_ticked_by(order):
    import copy
    closed = []

    class Busy(b3py.Action):
        def tick(self, tick):
            return RUNNING

        def close(self, tick):
            closed.append(self)

    class Alarm(b3py.Condition):
        def tick(self, tick):
            return SUCCESS if tick.target else FAILURE

    tree = b3py.BehaviorTree(b3py.Priority([Alarm(), Busy()]))
    bb = b3py.Blackboard()
    tree.tick(False, bb)  # Busy runs, open
    if order == "tree first":
        ctree, cbb = copy.deepcopy((tree, bb))
    elif order == "blackboard first":
        cbb, ctree = copy.deepcopy((bb, tree))
    else:
        ctree, cbb = tree, copy.deepcopy(bb)
    assert ctree.tick(True, cbb) == SUCCESS  # the alarm interrupts Busy: closed
    assert closed == [ctree.root.children[1]]
    if ctree is not tree:
        assert closed[0] is not tree.root.children[1]
    assert tree.tick(False, bb) == RUNNING and len(closed) == 1  # the original agent: as it was
