"""Learning nodes in Behavior3 v2 trees: the update rules of docs/learning.md on the
stack-resume driver (accumulate discounted inside the option, update on termination, partial
update on interruption, rewards written before a choice belong to none)."""

from __future__ import annotations

import pytest

from b3py.v2.runtime import Context, Tree, V2Node

GAMMA = 0.9


class Pay(V2Node):
    """Adds args.p to the reward variable on each tick; runs args.ticks ticks (default 1)."""

    name, children = "Pay", 0

    def on_tick(self, tree, status):
        bb = tree.blackboard
        bb.set("reward", (bb.get("reward") or 0) + float(self.args["p"]))
        left = tree.resume(self)
        left = self.args.get("ticks", 1) if left is None else left
        return "success" if left <= 1 else tree.yield_(self, left - 1)


def node(i: int, name: str, kids=(), args=None, inp=(), out=()) -> dict:
    return {"id": str(i), "name": name, "args": args or {}, "input": list(inp),
            "output": list(out), "children": list(kids)}


def tree_of(root: dict, seed: int = 0) -> Tree:
    ctx = Context({"Pay": Pay}, seed=seed)
    return Tree(ctx, ctx.create(root, "t"), "t")


def learner(kids, **args) -> dict:
    return node(1, "LearningComposite", kids, args={"alpha": 1.0, "epsilon": 0.0, **args},
                inp=["reward", "s"])


def test_a_learning_composite_learns_the_best_child():
    t = tree_of(learner([node(2, "Pay", args={"p": 0.2}), node(3, "Pay", args={"p": 1.0}),
                         node(4, "Pay", args={"p": 0.5})], alpha=0.3, epsilon=0.1), seed=1)
    t.blackboard.set("s", "here")
    for _ in range(400):
        t.tick()
    q = t.root.q[("here",)]
    assert q.index(max(q)) == 1, q
    assert q[1] == pytest.approx(1 / (1 - GAMMA), rel=0.05)  # bootstraps: not episodic


def test_rewards_accumulate_discounted_inside_a_multi_tick_choice():
    t = tree_of(learner([node(2, "Pay", args={"p": 1.0, "ticks": 3})]))
    t.blackboard.set("s", 0)
    assert [t.tick() for _ in range(3)] == ["running", "running", "success"]
    # one decision: R = 1 + γ + γ², then + γ³·max Q(s') = 0 (α = 1)
    assert t.root.q[(0,)] == [pytest.approx(1 + GAMMA + GAMMA ** 2)]
    assert t.tick() == "running"  # a fresh decision: the reward of the next tick is its own


def test_a_reward_written_before_the_choice_belongs_to_no_choice():
    t = tree_of(learner([node(2, "Pay", args={"p": 1.0})]))
    t.blackboard.set("s", 0)
    t.blackboard.set("reward", 50)  # written by someone else before the node decides
    t.tick()
    assert t.root.q[(0,)] == [pytest.approx(1.0)]


def test_an_interrupted_choice_updates_with_its_partial_return():
    root = node(9, "Timeout", [learner([node(2, "Pay", args={"p": 1.0, "ticks": 5})])],
                args={"time": 1.0})
    t = tree_of(root)
    t.blackboard.set("s", 0)
    lc = t.root.kids[0]
    assert t.tick() == "running"
    t.context.update(0.5)
    assert t.tick() == "running"
    t.context.update(0.6)  # the Timeout expires: it drops the running choice
    assert t.tick() == "failure"
    # two ticks of the choice ran: R = 1 + γ, bootstrapped from the state at interruption
    assert lc.q[(0,)] == [pytest.approx(1 + GAMMA)]
    assert t.tick() == "running" and tree_has_fresh_choice(lc, t)


def tree_has_fresh_choice(lc, t) -> bool:
    c = lc._choices_by_tree[t.id]
    return c.k == 1 and c.finished is None  # one tick of the new choice so far


def test_a_learning_action_in_a_v2_tree():
    root = node(1, "Sequence", [
        node(2, "LearningAction", args={"actions": ["A", "B"], "alpha": 0.5, "epsilon": 0.2},
             inp=["reward", "fire"], out=["act"]),
        node(3, "Check", args={"value": "act == 'B'"})])
    # the reward: 1 when the action fits the fire (the world, written as a node after it)

    class World(V2Node):
        name, children = "World", 0

        def on_tick(self, tree, status):
            bb = tree.blackboard
            bb.set("reward", 1.0 if bb.get("act") == ("B" if bb.get("fire") == 1 else "A")
                   else -1.0)
            return "success"

    root["children"][1] = node(3, "World")
    ctx = Context({"World": World}, seed=4)
    t = Tree(ctx, ctx.create(root, "t"), "t")
    for i in range(300):
        t.blackboard.set("fire", i % 2)
        t.tick()
    act = t.root.kids[0]
    assert act.q[(0,)].index(max(act.q[(0,)])) == 0 and act.q[(1,)].index(max(act.q[(1,)])) == 1
    assert max(act.q[(1,)]) == pytest.approx(1.0, abs=0.05)  # episodic: no bootstrap


def test_learning_nodes_are_in_the_v2_palette_with_typed_args():
    from b3py.v2.palette import builtin_palette
    pal = builtin_palette()
    d = pal.defs["LearningComposite"]
    assert d.input == ["reward", "state..."]
    types = {a.name: a.spelled for a in d.args}
    assert types["alpha"] == "float?" and types["epsilonSchedule"] == "string?"
    assert "Sequence" in pal.defs and len(pal.defs) == 43


def test_bad_learning_args_are_load_errors():
    from b3py.v2.runtime import V2Error
    with pytest.raises(V2Error, match="args.alpha: must be ≤ 1"):
        tree_of(learner([node(2, "Pay", args={"p": 1})], alpha=3))
    with pytest.raises(V2Error, match="intraOption is not available in v2 trees yet"):
        tree_of(learner([node(2, "Pay", args={"p": 1})], intraOption=True))


LEARN_TREE = {"name": "learn", "root": {
    "id": 1, "name": "LearningComposite", "desc": "pick one", "input": ["reward", "s"],
    "args": {"alpha": 0.5, "epsilon": 0.2},
    "children": [
        {"id": 2, "name": "Let", "desc": "small", "args": {"value": 0.2}, "output": ["reward"]},
        {"id": 3, "name": "Sequence", "children": [
            {"id": 4, "name": "Let", "args": {"value": 1}, "output": ["reward"]},
            {"id": 5, "name": "LearningAction", "args": {"actions": ["A", "B"]},
             "input": ["r2", "s"], "output": ["act"]}]}]}}


def test_q_tables_of_a_v2_tree_round_trip(tmp_path):
    import json

    from b3py import qtable, v2
    f = tmp_path / "learn.json"
    f.write_text(json.dumps(LEARN_TREE))
    t = v2.load(f, seed=3)
    for _ in range(40):
        t.tick()
    qtable.save(t, tmp_path / "q.json")
    doc = qtable.read(tmp_path / "q.json")  # (schema-checked)
    lc, la = doc["nodes"]["1"], doc["nodes"]["5"]
    assert (lc["kind"], lc["labels"], lc["state_names"]) == ("children", ["small", "Sequence"],
                                                               ["s"])
    assert (la["kind"], la["actions"], la["name"]) == ("actions", ["A", "B"], "LearningAction")
    assert lc["decisions"] == 40 and lc["states"][0]["state"] == [None]
    fresh = v2.load(f, seed=3)
    qtable.load(fresh, tmp_path / "q.json")
    assert fresh.root.q == t.root.q and fresh.root.n == t.root.n
    assert fresh.root.decisions == 40
    other = dict(LEARN_TREE, root=dict(LEARN_TREE["root"], children=LEARN_TREE["root"]
                                       ["children"][::-1]))
    (tmp_path / "other.json").write_text(json.dumps(other))
    with pytest.raises(qtable.QTableError, match="another tree structure"):
        qtable.load(v2.load(tmp_path / "other.json"), tmp_path / "q.json")


def test_tick_keeps_a_v2_tree_s_q_tables_across_runs(tmp_path):
    import json

    from b3py.cli.main import cli
    from click.testing import CliRunner
    f = tmp_path / "learn.json"
    f.write_text(json.dumps(LEARN_TREE))
    q = tmp_path / "q.json"
    run = CliRunner().invoke
    r = run(cli, ["tick", str(f), "--ticks", "30", "--qtables", str(q)])
    assert r.exit_code == 0 and f"saved Q-tables to {q}" in r.output, r.output
    first = q.read_bytes()
    r = run(cli, ["tick", str(f), "--ticks", "30", "--qtables", str(tmp_path / "q2.json")])
    assert (tmp_path / "q2.json").read_bytes() == first  # the same seed, the same table
    r = run(cli, ["tick", str(f), "--ticks", "5", "--qtables", str(q)])
    assert r.exit_code == 0, r.output
    assert json.loads(q.read_text())["nodes"]["1"]["decisions"] == 35  # loaded, then learnt on
    kept = q.read_bytes()
    bad = json.loads(json.dumps(LEARN_TREE))
    bad["root"]["children"][1]["children"][1]["args"]["actions"] = ["A", "B", "C"]
    f.write_text(json.dumps(bad))
    r = run(cli, ["tick", str(f), "--ticks", "1", "--qtables", str(q)])
    assert r.exit_code == 2 and "/nodes/5/actions" in r.output and "['A', 'B', 'C']" in r.output
    assert "Traceback" not in r.output and q.read_bytes() == kept  # the file is untouched


def test_a_masked_learning_action_in_a_v2_tree_learns_what_a_classic_one_learns():
    """``args.allowed`` names the blackboard variable holding the allowed actions: a v2
    learning action and a classic one (``allowed: blackboard.mask``), their generators in the
    same state and fed the same states, masks and rewards, make the same choices and Q-values;
    with no action allowed both fail without a decision."""
    import numpy as np

    import b3py

    def pay(s, act):  # the world: the best action depends on the state
        return 1.0 if act == "ABC"[s] else -0.5

    def mask_at(t):
        return [["A", "B", "C"], ["B", "C"], ["A"], [], ["C", "A"]][t % 5]

    class Target:
        def __init__(self):
            self.r = 0.0

        def act(self, name):
            self.r = pay(self.s, name)
            return True

        def take(self):
            r, self.r = self.r, 0.0
            return r

    settings = {"alpha": 0.5, "gamma": 0.9, "epsilon": 0.3, "episodic": False}
    classic = b3py.LearningAction(actions="A,B,C", perform="target.act", state="target.s",
                                  reward="target.take", allowed="blackboard.mask", **settings)
    ctree, world, bb = b3py.BehaviorTree(root=classic), Target(), b3py.Blackboard()

    class World(V2Node):
        name, children = "World", 0

        def on_tick(self, tree, status):
            bb2 = tree.blackboard
            bb2.set("reward", pay(bb2.get("s"), bb2.get("act")))
            return "success"
    root = node(1, "Sequence", [
        node(2, "LearningAction", args={"actions": ["A", "B", "C"], "allowed": "mask",
                                        **settings}, inp=["reward", "s"], out=["act"]),
        node(3, "World")])
    ctx = Context({"World": World}, seed=0)
    v2 = Tree(ctx, ctx.create(root, "t"), "t")
    v2node = v2.root.kids[0]
    classic.rng = np.random.default_rng(9)
    v2node.rng = np.random.default_rng(9)
    statuses = []
    for t in range(400):
        s = (t * 7 + t // 3) % 3
        world.s = s
        bb.set("mask", mask_at(t))
        v2.blackboard.set("s", s)
        v2.blackboard.set("mask", mask_at(t))
        v2.blackboard.set("act", None)
        cs = ctree.tick(world, bb)
        vs = v2.tick()
        statuses.append((b3py.status.status_name(cs).lower(), vs))
        if mask_at(t) == []:
            assert cs == b3py.FAILURE and vs == "failure" and v2.blackboard.get("act") is None
        else:
            assert v2.blackboard.get("act") in mask_at(t)
    assert all(a == b for a, b in statuses), statuses[:10]
    assert classic.decisions == v2node.decisions == 320  # (none where nothing is allowed)
    assert classic.q == v2node.q and classic.n == v2node.n
    assert classic.rng.bit_generator.state == v2node.rng.bit_generator.state


def test_an_interrupted_masked_choice_bootstraps_from_what_is_allowed():
    """A v2 learning action whose choice runs is dropped by a Timeout: its partial update
    bootstraps from the best value among the actions its mask allows at that moment (A's
    high value in the next state does not count while only B and C are allowed)."""
    from b3py.v2.learning import LearningAction

    class Slow(LearningAction):
        name = "SlowLearn"

        def perform(self, tree, action):
            return "running"  # (acts until something stops it)

    root = node(9, "Timeout", [node(2, "SlowLearn", args={
        "actions": ["A", "B", "C"], "allowed": "mask", "alpha": 1.0, "gamma": 0.5,
        "epsilon": 0.0, "episodic": False}, inp=["reward", "s"])], args={"time": 1.0})
    for mask, want in ((["B", "C"], 0.0), (["A", "B"], 0.5 * 8.0)):
        ctx = Context({"SlowLearn": Slow}, seed=0)
        t = Tree(ctx, ctx.create(root, "t"), "t")
        la = t.root.kids[0]
        la.q[(1,)] = [8.0, 0.0, 0.0]  # (the next state: A is worth 8)
        la.n[(1,)] = [0, 0, 0]
        t.blackboard.set("s", 0)
        t.blackboard.set("mask", ["B", "C"])
        assert t.tick() == "running"
        t.blackboard.set("s", 1)
        t.blackboard.set("mask", mask)
        t.context.update(1.5)  # the Timeout expires: the running choice is dropped
        t.tick()
        assert la.decisions == 1
        chosen = next(i for i, v in enumerate(la.n[(0,)]) if v)
        assert chosen in (1, 2)  # (B or C: what the first mask allowed)
        assert la.q[(0,)][chosen] == pytest.approx(want), mask


def test_rebind_fits_a_v2_tree_s_q_table_to_its_edited_tree(tmp_path):
    # `b3py qtable rebind` reads v2 trees too: the learning action whose actions changed starts
    # empty, the composite whose choices did not keeps its table
    import json

    from b3py.cli.main import cli
    from click.testing import CliRunner
    f = tmp_path / "learn.json"
    f.write_text(json.dumps(LEARN_TREE))
    q = tmp_path / "q.json"
    run = CliRunner().invoke
    assert run(cli, ["tick", str(f), "--ticks", "30", "--qtables", str(q)]).exit_code == 0
    before = json.loads(q.read_text())
    bad = json.loads(json.dumps(LEARN_TREE))
    bad["root"]["children"][1]["children"][1]["args"]["actions"] = ["A", "B", "C"]
    f.write_text(json.dumps(bad))
    r = run(cli, ["qtable", "rebind", str(q), "--tree", str(f)])
    assert r.exit_code == 0 and "kept 1" in r.output and "emptied 1" in r.output, r.output
    after = json.loads(q.read_text())
    assert after["nodes"]["1"]["states"] == before["nodes"]["1"]["states"] != []
    assert after["nodes"]["5"]["states"] == [] and after["nodes"]["5"]["actions"] == ["A", "B", "C"]
    r = run(cli, ["tick", str(f), "--ticks", "1", "--qtables", str(q)])
    assert r.exit_code == 0, r.output
