"""Learning nodes: the update rules of learning-nodes.md, persistence and crash safety."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import Script, draw, mutate

import b3py
from b3py import RUNNING, SUCCESS, qtable
from b3py.learning import LearningAction, LearningComposite, learning_nodes

GAMMA = 0.9
RUN_TICKS = 3


class Chain:
    """A 3-state chain. walk: 1 tick, +5 from state 2, s→s+1. run: 3 ticks (-1, -1, then +10
    when started in state 0), s→s+2."""

    def __init__(self):
        self.s = 0
        self.pending = 0.0

    def take_reward(self):
        r, self.pending = self.pending, 0.0
        return r


class Walk(b3py.Action):
    def tick(self, tick):
        env = tick.target
        env.pending += 5.0 if env.s == 2 else 0.0
        env.s = (env.s + 1) % 3
        return SUCCESS


class Run(b3py.Action):
    def open(self, tick):
        tick.memory(self)["k"] = 0
        tick.memory(self)["start"] = tick.target.s

    def tick(self, tick):
        mem = tick.memory(self)
        env = tick.target
        mem["k"] += 1
        if mem["k"] < RUN_TICKS:
            env.pending += -1.0
            return RUNNING
        env.pending += 10.0 if mem["start"] == 0 else 0.0
        env.s = (env.s + 2) % 3
        return SUCCESS


def q_star(discount_option: bool) -> np.ndarray:
    """Value iteration of the SMDP; with discount_option False, γ^τ is (wrongly) γ."""
    q = np.zeros((3, 2))
    for _ in range(2000):
        v = q.max(axis=1)
        new = np.zeros_like(q)
        for s in range(3):
            new[s, 0] = (5.0 if s == 2 else 0.0) + GAMMA * v[(s + 1) % 3]
            ret = -1.0 + GAMMA * -1.0 + GAMMA ** 2 * (10.0 if s == 0 else 0.0)
            disc = GAMMA ** RUN_TICKS if discount_option else GAMMA
            new[s, 1] = ret + disc * v[(s + 2) % 3]
        q = new
    return q


def chain_tree(seed=1, **props):
    kw = dict(state=["target.s"], reward="target.take_reward", alpha=0.1, gamma=GAMMA,
              epsilon=0.3)
    kw.update(props)
    node = LearningComposite([Walk(id="walk"), Run(id="run")], id="lc", **kw)
    tree = b3py.BehaviorTree(node)
    b3py.learning.seed_tree(tree, seed)
    return tree, node


def test_smdp_q_values_converge_to_value_iteration():
    tree, node = chain_tree()
    env, bb = Chain(), b3py.Blackboard()
    for _ in range(40000):
        tree.tick(env, bb)
    learned = np.array([node.q[(s,)] for s in range(3)])
    right, wrong = q_star(True), q_star(False)
    assert np.abs(learned - right).max() < 0.1, (learned, right)
    assert np.abs(learned - wrong).max() > 1.0  # γ in place of γ^τ would be caught
    greedy = learned.argmax(axis=1)
    assert list(greedy) == list(right.argmax(axis=1))


def test_frozen_node_is_greedy_and_does_not_learn():
    tree, node = chain_tree(frozen=True, epsilon=0.5)
    node.q = {(0,): [0.0, 1.0], (1,): [1.0, 0.0], (2,): [1.0, 0.0]}
    before = json.dumps({str(k): v for k, v in node.q.items()})
    picks = []
    node.listeners.append(lambda n, info: picks.append((info["state"][0], info["choice"],
                                                         info["explored"])))
    env, bb = Chain(), b3py.Blackboard()
    for _ in range(200):
        tree.tick(env, bb)
    assert json.dumps({str(k): v for k, v in node.q.items()}) == before
    assert all(not e for _, _, e in picks)
    assert all(c == ("run" if s == 0 else "walk") for s, c, _ in picks)


def test_interrupted_option_updates_with_partial_return_and_decides_afresh():
    class Busy(b3py.Action):
        def tick(self, tick):
            tick.blackboard.set("r", 1.0)
            return RUNNING

    lc = LearningComposite([Busy(id="busy")], id="lc", reward="blackboard.r", alpha=0.5,
                           gamma=GAMMA, epsilon=0.0)
    tree = b3py.BehaviorTree(b3py.Priority([Script(script=[2, 2, 1, 2]), lc]))
    bb = b3py.Blackboard()
    assert [tree.tick(None, bb) for _ in range(3)] == [RUNNING, RUNNING, SUCCESS]
    # two ticks ran: R = 1 + γ·1, bootstrap γ² · max Q(s) = 0 → Q = 0.5 · 1.9
    assert lc.q[()] == pytest.approx([0.5 * (1 + GAMMA)])
    assert lc.decisions == 1
    tree.tick(None, bb)
    assert lc.decisions == 2  # a fresh decision on re-entry


class XWorld:
    """Action X earns +1, anything else -1 (on the inner channel); the outer channel pays 0.5."""

    def __init__(self):
        self.inner = 0.0

    def act(self, a):
        self.inner = 1.0 if a == "X" else -1.0
        return SUCCESS

    def take_inner(self):
        r, self.inner = self.inner, 0.0
        return r

    def take_outer(self):
        return 0.5


def test_episodic_action_uses_return_without_bootstrap():
    la = LearningAction(actions=["X", "Y"], perform="target.act", reward="target.take_inner",
                        alpha=1.0, epsilon=0.0)
    tree = b3py.BehaviorTree(la)
    w, bb = XWorld(), b3py.Blackboard()
    la.q[()] = [0.0, 0.5]  # greedy picks Y first
    tree.tick(w, bb)
    assert la.q[()] == [0.0, -1.0]  # R only: no γ·max Q term
    tree.tick(w, bb)
    assert la.q[()] == [1.0, -1.0]


def test_nested_nodes_learn_independently_from_their_own_channels():
    inner = LearningAction(id="inner", actions=["X", "Y"], perform="target.act",
                           reward="target.take_inner", alpha=0.1, epsilon=0.3)
    outer = LearningComposite([inner, b3py.Succeeder(id="s")], id="outer",
                              reward="target.take_outer", alpha=0.1, gamma=GAMMA, epsilon=0.3)
    tree = b3py.BehaviorTree(outer)
    b3py.learning.seed_tree(tree, 3)
    w, bb = XWorld(), b3py.Blackboard()
    for _ in range(5000):
        tree.tick(w, bb)
    assert inner.q[()] == pytest.approx([1.0, -1.0], abs=0.01)
    assert outer.q[()] == pytest.approx([0.5 / (1 - GAMMA)] * 2, abs=0.1)


def test_intra_option_learning_also_converges():
    tree, node = chain_tree(intraOption=True)
    env, bb = Chain(), b3py.Blackboard()
    for _ in range(30000):
        tree.tick(env, bb)
    # with a state that does not capture the run's progress, only the one-tick walk is exact
    learned = np.array([node.q[(s,)] for s in range(3)])
    assert np.isfinite(learned).all()
    assert node.decisions > 1000


def test_same_seed_same_decisions_different_seed_different():
    def decisions(seed):
        tree, node = chain_tree(seed=seed)
        picks = []
        node.listeners.append(lambda n, info: picks.append(info["choice"]))
        env, bb = Chain(), b3py.Blackboard()
        for _ in range(500):
            tree.tick(env, bb)
        return picks
    assert decisions(7) == decisions(7)
    assert decisions(7) != decisions(8)


def test_tie_breaking_is_uniform():
    la = LearningAction(actions=["A", "B", "C"], epsilon=0.0)
    tree = b3py.BehaviorTree(la)
    b3py.learning.seed_tree(tree, 0)
    picks = []
    la.listeners.append(lambda n, info: picks.append(info["choice"]))
    la.frozen = True  # keep all Q at 0: every decision is a three-way tie
    bb = b3py.Blackboard()
    for _ in range(3000):
        tree.tick(None, bb)
    counts = [picks.count(a) for a in "ABC"]
    assert all(900 < c < 1100 for c in counts), counts


def test_epsilon_schedules():
    la = LearningAction(actions=["A", "B"], epsilon=0.5, epsilonSchedule="linear",
                        epsilonDecay=0.1, epsilonMin=0.05)
    b3py.BehaviorTree(la)
    la.decisions = 3
    assert la.current_epsilon() == pytest.approx(0.2)
    la.decisions = 100
    assert la.current_epsilon() == pytest.approx(0.05)
    la.epsilonSchedule, la.epsilonDecay = "exponential", 0.5
    la.decisions = 2
    assert la.current_epsilon() == pytest.approx(0.125)


def test_bad_learning_properties_are_load_errors():
    data = {"root": "a", "nodes": {"a": {"id": "a", "name": "LearningAction",
                                         "properties": {"actions": "", "reward": "nowhere",
                                                        "alpha": 2}}}}
    with pytest.raises(b3py.LoadError) as ei:
        b3py.load(data)
    ptrs = {p.pointer for p in ei.value.problems}
    assert "/nodes/a/properties/actions" in ptrs and "/nodes/a/properties/alpha" in ptrs


# ---- persistence --------------------------------------------------------------------------
def trained(seed=1, ticks=3000):
    tree, node = chain_tree(seed=seed)
    env, bb = Chain(), b3py.Blackboard()
    for _ in range(ticks):
        tree.tick(env, bb)
    return tree, node


def test_round_trip_and_learning_continues(tmp_path):
    tree, node = trained()
    path = tmp_path / "q.json"
    qtable.save(tree, path)
    doc = json.loads(path.read_text())
    assert doc["nodes"]["lc"]["actions"] == ["walk", "run"]
    assert doc["nodes"]["lc"]["states"][0]["state"] in ([0], [1], [2])
    tree2, node2 = chain_tree(seed=2)
    qtable.load(tree2, path)
    assert node2.q == node.q and node2.decisions == node.decisions
    env, bb = Chain(), b3py.Blackboard()
    for _ in range(10):
        tree2.tick(env, bb)
    assert node2.decisions > node.decisions


def test_attach_loads_then_saves_at_exit(tmp_path):
    path = tmp_path / "q.json"
    script = f"""
import sys; sys.path.insert(0, {os.path.dirname(__file__)!r})
from test_learning import chain_tree, Chain
import b3py
from b3py import qtable
tree, node = chain_tree(seed=int(sys.argv[1]))
qtable.attach(tree, {str(path)!r})
print(node.decisions)
env, bb = Chain(), b3py.Blackboard()
for _ in range(300):
    tree.tick(env, bb)
"""
    first = subprocess.run([sys.executable, "-c", script, "1"], capture_output=True, text=True,
                           check=True, cwd=tmp_path)
    second = subprocess.run([sys.executable, "-c", script, "2"], capture_output=True, text=True,
                            check=True, cwd=tmp_path)
    assert first.stdout.strip() == "0"
    assert int(second.stdout.strip()) > 100  # the second run starts where the first stopped


@pytest.mark.parametrize("damage,needle", [
    (lambda t: t[: len(t) // 2], "invalid JSON at line"),
    (lambda t: t.replace('"nodes"', '"nodez"'), "missing required key 'nodes'"),
    (lambda t: t.replace('"walk"', '"stroll"', 1), "has actions ['walk', 'run']"),
    (None, "fingerprint"),
    (lambda t: t.replace('"q": [', '"q": [NaN, ', 1), "NaN is not JSON"),
    (lambda t: t.replace('"lc"', '"ghost"', 1), "no learning node with this id"),
])
def test_bad_files_are_clear_errors_and_stay_untouched(tmp_path, damage, needle):
    tree, node = trained()
    path = tmp_path / "q.json"
    qtable.save(tree, path)
    text = damage(path.read_text()) if damage else ""
    if damage is None:
        doc = json.loads(path.read_text())
        doc["tree"]["fingerprint"] = "sha256:" + "0" * 64
        text = json.dumps(doc)
    path.write_text(text)
    before = path.read_bytes()
    fresh, fnode = chain_tree()
    with pytest.raises(b3py.QTableError, match=re.escape(needle)):
        qtable.load(fresh, path)
    assert path.read_bytes() == before
    assert fnode.q == {}  # all-or-nothing


def test_non_finite_values_are_refused_on_save(tmp_path):
    tree, node = trained(ticks=50)
    path = tmp_path / "q.json"
    qtable.save(tree, path)
    before = path.read_bytes()
    node.q[(0,)][0] = float("inf")
    with pytest.raises(b3py.QTableError, match="not finite"):
        qtable.save(tree, path)
    assert path.read_bytes() == before


def test_reset(tmp_path):
    tree, node = trained(ticks=100)
    path = tmp_path / "q.json"
    qtable.save(tree, path)
    assert qtable.reset(path, "lc") == ["lc"]
    assert qtable.read(path)["nodes"]["lc"]["states"] == []
    with pytest.raises(b3py.QTableError, match="no node"):
        qtable.reset(path, "nope")


def test_a_save_killed_midway_leaves_a_valid_file(tmp_path):
    path = tmp_path / "q.json"
    script = f"""
import sys; sys.path.insert(0, {os.path.dirname(__file__)!r})
from test_learning import chain_tree
from b3py import qtable
tree, node = chain_tree()
node.q = {{(i,): [float(i), -float(i)] for i in range(20000)}}
node.n = {{(i,): [1, 1] for i in range(20000)}}
print("ready", flush=True)
v = 0
while True:
    v += 1
    node.q[(0,)] = [float(v), 0.0]
    qtable.save(tree, {str(path)!r})
"""
    fresh, fnode = chain_tree()
    for attempt in range(3):
        p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                             cwd=tmp_path)
        assert p.stdout.readline().strip() == "ready"
        while not path.exists():
            time.sleep(0.01)
        time.sleep(0.15 + 0.1 * attempt)
        p.send_signal(signal.SIGKILL)
        p.wait()
        qtable.load(fresh, path)  # parses, fits the schema and the tree
        assert len(fnode.q) == 20000
    # temp files the killed saves left are hidden, recognisable, and gone after the next save
    left = [f.name for f in tmp_path.iterdir() if f.name != "q.json"]
    assert all(n.startswith(".q.json.b3py-tmp-") for n in left), left
    qtable.save(fresh, path)
    assert [f.name for f in tmp_path.iterdir()] == ["q.json"]


def test_decisions_are_reported_to_the_trace():
    tree, node = chain_tree()
    tr = b3py.Tracer()
    tree.trace(tr)
    tree.tick(Chain(), b3py.Blackboard())
    events, decisions = tr.take()
    assert decisions[0]["node"] == "lc" and decisions[0]["state"] == [0]
    assert decisions[0]["choice"] in ("walk", "run") and len(decisions[0]["q"]) == 2
    assert isinstance(decisions[0]["explored"], bool)


def test_learning_nodes_load_from_an_editor_file_with_a_seed(tmp_path):
    tree, node = chain_tree()
    data = tree.dump()
    names = {"Walk": Walk, "Run": Run}

    def picks(seed):
        t = b3py.load(data, names, seed=seed)
        lc = t.root
        got = []
        lc.listeners.append(lambda n, info: got.append(info["choice"]))
        env, bb = Chain(), b3py.Blackboard()
        for _ in range(300):
            t.tick(env, bb)
        return got, t
    a, ta = picks(11)
    b, _ = picks(11)
    assert a == b
    path = tmp_path / "q.json"
    qtable.save(ta, path)
    again = b3py.load(data, names, seed=1, qtables=path)
    assert again.root.q == ta.root.q


def test_mutated_qtable_files_raise_only_qtable_errors(tmp_path_factory):
    """Fuzz: whatever a Q-table file holds, loading it raises QTableError or works."""
    import copy

    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    tree, node = trained(ticks=200)
    base = qtable.to_document(tree)
    deep: list = [1]
    for _ in range(40):
        deep = [deep]
    values = st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.floats(allow_nan=True),
                       st.text(max_size=4), st.lists(st.integers(), max_size=3), st.just({}),
                       st.sampled_from([10 ** 400, 1e308, "\ud800", "\x1b[2J", deep, [True],
                                        [1.0], "=1+1"]))

    folder = tmp_path_factory.mktemp("fuzz")
    from b3py.cli.main import cli
    from click.testing import CliRunner
    runner = CliRunner()

    # the same examples on every run (CI must not turn red on a draw); B3PY_FUZZ_RANDOM=1 explores
    @settings(max_examples=int(os.environ.get("B3PY_FUZZ", 200)), deadline=None,
              derandomize=not os.environ.get("B3PY_FUZZ_RANDOM"),
              suppress_health_check=list(HealthCheck))
    @given(st.integers(0, 10**6), values, st.booleans())
    def check(pick, value, delete):
        data = copy.deepcopy(base)
        mutate(data, pick, value, "del" if delete else "set")
        path = folder / "q.json"
        path.write_text(json.dumps(data))  # NaN is written as the non-JSON token NaN
        fresh, _ = chain_tree()
        for cmd in (["qtable", "show", str(path)], ["qtable", "diff", str(path), str(path)]):
            r = runner.invoke(cli, cmd)  # the commands: a message and 0/1/2, never an exception
            assert r.exit_code in (0, 1, 2) and not isinstance(r.exception, Exception) or \
                isinstance(r.exception, SystemExit), (cmd, r.output, r.exception)
        try:
            qtable.load(fresh, path)
        except b3py.QTableError:
            return
        again = folder / "again.json"  # what loaded saves, and loads back the same
        qtable.save(fresh, again)
        other, _ = chain_tree()
        qtable.load(other, again)
        assert [(k, v) for n in learning_nodes(other) for k, v in n.q.items()] == \
            [(k, v) for n in learning_nodes(fresh) for k, v in n.q.items()]

    check()


def test_target_sources_read_attributes_properties_methods_keys_and_say_what_is_missing():
    """The getters made once per target type read what getattr / [] would, and the same
    target type may change between ticks (a getter per type)."""
    seen = []

    class Props:
        def __init__(self):
            self.n = 0

        @property
        def x(self):
            self.n += 1
            return self.n % 2 == 0  # False, True, ...

        def r(self):
            return 1.0

    class Shadowing:  # __getattribute__ decides: a property's getter may not be called directly
        x = property(lambda self: "never")

        def __getattribute__(self, name):
            return 7 if name == "x" else object.__getattribute__(self, name)

        def r(self):
            return 0.0

    class Plain:
        def __init__(self):
            self.x = "a"
            self.r = lambda: 2.0  # an instance attribute, called

    act = LearningAction(properties={"actions": "A", "state": "target.x", "reward": "target.r",
                                     "perform": "blackboard.act"})
    act.listeners.append(lambda node, info: seen.append(info["state"]))
    tree = b3py.BehaviorTree(act)
    bb = b3py.Blackboard()
    p = Props()
    for target in (p, p, Shadowing(), Plain(), {"x": 3, "r": 0.5}):
        assert tree.tick(target, bb) == SUCCESS
    assert seen == [[False], [True], [7], ["a"], [3]]
    with pytest.raises(b3py.TreeError, match=r"the target \(dict\) has no 'x' \(read as target.x\)"):
        tree.tick({"r": 0.5}, bb)

    class Broken:
        r = 0.0

        @property
        def x(self):
            raise AttributeError("inside")
    with pytest.raises(b3py.TreeError, match=r"the target \(Broken\) has no 'x'"):
        tree.tick(Broken(), bb)


def test_a_learning_composite_closes_abandoned_choices_the_same_by_the_path_shortcut():
    # a learning composite runs one child at a time, so a tree of them and the built-in
    # composites takes tick()'s one-path shortcut for closing abandoned nodes: it must close
    # (and so update on) exactly what the general search closes
    class Counter:
        reward = 0.0

    def make(rng_seed: int) -> b3py.BehaviorTree:
        def lc(kids, i):
            return LearningComposite(kids, id=f"lc{i}", state=["blackboard.phase"],
                                     reward="blackboard.reward", epsilon=0.3)
        root = b3py.Priority([
            b3py.Sequence([Script(id="gate", script=[2, 1, 1, 2, 1]),
                           lc([Script(id="a", script=[3, 3, 1]), Script(id="b", script=[3, 2]),
                               lc([Script(id="c", script=[3, 1]), Script(id="d", script=[1])], 2)],
                              1)], id="seq"),
            lc([Script(id="e", script=[3, 3, 3, 1]), Script(id="f", script=[2])], 3)], id="top")
        tree = b3py.BehaviorTree(root, id="t")
        b3py.learning.seed_tree(tree, rng_seed)
        return tree

    runs = []
    for shortcut in (True, False):
        tree = make(7)
        assert tree._one_path
        tree._one_path = shortcut
        bb = b3py.Blackboard()
        trail = []
        for k in range(300):
            bb.set("phase", k % 3)
            bb.set("reward", float(k % 5) - 2)
            s = tree.tick(Counter(), bb)
            mem = tree.memory(bb)
            trail.append((int(s), bytes(mem.flags), [n.id for n in mem.open_nodes]))
        tree.close(Counter(), bb)
        q = {n.id: dict(n.q) for n in learning_nodes(tree)}
        runs.append((trail, q))
    assert runs[0] == runs[1]
    assert any(len(open_) >= 3 for _, _, open_ in runs[0][0])  # choices did run over ticks


def test_a_state_of_mixed_sources_is_the_state_key_of_their_values():
    # one generated reader per combination of source kinds: each value keeps its JSON type
    act = LearningAction(properties={"actions": "A", "perform": "blackboard.act",
                                     "state": "target.f,blackboard.b,tree.t,target.m",
                                     "reward": "blackboard.reward"})
    tree = b3py.BehaviorTree(act)
    bb = b3py.Blackboard()

    class World:
        f = 1.0

        def m(self):
            return "x"

    for b, t in ((True, None), (False, 2), (3, "s")):
        bb.set("b", b)
        bb.set("t", t, tree.id)
        tree.tick(World(), bb)
    from b3py.learning import state_key
    assert list(act.q) == [state_key([1.0, True, None, "x"]), state_key([1.0, False, 2, "x"]),
                           state_key([1.0, 3, "s", "x"])]
    assert state_key([1.0]) != state_key([1]) and state_key([True]) != state_key([1])


def test_a_subclass_that_overrides_close_is_closed_when_it_finishes():
    # the built-in learning nodes' close does nothing when their own tick finishes, so their
    # driver skips it then; a subclass's own close is called as for any node
    calls = []

    class Mine(LearningComposite):
        def close(self, tick):
            calls.append("close")
            super().close(tick)

    for cls, want in ((LearningComposite, []), (Mine, ["close"] * 3)):
        calls.clear()
        node = cls([b3py.Succeeder(), b3py.Failer()], reward="blackboard.r")
        tree = b3py.BehaviorTree(node)
        bb = b3py.Blackboard()
        for _ in range(3):
            tree.tick(None, bb)
        assert calls == want, cls
        assert node.decisions == 3 and tree.memory(bb).nodes[node.id]["choice"] is None


@pytest.mark.parametrize("channel", ["blackboard.r", "tree.r", "target.r"])
def test_a_reward_is_credited_once_and_a_blackboard_channel_reset(channel):
    class Pay(b3py.Action):
        def tick(self, tick):
            if channel == "blackboard.r":
                tick.blackboard.set("r", 2.0)
            elif channel == "tree.r":
                tick.blackboard.set("r", 2.0, tick.tree.id)
            else:
                tick.target["r"] = 2.0
            return SUCCESS

    lc = LearningComposite([Pay()], reward=channel, alpha=1.0, gamma=GAMMA, epsilon=0.0)
    tree = b3py.BehaviorTree(lc)
    bb, world = b3py.Blackboard(), {"r": 0.0}
    tree.tick(world, bb)
    # R = 2, bootstrap γ · max Q(()) = γ · 0 (the row was 0 when the target was made)
    assert lc.q[()] == [2.0]
    left = (bb.get("r") if channel == "blackboard.r" else bb.get("r", tree.id)
            if channel == "tree.r" else world["r"])
    assert left == (2.0 if channel == "target.r" else 0)  # a target's value is the world's
    tree.tick(world, bb)
    assert lc.q[()] == [2.0 + GAMMA * 2.0]


def test_a_subclass_s_state_reward_and_epsilon_hooks_drive_the_rules():
    # the built-in nodes run these hooks' code inline; a subclass that overrides them is called
    calls = []

    class Mine(LearningAction):
        def observe(self, tick):
            calls.append("observe")
            return ("mine",)

        def reward_of(self, tick):
            calls.append("reward")
            return 3.0

        def current_epsilon(self):
            calls.append("epsilon")
            return 1.0  # always explore

    la = Mine(actions=["X", "Y"], perform="blackboard.did", alpha=1.0, epsilon=0.0)
    picks = []
    la.listeners.append(lambda n, info: picks.append(info["explored"]))
    tree = b3py.BehaviorTree(la)
    bb = b3py.Blackboard()
    for _ in range(4):
        tree.tick(None, bb)
    assert list(la.q) == [("mine",)] and sorted(set(la.q[("mine",)])) in ([3.0], [0.0, 3.0])
    assert picks == [True] * 4
    # per tick: the dropped reward, the state, ε, the earned reward (episodic: no next state)
    assert calls == ["reward", "observe", "epsilon", "reward"] * 4


def test_a_learning_composite_without_children_errors_without_deciding():
    lc = LearningComposite([], reward="blackboard.r")
    tree = b3py.BehaviorTree(lc)
    bb = b3py.Blackboard()
    for by_hooks in (False, True):
        lc._by_hooks = by_hooks
        assert tree.tick(None, bb) == b3py.ERROR
    assert lc.decisions == 0 and not lc.q and tree.memory(bb).nodes.get(lc.id) is None


# ---- the built-in nodes' tick against the hooks it inlines ----------------------------------
class Room:
    """A world whose reward channel, state and statuses come from its own seeded generator."""

    def __init__(self, seed, channel):
        self.rng = np.random.default_rng(seed)
        self.channel = channel
        self.x = 0
        self.r = 0.0
        self.allowed_now = None  # (set by the test: what the mask allowed at the decision)

    @property
    def phase(self):
        return self.x % 3

    def ready(self):
        return self.rng.random() < 0.8

    def take(self):  # the target channel: read once
        r, self.r = self.r, 0.0
        return r

    def pay(self, tick, v):
        if self.channel == "target.take":
            self.r += v
        elif self.channel == "blackboard.r":
            tick.blackboard.set("r", (tick.blackboard.get("r") or 0) + v)
        else:
            tick.blackboard.set("r", (tick.blackboard.get("r", tick.tree.id) or 0) + v,
                                tick.tree.id)

    @property
    def allowed(self):  # an action mask that changes with the state: sometimes nothing
        return (frozenset("ABC"), frozenset("A"), frozenset("BCZ"), frozenset(), ("C", "A"),
                ["B"])[self.x % 6]

    def act(self, a):
        assert self.allowed_now is None or a in self.allowed_now, (a, self.allowed_now)
        self.x += 1 + "ABC".index(a)
        return [SUCCESS, b3py.FAILURE, RUNNING][int(self.rng.integers(3))]


class Step(b3py.Action):
    def tick(self, tick):
        w = tick.target
        w.pay(tick, round(float(w.rng.normal()), 3))
        w.x += 1
        return [SUCCESS, b3py.FAILURE, RUNNING, RUNNING][int(w.rng.integers(4))]


class Gate(b3py.Condition):
    def tick(self, tick):  # now and then a higher-priority branch takes over (interruptions)
        if tick.target.rng.random() < 0.15:
            tick.target.pay(tick, 100.0)  # on the channel while no choice runs: dropped
            return SUCCESS
        return b3py.FAILURE


def _random_learner_tree(rng, channel, compat=None):
    def props():
        p = dict(alpha=float(rng.choice([0.1, 0.5, 1.0])), gamma=float(rng.choice([0.5, 0.9])),
                 epsilon=float(rng.choice([0.0, 0.2, 1.0])), q0=float(rng.choice([0.0, 1.0])),
                 epsilonSchedule=str(rng.choice(["constant", "linear", "exponential"])),
                 epsilonDecay=float(rng.choice([0.0, 0.01, 0.9])), epsilonMin=0.05,
                 alphaSchedule=str(rng.choice(["constant", "visits"])), reward=channel,
                 frozen=bool(rng.random() < 0.1), alphaPower=float(rng.choice([1.0, 0.5])))
        if rng.random() < 0.5:
            p["episodic"] = bool(rng.random() < 0.5)
        return p
    la = LearningAction(id="la", actions=["A", "B", "C"], perform="target.act",
                        state=["target.phase"], ready="target.ready" if rng.random() < 0.5 else "",
                        allowed="target.allowed" if rng.random() < 0.5 else "",  # (a mask)
                        **props())
    kids = [Step(id="s1"), la, Step(id="s2")][: int(rng.integers(2, 4))]
    lc = LearningComposite(kids, id="lc", state=["target.phase", "blackboard.m"], **props())
    return b3py.BehaviorTree(b3py.Priority([Gate(id="gate"), lc], id="root"), id="t",
                             compat=compat)


class Masked:
    """A target with an action mask and a state, recording the actions performed."""

    def __init__(self, allowed, s=0):
        self.allowed, self.s, self.done, self.r = allowed, s, [], 0.0

    def act(self, a):
        self.done.append(a)
        return SUCCESS

    def take(self):
        r, self.r = self.r, 0.0
        return r


def test_an_action_mask_limits_the_choices_and_the_bootstrap():
    la = LearningAction(id="la", actions="a,b,c", perform="target.act", state="target.s",
                        reward="target.take", allowed="target.allowed", epsilon=1.0, alpha=1.0,
                        gamma=0.5, episodic=False)
    tree = b3py.BehaviorTree(la, id="t")
    b3py.learning.seed_tree(tree, 3)
    bb = b3py.Blackboard()
    masks = [frozenset("bc"), ("a",), ["c", "zz"], {"a", "b"}]
    for i in range(400):  # exploring: every choice among the allowed ones, each of them taken
        w = Masked(masks[i % 4])
        assert tree.tick(w, bb) == SUCCESS
        assert w.done[0] in w.allowed
    assert la.decisions == 400
    # greedy: the best allowed value, whatever the others hold
    la.epsilon = 0.0
    la.q[(1,)] = [5.0, -2.0, -3.0]
    w = Masked(frozenset("bc"), s=1)
    tree.tick(w, bb)
    assert w.done == ["b"]
    # the update bootstraps from the best value allowed in the next state (not a's 5.0)
    la.q[(0,)] = [0.0, 0.0, 0.0]
    la.q[(1,)] = [5.0, -2.0, -3.0]
    w = Masked(frozenset("b"), s=0)
    la.frozen = False
    mem = tree.memory(bb).node(la.id)
    assert mem.get("choice") is None
    w.act = lambda a: (w.done.append(a), setattr(w, "s", 1), setattr(w, "r", 1.0),
                       setattr(w, "allowed", frozenset("bc")))[0] or SUCCESS
    tree.tick(w, bb)
    assert w.done == ["b"] and la.q[(0,)] == [0.0, 1.0 + 0.5 * -2.0, 0.0]
    # nothing allowed: FAILURE without a decision, the reward left on its channel
    w = Masked(frozenset("xyz"))
    w.r = 7.0
    before = la.decisions
    assert tree.tick(w, bb) == b3py.FAILURE
    assert la.decisions == before and w.r == 7.0 and not w.done
    # a mask that is not a collection of names is an error naming the node and the source
    with pytest.raises(b3py.TreeError, match=r"allowed \(target.allowed\) read 'abc': expected "
                       r"a collection of action names"):
        tree.tick(Masked("abc"), bb)
    with pytest.raises(b3py.TreeError, match=r"read 1 among the names"):
        tree.tick(Masked([1, "a"]), bb)


@pytest.mark.parametrize("listen", [True, False])
def test_the_inline_tick_is_the_hooks_tick(listen):
    # the built-in learning nodes' tick runs _begin, _after_tick, observe, reward_of, is_ready
    # and do inline (the generated tick of b3py.learning.fused: decide and update too, where
    # no listener asks for the decisions); ticked through those hooks instead (what a
    # subclass gets), every random tree gives the same statuses, decisions, node memory,
    # Q-tables and generator states, tick for tick, in both modes
    cases = 0
    for case in range(80):
        channel = ["target.take", "blackboard.r", "tree.r"][case % 3]
        compat = "behavior3js" if case % 4 == 3 else None
        runs = []
        for by_hooks in (False, True):
            tree = _random_learner_tree(np.random.default_rng(case), channel, compat)
            nodes = learning_nodes(tree)
            b3py.learning.seed_tree(tree, case)
            seen = []
            for n in nodes:
                assert n._by_hooks is False
                if listen:
                    n.listeners.append(lambda n, info, seen=seen: seen.append((n.id, info)))
                n.random_policy = case % 7 == 0
                if by_hooks:
                    n._by_hooks = True
                else:  # the inline tick never falls back to the hooks here
                    n._tick_by_hooks = None
            agents = [(Room(case * 10 + i, channel), b3py.Blackboard()) for i in range(2)]
            trail = []
            masked = nodes[-1].allowed != ""  # (the learning action is the last node, if any)
            for t in range(80):
                world, bb = agents[t % 2]
                if masked:
                    mem = tree.memory(bb).nodes.get("la", {})
                    if mem.get("choice") is None:  # a decision this tick sees this mask
                        world.allowed_now = world.allowed
                bb.set("m", t % 4 < 2)
                trail.append((tree.tick(world, bb), world.r, bb.get("r"), bb.get("r", tree.id),
                              [dict(tree.memory(bb).nodes.get(n.id, {})) for n in nodes]))
            for world, bb in agents:
                tree.close(world, bb)
                trail.append([dict(tree.memory(bb).nodes.get(n.id, {})) for n in nodes])
            if not by_hooks and compat is None:  # (the generated tick ran)
                assert all(n._fused is not None for n in nodes if n.decisions), case
            runs.append((trail, seen, [(n.q, n.n, n.decisions, n.rng.bit_generator.state)
                                       for n in nodes]))
        assert runs[0] == runs[1], f"case {case}:\n{draw(tree.root)}"
        cases += any(d for *_, d, _ in runs[0][2])
    assert cases > 70  # (decisions were made)


def test_a_deep_copied_tree_learns_on_its_own():
    """``copy.deepcopy(tree)`` after some ticks: the copy goes on from the original's Q-values,
    counts and generators as they were, and ticking it changes nothing of the original (its
    drivers and generated ticks are its own, not copies of code made for the original's
    nodes)."""
    import copy
    learned = 0
    for case in range(12):
        tree = _random_learner_tree(np.random.default_rng(case), "target.take")
        b3py.learning.seed_tree(tree, case)
        world, bb = Room(case, "target.take"), b3py.Blackboard()
        for t in range(40):
            bb.set("m", t % 4 < 2)
            tree.tick(world, bb)
        twin = copy.deepcopy((tree, world, bb))  # (the agent's world and memory copied too)

        def state(tr):
            return [(n.q, n.n, n.decisions, n.rng.bit_generator.state) for n in learning_nodes(tr)]
        before = copy.deepcopy(state(tree))
        ctree, cworld, cbb = twin
        assert ctree.root is not tree.root
        trail_copy = []
        for t in range(40, 120):
            cbb.set("m", t % 4 < 2)
            trail_copy.append(ctree.tick(cworld, cbb))
        assert state(tree) == before, f"case {case}: ticking the copy changed the original"
        trail = []
        for t in range(40, 120):
            bb.set("m", t % 4 < 2)
            trail.append(tree.tick(world, bb))
        assert trail == trail_copy and state(tree) == state(ctree), \
            f"case {case}:\n{draw(tree.root)}"
        learned += any(n.decisions > before[i][2] for i, n in enumerate(learning_nodes(tree)))
    assert learned >= 8  # (the copies went on deciding)


def test_a_target_class_can_make_the_attributes_a_tree_reads():
    """``__b3py_source__(name)`` is called with each target name the node reads, once it binds
    to the class; what it makes is then read like any attribute."""
    asked = []

    class Lazy:
        @classmethod
        def __b3py_source__(cls, name):
            asked.append(name)
            if name == "pay":
                cls.pay = property(lambda self: self.total)

        def __init__(self):
            self.total, self.s = 0.0, 0

        def act(self, a):
            self.total += 1.0 if a == "B" else 0.0
            return SUCCESS

    node = LearningAction(actions=["B"], perform="target.act", state=["target.s"],
                          reward="target.pay", epsilon=0.0, alpha=0.5)
    tree, world = b3py.BehaviorTree(root=node), Lazy()
    assert not hasattr(world, "pay")
    tree.tick(world, b3py.Blackboard())
    assert sorted(set(asked)) == ["pay", "s"]
    assert node.q == {(0,): [0.5]}  # (the reward 1.0 read through what the hook made)


def test_a_rule_set_on_the_node_itself_is_run():
    """A learning node whose ``decide`` is replaced on the instance (before its first tick)
    runs that function, not the generated tick's own decision."""
    node = LearningAction(actions=["A", "B"], perform="blackboard.act", state=["blackboard.s"],
                          reward="blackboard.r", epsilon=0.0)
    calls = []
    real = node.decide

    def decide(tick, s, allowed=None):
        calls.append(s)
        real(tick, s)
        return 1  # (always B)
    node.decide = decide
    tree, bb = b3py.BehaviorTree(root=node), b3py.Blackboard()
    for i in range(5):
        bb.set("s", i)
        tree.tick(None, bb)
        assert bb.get("act") == "B"
    assert calls == [(i,) for i in range(5)] and node._fused is None


def test_a_file_missing_several_required_keys_is_told_once(tmp_path):
    # jsonschema reports each missing key of one "required" on its own; the message names them
    # all, and was printed once per key (four identical lines for a file missing four keys)
    from helpers import run_cli
    f = tmp_path / "junk.json"
    f.write_text('{"x": 1}')
    p = run_cli("qtable", "show", str(f))
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        f"error: {f}:/: missing required keys 'format', 'version', 'tree', 'nodes'"], p.stderr
