"""b3py.batch: N agents in one call, each exactly as the scalar tick ticks it alone.

The differential test builds random trees over every batched node (the classic built-ins, a
scripted leaf whose statuses depend on the agent and on its own calls, leaves with hooks ticked
agent by agent and leaves with batched hooks) and compares, tick by tick and agent by agent, the
status, every node's open flag, every Mem composite's running child, the tick budget's
exhaustion and the order of every hook call with the scalar ``BehaviorTree.tick``.
"""

from __future__ import annotations

import json

import helpers
import numpy as np
import pytest
from helpers import DECORATORS, LEAVES, FakeClock

import b3py
import b3py.batch
from b3py.batch import BatchTree

S, F, R, E = 1, 2, 3, 4


class Scripted(b3py.Action):
    """Status ``script[(agent * 3 + k) % len(script)]``, k the agent's own call count here."""

    props = (b3py.Prop("script", b3py.Json(), [1]),)

    def _next(self, agent: int, k: int) -> int:
        return self.script[(agent * 3 + k) % len(self.script)]

    def tick(self, tick):
        mem = tick.memory(self)
        k = mem.get("k", 0)
        mem["k"] = k + 1
        return self._next(tick.target[0], k)

    def tick_batch(self, tick):
        mem = tick.memory(self)
        k = mem.get("k")
        if k is None:
            k = mem["k"] = np.zeros(tick.tree.agents, np.int64)
        a = tick.agents
        script = np.asarray(self.script)
        out = script[(a * 3 + k[a]) % len(script)]
        k[a] += 1
        return out


class Hooked(Scripted):
    """A Scripted leaf with every scalar hook (and no batched ones): ticked agent by agent."""

    tick_batch = None  # type: ignore[assignment]

    def _log(self, tick, what):
        agent, log = tick.target
        log[agent].append((what, self.id))

    def enter(self, tick):
        self._log(tick, "enter")

    def open(self, tick):
        self._log(tick, "open")

    def close(self, tick):
        self._log(tick, "close")

    def exit(self, tick):
        self._log(tick, "exit")


class BatchHooked(Scripted):
    """A Scripted leaf with batched open and close hooks and a scalar twin of each."""

    def open(self, tick):
        tick.target[1][tick.target[0]].append(("open", self.id))

    def close(self, tick):
        tick.target[1][tick.target[0]].append(("close", self.id))

    def open_batch(self, tick):
        for a in tick.agents.tolist():
            tick.target[a].append(("open", self.id))

    def close_batch(self, tick):
        for a in tick.agents.tolist():
            tick.target[a].append(("close", self.id))


NAMES = {"Scripted": Scripted, "Hooked": Hooked, "BatchHooked": BatchHooked}
COMPOSITES = [*helpers.COMPOSITES, "Parallel"]  # (every classic built-in: Parallel too)


def random_tree(rng: np.random.Generator, max_depth: int = 5) -> dict:
    nodes: dict[str, dict] = {}

    def make(depth: int) -> str:
        nid = f"n{len(nodes)}"
        spec: dict = {"id": nid, "properties": {}}
        nodes[nid] = spec
        r = rng.random()
        if depth >= max_depth or r < 0.35:
            u = rng.random()
            if u < 0.6:
                spec["name"] = str(rng.choice(["Scripted", "Scripted", "Hooked", "BatchHooked"]))
                n = int(rng.integers(1, 6))
                spec["properties"]["script"] = [int(x) for x in rng.choice(
                    [1, 2, 3, 4], size=n, p=[0.36, 0.3, 0.3, 0.04])]
            else:
                spec["name"] = str(rng.choice(LEAVES))
                if spec["name"] == "Wait":  # (the clock's 10 ms steps land on 10, 20 and 30)
                    spec["properties"]["milliseconds"] = int(rng.choice([0, 10, 20, 25, 30]))
        elif r < 0.7:
            spec["name"] = str(rng.choice(COMPOSITES))
            k = int(rng.integers(0, 4))
            spec["children"] = [make(depth + 1) for _ in range(k)]
            if spec["name"] == "Parallel":
                spec["properties"] = {"minSuccess": int(rng.integers(-1, k + 1)),
                                      "minFailure": int(rng.integers(1, k + 2))}
        else:
            name = str(rng.choice(DECORATORS))
            spec["name"] = name
            if name == "MaxTime":  # limits the 10 ms steps land on, and ones between
                spec["properties"]["maxTime"] = int(rng.choice([5, 10, 15, 20, 25, 30]))
            elif name != "Inverter":
                spec["properties"]["maxLoop"] = int(rng.choice([-1, 1, 2, 3] if name != "Limiter"
                                                               else [1, 2, 3]))
            if rng.random() < 0.95:
                spec["child"] = make(depth + 1)
        return nid

    root = make(0)
    return {"title": "random", "root": root, "nodes": nodes}


def scalar_state(tree: b3py.BehaviorTree, boards: list) -> tuple[np.ndarray, dict]:
    """Every node's open flag for every agent, and each Mem composite's running child."""
    flags = np.array([[bool(tree.memory(bb).flags[n._idx]) for bb in boards]
                      for n in tree.nodes()])
    running = {}
    for n in tree.nodes():
        if isinstance(n, (b3py.MemSequence, b3py.MemPriority)):
            running[n.id] = [tree.memory(bb).running_child(n.id)
                             if tree.memory(bb).flags[n._idx] else -1 for bb in boards]
    return flags, running


def compare(data: dict, agents: int, ticks: int, budget: int, all_flags: bool = True) -> None:
    ca, cb = FakeClock(), FakeClock()
    scalar = b3py.load(json.loads(json.dumps(data)), NAMES, clock=ca)
    batch = BatchTree(b3py.load(data, NAMES, clock=cb), agents, all_flags=all_flags)
    scalar.tick_budget = batch.tree.tick_budget = budget
    boards = [b3py.Blackboard() for _ in range(agents)]
    log_s: list[list] = [[] for _ in range(agents)]
    log_b: list[list] = [[] for _ in range(agents)]
    per_agent = [(a, log_b) for a in range(agents)]
    shape = json.dumps(data)
    for t in range(ticks):
        ca.now += 10
        cb.now += 10
        want = []
        spent = []
        for a in range(agents):
            want.append(int(scalar.tick((a, log_s), boards[a])))
            if scalar.exhausted is not None:
                spent.append((a, scalar.exhausted))
        got = batch.tick(log_b, per_agent)
        assert got.tolist() == want, f"tick {t + 1}: statuses differ in {shape}"
        assert batch.exhausted.tolist() == [a for a, _ in spent], (
            f"tick {t + 1}: exhaustion differs in {shape}")
        for a, why in spent:  # the loop that found the budget spent
            n = batch.exhausted_node(a)
            assert f"in {type(n).name} {n.display_title()!r} ({n._source_ptr})" in why
        flags, running = scalar_state(scalar, boards)
        for n in scalar.nodes():
            m = batch.tree.find(n.id)
            if all_flags or b3py.batch.nodes._tracked(m):
                assert batch.is_open(m).tolist() == flags[n._idx].tolist(), (
                    f"tick {t + 1}: open flags of {n.id} differ in {shape}")
            if n.id in running:
                assert batch.running_child(m).tolist() == running[n.id], (
                    f"tick {t + 1}: running child of {n.id} differs in {shape}")
        assert log_b == log_s, f"tick {t + 1}: hook calls differ in {shape}"
    for a in range(agents):
        scalar.close((a, log_s), boards[a])
    batch.close(log_b, per_agent)
    assert log_b == log_s, f"close: hook calls differ in {shape}"
    assert not np.any([batch.is_open(n) for n in batch.tree.nodes()
                       if all_flags or b3py.batch.nodes._tracked(n)])


@pytest.mark.parametrize("seed", range(6))
def test_batch_equals_the_scalar_tick_on_random_trees(seed):
    rng = np.random.default_rng(seed)
    done = 0
    while done < 25:
        data = random_tree(rng)
        try:  # (the loader refuses a Repeater that can only loop forever)
            b3py.load(data, NAMES)
        except b3py.LoadError:
            continue
        done += 1
        compare(data, agents=int(rng.integers(1, 24)), ticks=14,
                budget=int(rng.choice([30, 200, 5_000_000])), all_flags=bool(rng.random() < 0.7))


def tree_of(spec, ids=None) -> dict:
    """A tree file from nested (name, properties, children...) tuples."""
    nodes: dict[str, dict] = {}

    def add(node) -> str:
        name, props, *kids = node
        nid = f"n{len(nodes)}"
        nodes[nid] = d = {"id": nid, "name": name, "properties": props}
        if name in COMPOSITES:
            d["children"] = [add(k) for k in kids]
        elif kids:
            d["child"] = add(kids[0])
        return nid

    return {"title": "case", "root": add(spec), "nodes": nodes}


def run_(*script):
    return ("Scripted", {"script": list(script)})


def hooked(*script):
    return ("Hooked", {"script": list(script)})


# the time-based nodes with the 10 ms clock landing on their limits, Parallel leaving children
# open, Mem composites resuming, loops using up the budget: each case for agents at every phase
# of the scripts
CASES = {
    "MaxTime on the limit": ("MaxTime", {"maxTime": 20}, run_(3, 3, 3, 3, 1)),
    "MaxTime over a hooked leaf": ("Priority", {}, ("MaxTime", {"maxTime": 10}, hooked(3, 3, 1)),
                                   hooked(1)),
    "Wait on the limit": ("Sequence", {}, run_(1, 1, 2), ("Wait", {"milliseconds": 20})),
    "MaxTime around Wait": ("MaxTime", {"maxTime": 30}, ("Wait", {"milliseconds": 30})),
    "Parallel closes what it left running": (
        "Parallel", {"minSuccess": 1, "minFailure": 2}, hooked(3, 1), hooked(1, 3, 3, 2),
        ("Sequence", {}, hooked(3, 3, 1), hooked(3, 2))),
    "MemSequence resumes": ("MemSequence", {}, hooked(1, 3), run_(3, 1, 2), hooked(3, 1, 1)),
    "MemPriority resumes": ("MemPriority", {}, run_(2, 3), hooked(3, 2, 2), run_(2, 1)),
    "a running branch abandoned": ("Priority", {}, ("Sequence", {}, run_(1, 2), hooked(3)),
                                   ("MemSequence", {}, hooked(3, 1), hooked(1, 3))),
    "loops end at a RUNNING child": ("Repeater", {"maxLoop": -1}, (
        "RepeatUntilFailure", {"maxLoop": 3}, run_(1, 1, 3, 2))),
    "a loop uses up the budget": ("Repeater", {"maxLoop": -1}, (
        "Sequence", {}, run_(1, 1, 2, 1), hooked(1, 2))),
    "nested loops use up the budget": ("Priority", {}, ("RepeatUntilSuccess", {"maxLoop": -1}, (
        "Repeater", {"maxLoop": 4}, run_(2, 2, 2, 1, 2, 2, 2, 2))), hooked(1)),
    "the first loop to find the budget spent": ("Repeater", {"maxLoop": -1}, (
        "MaxTime", {"maxTime": 5}, ("Repeater", {"maxLoop": -1}, ("Inverter", {}, (
            "Limiter", {"maxLoop": 1}, ("Wait", {"milliseconds": 5})))))),
    "Limiter counts across activations": ("Repeater", {"maxLoop": 2},
                                          ("Limiter", {"maxLoop": 3}, run_(1, 3, 2))),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_batch_equals_the_scalar_tick_on_boundary_cases(case):
    for all_flags in (True, False):
        compare(tree_of(CASES[case]), agents=12, ticks=12, budget=60, all_flags=all_flags)


def npc_tree() -> b3py.BehaviorTree:
    class See(b3py.Condition):
        def tick_batch(self, tick):
            return b3py.batch.status(tick.target["enemy"][tick.agents])

    class Act(b3py.Action):
        def tick_batch(self, tick):
            return np.full(len(tick.agents), R, np.int8)

    return b3py.BehaviorTree(b3py.Priority([b3py.Sequence([See(), Act()]), b3py.Runner()]))


def test_a_batch_of_npcs_ticks_all_agents_in_one_call():
    n = 10_000
    bt = BatchTree(npc_tree(), n)
    enemy = np.zeros(n, bool)
    enemy[::3] = True
    s = bt.tick({"enemy": enemy})
    assert s.dtype == np.int8 and s.shape == (n,)
    assert (s == R).all()
    assert len(bt) == n and "agents=10000" in repr(bt)


def test_leaf_statuses_of_the_wrong_shape_are_an_error_naming_the_leaf():
    class Bad(b3py.Action):
        def tick_batch(self, tick):
            return np.array([S])

    bt = BatchTree(b3py.BehaviorTree(b3py.Sequence([Bad(title="broken")])), 5)
    with pytest.raises(b3py.TreeError, match=r"'broken'.*tick_batch returned shape \(1,\): "
                                             r"expected one status for each of the 5 agents"):
        bt.tick()


def test_trees_the_batch_does_not_run_are_refused_with_every_reason():
    class Mine(b3py.Composite):
        def tick(self, tick):
            return S

    data = {"title": "t", "root": "a", "nodes": {
        "a": {"id": "a", "name": "Sequence", "children": ["b", "c", "r", "lc"]},
        "b": {"id": "b", "name": "Mine", "children": []},
        "c": {"id": "c", "name": "LearningAction",
              "properties": {"actions": "x,y", "state": "", "reward": "target.r"}},
        "r": {"id": "r", "name": "Repeater", "properties": {"maxLoop": 3}, "child": "d"},
        "d": {"id": "d", "name": "LearningAction",
              "properties": {"actions": "x,y", "state": "", "reward": "target.r"}},
        "lc": {"id": "lc", "name": "LearningComposite", "children": ["e"]},
        "e": {"id": "e", "name": "Succeeder"}}}
    with pytest.raises(b3py.TreeError) as e:
        b3py.batch.load(data, {"Mine": Mine}, agents=3)
    msg = str(e.value)
    assert "/nodes/b: <Mine" in msg and "composite or decorator of the user's own" in msg
    assert "/nodes/c: <LearningAction" in msg and "learning='per-agent'" in msg
    assert "/nodes/d: <LearningAction" in msg and "under a looping decorator (Repeater" in msg
    assert "/nodes/lc: <LearningComposite" in msg and "a learning composite: batch it" in msg
    with pytest.raises(b3py.TreeError) as e:  # per agent: the plain learning action is batched
        b3py.batch.load(data, {"Mine": Mine}, agents=3, learning="per-agent")
    assert "/nodes/c:" not in str(e.value) and "/nodes/lc:" not in str(e.value)
    assert "/nodes/d:" in str(e.value)
    with pytest.raises(b3py.TreeError, match="default mode only"):
        BatchTree(b3py.load({"title": "t", "root": "a", "nodes": {
            "a": {"id": "a", "name": "Succeeder"}}}, compat="behavior3js"), 2)
    for bad in (0, -1, 2.5, True):
        with pytest.raises(b3py.TreeError, match="agents must be a whole number"):
            BatchTree(npc_tree(), bad)
    # more agents than memory holds: a TreeError that says so, not numpy's MemoryError
    with pytest.raises(b3py.TreeError, match="not enough memory for the batch"):
        BatchTree(npc_tree(), 10 ** 13)


def test_open_flags_of_nodes_whose_open_does_nothing_are_kept_only_when_asked():
    bt = BatchTree(npc_tree(), 4)
    bt.tick({"enemy": np.ones(4, bool)})
    with pytest.raises(b3py.TreeError, match="all_flags=True"):
        bt.is_open(bt.tree.root)
    full = BatchTree(npc_tree(), 4, all_flags=True)
    full.tick({"enemy": np.ones(4, bool)})
    assert full.is_open(full.tree.root).all()


def test_status_helper():
    m = np.array([True, False, True])
    assert b3py.batch.status(m).tolist() == [S, F, S]
    assert b3py.batch.status(m, R, E).tolist() == [R, E, R]
    assert b3py.batch.status(m).dtype == np.int8


def test_a_projects_subtrees_run_in_the_batch():
    proj = {"scope": "project", "selectedTree": "main", "trees": [
        {"id": "sub", "title": "Sub", "root": "r", "nodes": {
            "r": {"id": "r", "name": "MemSequence", "children": ["w", "s"]},
            "w": {"id": "w", "name": "Scripted", "properties": {"script": [3, 1, 2]}},
            "s": {"id": "s", "name": "Hooked", "properties": {"script": [1, 3]}}}},
        {"id": "main", "title": "Main", "root": "p", "nodes": {
            "p": {"id": "p", "name": "Parallel", "properties": {"minSuccess": 1},
                  "children": ["a", "b"]},
            "a": {"id": "a", "name": "sub"}, "b": {"id": "b", "name": "sub"}}}]}
    compare(proj, agents=9, ticks=10, budget=1000)


class _Room:
    """One agent's own world: a state in 0..2 each tick, the reward of the last action, an
    action that sometimes runs for a while (so choices span ticks and get interrupted)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)
        self.r = 0.0
        self.step()

    def step(self):
        self.s = int(self.rng.integers(3))
        self.hungry = bool(self.rng.random() < 0.5)

    def act(self, name):
        self.r = 1.0 if "xyz"[self.s] == name or "ab"[self.s % 2] == name else -1.0
        return R if self.rng.random() < 0.3 else S


class IsHungry(b3py.Condition):
    def tick(self, tick):
        return S if tick.target.hungry else F


class IsAlarm(b3py.Condition):
    def tick(self, tick):
        return S if tick.target.s == 0 and tick.target.hungry else F


def _composite_tree():
    """An alarm that interrupts a learning composite choosing between eating (a learning
    action behind a condition) and wandering (another)."""
    data = _learners_tree()
    nodes = data["nodes"]
    nodes["top"] = {"id": "top", "name": "Priority", "children": ["alarm", "lc"]}
    nodes["alarm"] = {"id": "alarm", "name": "IsAlarm"}
    nodes["lc"] = {"id": "lc", "name": "LearningComposite", "children": ["q", "w"],
                   "properties": {"state": "target.s,target.hungry", "reward": "target.r",
                                  "epsilon": 0.25, "gamma": 0.9}}
    del nodes["p"]
    data["root"] = "top"
    return data


def _learners_tree():
    la = {"perform": "target.act", "state": "target.s", "reward": "target.r"}
    return {"title": "t", "root": "p", "nodes": {
        "p": {"id": "p", "name": "Priority", "children": ["q", "w"]},
        "q": {"id": "q", "name": "Sequence", "children": ["h", "eat"]},
        "h": {"id": "h", "name": "IsHungry"},
        "eat": {"id": "eat", "name": "LearningAction",
                "properties": {**la, "actions": "a,b", "epsilon": 0.3, "episodic": False}},
        "w": {"id": "w", "name": "LearningAction",
              "properties": {**la, "actions": "x,y,z", "epsilon": 0.2}}}}


@pytest.mark.parametrize("shape", ["actions", "composite"])
@pytest.mark.parametrize("agents", [1, 7, 40])
def test_learning_nodes_of_a_per_agent_batch_learn_what_separate_agents_learn(agents, shape):
    """``learning="per-agent"``: each agent's own Q-tables and generators, each agent its own
    world. The batch's statuses, Q-values, visit counts, decisions and each agent's node memory
    equal those of one tree per agent (agent a's seeded with SeedSequence(11, spawn_key=(a,))),
    tick for tick; the eating action is interrupted whenever hunger passes."""
    names = {"IsHungry": IsHungry, "IsAlarm": IsAlarm}
    make = _learners_tree if shape == "actions" else _composite_tree
    alone = [b3py.load(make(), names, seed=np.random.SeedSequence(11, spawn_key=(a,)))
             for a in range(agents)]
    bt = b3py.batch.load(make(), names, agents=agents, seed=11, learning="per-agent")
    w_s = [_Room(i) for i in range(agents)]
    w_b = [_Room(i) for i in range(agents)]
    boards = [b3py.Blackboard() for _ in range(agents)]
    for t in range(60):
        want = []
        for a in range(agents):
            w_s[a].step()
            want.append(int(alone[a].tick(w_s[a], boards[a])))
        for w in w_b:
            w.step()
        got = bt.tick(per_agent=w_b)
        assert got.tolist() == want, f"tick {t + 1}"
    for key in ("eat", "w") + (("lc",) if shape == "composite" else ()):
        made = 0
        for a in range(agents):
            mine, theirs = alone[a].find(key), bt.learner(key, a)
            assert (mine.q, mine.n, mine.decisions) == (theirs["q"], theirs["n"],
                                                        theirs["decisions"])
            made += mine.decisions
            got = bt.tree.memory(bt._boards[a]).nodes.get(key) if bt._boards[a] else None
            assert alone[a].memory(boards[a]).nodes.get(key) == got, (key, a)
        assert made > 0, key  # (the node did learn)
    assert bt.tree.find("eat").q == {}  # (the tree's own table is each agent's start)


# ---- the C heap under the batch's arrays (b3py.batch.heap) ------------------------------------
_FAULTS = r"""
import json, resource, sys
import numpy as np
import b3py, b3py.batch
from b3py.batch import heap

class Seen(b3py.Condition):
    def tick_batch(self, tick):
        return b3py.batch.status(tick.target[0][tick.agents])

class Hungry(b3py.Condition):
    def tick_batch(self, tick):
        return b3py.batch.status(tick.target[1][tick.agents])

class Busy(b3py.Action):
    def tick_batch(self, tick):
        return np.full(len(tick.agents), int(b3py.RUNNING), np.int8)

n, pad = int(sys.argv[1]), (None if sys.argv[2] == "auto" else int(sys.argv[2]))
rng = np.random.default_rng(1)
world = (rng.random(n) < 0.3, rng.random(n) < 0.3)
tree = b3py.BehaviorTree(b3py.Priority([b3py.Sequence([Seen(), Busy()]),
                                        b3py.Sequence([Hungry(), Busy()]), Busy()]))
bt = b3py.batch.BatchTree(tree, n, heap_pad=pad)
for _ in range(20):
    last = bt.tick(world)
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(40):  # (each result freed by the next: no memory kept from tick to tick)
    last = bt.tick(world)
faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0) / 40
print(json.dumps({"faults": faults, "pad": heap.pad(), "glibc": bool(heap._mallopt()),
                  "statuses": np.bincount(last, minlength=4).tolist()}))
"""


def _faults(n: int, pad: str) -> dict:
    import subprocess
    import sys
    env = {k: v for k, v in __import__("os").environ.items() if not k.startswith("MALLOC_")}
    r = subprocess.run([sys.executable, "-c", _FAULTS, str(n), pad], capture_output=True,
                       text=True, timeout=300, env=env, check=True)
    return json.loads(r.stdout)


def test_a_large_batch_keeps_its_freed_arrays_pages_instead_of_faulting_them_in_again():
    # 10^5 agents: each tick makes and frees arrays of the agents' size; with glibc's defaults
    # the heap's top went back to the system and came back page by page (~490 faults a tick)
    auto = _faults(100_000, "auto")
    if not auto["glibc"]:
        pytest.skip("the C library is not glibc: b3py.batch.heap changes nothing there")
    off = _faults(100_000, "0")
    assert auto["pad"] == b3py.batch.heap.pad_for(100_000) > 0 and off["pad"] == 0
    assert auto["statuses"] == off["statuses"]  # (the pad changes no result)
    assert auto["faults"] < 5, (auto, off)
    print("page faults a tick: heap_pad=0", off["faults"], "default", auto["faults"])


def test_heap_pad_reserve_never_lowers_and_leaves_the_environment_s_choice(monkeypatch):
    from b3py.batch import heap
    calls = []
    monkeypatch.setattr(heap, "_state", {"pad": 0, "mallopt": lambda p, v: calls.append(
        (p, v)) or 1})
    monkeypatch.delenv("MALLOC_TOP_PAD_", raising=False)
    assert heap.reserve(32 * heap.MIB) and heap.pad() == 32 * heap.MIB
    assert heap.reserve(16 * heap.MIB) and heap.pad() == 32 * heap.MIB  # not lowered
    assert calls == [(heap.M_TOP_PAD, 32 * heap.MIB)]
    monkeypatch.setenv("MALLOC_TOP_PAD_", "0")
    assert not heap.reserve(64 * heap.MIB) and heap.pad() == 32 * heap.MIB
    assert len(calls) == 1
    assert heap.pad_for(heap.AUTO_AGENTS - 1) == 0
    assert heap.pad_for(100_000) == 16 * heap.MIB and heap.pad_for(10 ** 7) == 64 * heap.MIB
    monkeypatch.delenv("MALLOC_TOP_PAD_")
    BatchTree(b3py.BehaviorTree(b3py.Succeeder()), heap.AUTO_AGENTS, heap_pad=0)
    assert len(calls) == 1  # heap_pad=0: the allocator left alone
    heap._state["pad"] = 0  # (as in a fresh process)
    BatchTree(b3py.BehaviorTree(b3py.Succeeder()), heap.AUTO_AGENTS - 1)
    assert len(calls) == 1  # a small batch: its arrays stay below glibc's thresholds
    BatchTree(b3py.BehaviorTree(b3py.Succeeder()), heap.AUTO_AGENTS)
    assert calls[-1] == (heap.M_TOP_PAD, heap.pad_for(heap.AUTO_AGENTS)) and len(calls) == 2
    for bad in (-1, 1.5, True, "1"):
        with pytest.raises(b3py.TreeError, match="heap_pad"):
            BatchTree(b3py.BehaviorTree(b3py.Succeeder()), 3, heap_pad=bad)
