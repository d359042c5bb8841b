"""Learning nodes on arrays (``learning="vectorised"``) and ``b3py trials --batch``: each agent
(each trial) gets exactly what its own tree and loop give it, draw for draw."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from b3py.cli.main import cli
from click.testing import CliRunner

import b3py
import b3py.batch
from b3py.batch.streams import Streams
from b3py.classic.display import render
from b3py.runs import trials
from b3py.runs.report import _clean  # (NaN as None, as the report writes it)

S, F, R = int(b3py.SUCCESS), int(b3py.FAILURE), int(b3py.RUNNING)
ROOT = Path(__file__).resolve().parent.parent


# ---- Streams: many generators' draws at once ----------------------------------------------------
@pytest.mark.parametrize("block", [None, 16, 37])
@pytest.mark.parametrize("n", [1, 5, 300])
def test_streams_give_each_agent_what_its_own_generator_gives(n, block):
    """Mixed ``random()`` and ``integers(k)`` calls (one bound for all, one per agent, bounds
    of 1 that draw nothing, bounds near 2^32 that reject often) on random subsets, far beyond
    the read-ahead block with small blocks (each agent read on at its own pace), from
    generators that already hold half of a 64-bit output."""
    mine = [np.random.default_rng(s) for s in range(n)]
    theirs = [np.random.default_rng(s) for s in range(n)]
    for g in (mine + theirs):
        g.integers(3)  # (a 32-bit draw: the high half waits in the generator)
    streams = Streams(mine, block=block)
    pick = np.random.default_rng(99)
    for step in range(1500):
        agents = np.flatnonzero(pick.random(n) < 0.6)
        kind = int(pick.integers(4))
        if kind == 0:
            got, want = streams.random(agents), [theirs[a].random() for a in agents]
        elif kind == 1:
            k = int(pick.integers(1, 6))
            got, want = streams.integers(agents, k), [theirs[a].integers(k) for a in agents]
        elif kind == 2:
            ks = pick.integers(1, 7, len(agents))
            got = streams.integers(agents, ks)
            want = [theirs[a].integers(int(k)) for a, k in zip(agents, ks)]
        else:
            k = 3_000_000_000  # (Lemire's rejection is frequent near 2^32)
            got, want = streams.integers(agents, k), [theirs[a].integers(k) for a in agents]
        assert np.array_equal(got, np.array(want, dtype=got.dtype)), (step, kind)
    for i in range(n):  # each generator continues where its draws left it
        g = streams.generator(i)
        assert (g.random(), g.integers(5)) == (theirs[i].random(), theirs[i].integers(5))
    agents = np.arange(n)  # and the streams go on after that
    assert np.array_equal(streams.random(agents), [t.random() for t in theirs])


def test_streams_refuse_generators_they_cannot_read():
    with pytest.raises(b3py.TreeError, match="PCG64"):
        Streams([np.random.Generator(np.random.MT19937(1))])


# ---- learning nodes on arrays against one tree per agent ---------------------------------------
def _noise(a, t, c):
    """A number in [0, 1) from an agent, a tick and a call count: the worlds' randomness,
    the same in both runs."""
    x = (np.asarray(a, np.int64) * 7919 + t * 104729 + np.asarray(c, np.int64) * 15485863)
    return ((x * 2654435761) % 1000003) / 1000003.0


class Rooms:
    """N agents' worlds in arrays: a room s (0-2), hunger, and the reward of the last act."""

    def __init__(self, n):
        self.n = n
        self.t = 0
        self.s = np.zeros(n, np.int64)
        self.hungry = np.zeros(n, bool)
        self.r = np.zeros(n)
        self.calls = np.zeros(n, np.int64)
        self.acts = np.zeros(n, np.int64)

    def step(self):
        self.t += 1
        a = np.arange(self.n)
        self.s = (a + self.t * (1 + a % 2)) % 3
        self.hungry = _noise(a, self.t, 0) < 0.5

    def ready(self, agents):
        return _noise(agents, self.t, 7) < 0.8

    def allowed(self, agents):
        """An action mask as a mapping of names to the agents' flags: one, two, three or no
        actions of x, y, z allowed (and a and b, for a node over those)."""
        u = _noise(agents, self.t, 11)
        return {"x": u < 0.6, "y": (u > 0.25) & (u < 0.8), "z": u > 0.9, "a": u < 0.5,
                "b": u > 0.7, "other": u > 0.0}

    def allowed_ab(self, agents):
        """The same mask for a node over a, b, as a 2-D array (a column per action)."""
        m = self.allowed(agents)
        return np.stack([m["a"], m["b"]], axis=1)

    def act(self, agents, names):
        self.calls[agents] += 1
        s = self.s[agents]
        good = (np.array(list("xyz"))[s] == names) | (np.array(list("ab"))[s % 2] == names)
        self.r[agents] = np.where(good, 1.0, -1.0)
        self.acts[agents] += 1
        return np.where(_noise(agents, self.t, self.calls[agents]) < 0.3, R, S).astype(np.int8)


class View:
    """Agent i's view of a world of arrays (Rooms, Corridors), as a scalar tree reads it: an
    array attribute is its value at i, a method is called for agent i alone."""

    def __init__(self, world, i):
        self.world, self.i = world, i

    def __getattr__(self, name):
        v = getattr(self.world, name)
        if callable(v):
            at = np.array([self.i])
            if name.startswith("allowed"):  # an action mask: the names allowed, as a scalar
                names = ("a", "b") if name == "allowed_ab" else None  # node reads it

                def mask():
                    m = v(at)
                    if names is not None:
                        return frozenset(n for n, ok in zip(names, m[0]) if ok)
                    return frozenset(n for n, ok in m.items() if ok[0])
                return mask
            return lambda *args: v(at, *(np.array([x]) for x in args))[0].item()
        return v[self.i].item()


class IsHungry(b3py.Condition):
    def tick(self, tick):
        return S if tick.target.hungry else F

    def tick_batch(self, tick):
        return b3py.batch.status(tick.target.hungry[tick.agents])


class IsAlarm(b3py.Condition):
    def tick(self, tick):
        return S if tick.target.s == 0 and tick.target.hungry else F

    def tick_batch(self, tick):
        t = tick.target
        return b3py.batch.status((t.s[tick.agents] == 0) & t.hungry[tick.agents])


_SETTINGS = {
    "plain": ({"epsilon": 0.3, "episodic": False}, {"epsilon": 0.2}, {"epsilon": 0.25}),
    "schedules": ({"epsilon": 0.9, "epsilonSchedule": "linear", "epsilonDecay": 0.01,
                   "epsilonMin": 0.05, "alphaSchedule": "visits", "alphaMin": 0.05,
                   "q0": 0.5, "ready": "target.ready"},
                  {"epsilon": 0.8, "epsilonSchedule": "exponential", "epsilonDecay": 0.97,
                   "gamma": 0.5, "episodic": False},
                  {"epsilon": 0.0, "q0": 1.0, "alphaSchedule": "visits", "alphaPower": 0.6}),
    "masked": ({"epsilon": 0.4, "episodic": False, "allowed": "target.allowed_ab",
                "ready": "target.ready"},
               {"epsilon": 0.3, "episodic": False, "allowed": "target.allowed", "q0": 0.5},
               {"epsilon": 0.2}),
}


def _tree(shape, settings):
    eat, wander, comp = _SETTINGS[settings]
    la = {"perform": "target.act", "state": "target.s", "reward": "target.r"}
    nodes = {
        "p": {"id": "p", "name": "Priority", "children": ["q", "w"]},
        "q": {"id": "q", "name": "Sequence", "children": ["h", "eat"]},
        "h": {"id": "h", "name": "IsHungry"},
        "eat": {"id": "eat", "name": "LearningAction",
                "properties": {**la, "actions": "a,b", **eat}},
        "w": {"id": "w", "name": "LearningAction",
              "properties": {**la, "actions": "x,y,z", **wander}}}
    root = "p"
    if shape == "composite":  # an alarm interrupts a learning composite over the two
        nodes["top"] = {"id": "top", "name": "Priority", "children": ["alarm", "lc"]}
        nodes["alarm"] = {"id": "alarm", "name": "IsAlarm"}
        nodes["lc"] = {"id": "lc", "name": "LearningComposite", "children": ["q", "w"],
                       "properties": {"state": "target.s,target.hungry", "reward": "target.r",
                                      "gamma": 0.9, **comp}}
        del nodes["p"]
        root = "top"
    if shape == "mem":  # a MemSequence resumes a running learning action
        nodes["m"] = {"id": "m", "name": "MemSequence", "children": ["p", "w2"]}
        nodes["w2"] = {"id": "w2", "name": "LearningAction",
                       "properties": {**la, "actions": "x,z", "state": "target.s,target.hungry"}}
        root = "m"
    return {"title": "t", "root": root, "nodes": nodes}


def _side_by_side(alone, bt, world, ticks, each=None):
    """Tick one tree per agent (each through its View of its world) and the batch (on its
    own copy of the world) ``ticks`` times, every agent's status equal each tick; ``each(t)``
    after each tick. Returns the two worlds and the trees' blackboards."""
    agents = len(alone)
    w_s, w_b = world(agents), world(agents)
    boards = [b3py.Blackboard() for _ in range(agents)]
    for t in range(ticks):
        w_s.step()
        want = [int(alone[a].tick(View(w_s, a), boards[a])) for a in range(agents)]
        w_b.step()
        got = bt.tick(w_b)
        assert got.tolist() == want, f"tick {t + 1}\n{render(bt.tree)}"
        if each is not None:
            each(t)
    return w_s, w_b, boards


def _same_tables(alone, bt, key):
    """Each agent's Q-table (row for row, in the order made), visit counts and decisions of
    node ``key`` equal its own tree's; the decisions made in all."""
    made = 0
    for a in range(len(alone)):
        mine, theirs = alone[a].find(key), bt.learner(key, a)
        assert list(mine.q.items()) == list(theirs["q"].items()), (key, a)
        assert (mine.n, mine.decisions) == (theirs["n"], theirs["decisions"]), (key, a)
        made += mine.decisions
    return made


@pytest.mark.parametrize("settings", sorted(_SETTINGS))
@pytest.mark.parametrize("shape", ["actions", "composite", "mem"])
@pytest.mark.parametrize("agents", [1, 9, 64])
def test_learning_nodes_on_arrays_learn_what_one_tree_per_agent_learns(agents, shape, settings):
    """Each agent's statuses tick by tick, Q-values (rows in the order they were made), visit
    counts, decisions and generator, after the episode's close (interrupted choices updated)
    equal those of one tree per agent, agent a's seeded with SeedSequence(11, spawn_key=(a,)),
    reading the same worlds through a scalar view."""
    names = {"IsHungry": IsHungry, "IsAlarm": IsAlarm}
    alone = [b3py.load(_tree(shape, settings), names,
                       seed=np.random.SeedSequence(11, spawn_key=(a,))) for a in range(agents)]
    bt = b3py.batch.load(_tree(shape, settings), names, agents=agents, seed=11,
                         learning="vectorised")
    w_s, w_b, boards = _side_by_side(alone, bt, Rooms, 80)
    for a in range(agents):
        alone[a].close(View(w_s, a), boards[a])
    bt.close(w_b)
    assert np.array_equal(w_s.acts, w_b.acts)
    learners = [n.id for n in bt.tree.nodes() if n.id in ("eat", "w", "w2", "lc")]
    for key in learners:
        made = _same_tables(alone, bt, key)
        for a in range(agents):
            assert alone[a].find(key).rng.random() == bt.learner(key, a)["rng"].random(), (key, a)
        assert made > 0 or key == "w2", key  # (the node did learn)


@pytest.mark.parametrize("power", [0.5, 0.6, 0.85])
def test_the_visits_step_on_arrays_is_pythons_bit_for_bit(power):
    # numpy's vectorised power (AVX-512 builds) differs from C's pow in the last bit for some
    # counts: a batch's step sizes must be the scalar node's, 1/n**power as Python computes it
    data = _tree("actions", "plain")
    data["nodes"]["w"]["properties"].update(alphaSchedule="visits", alphaPower=power)
    bt = b3py.batch.load(data, {"IsHungry": IsHungry}, agents=2, learning="vectorised")
    lr = next(lr for lr in bt.learners.values() if lr.node.id == "w")
    for counts in (np.arange(1, 3000), np.array([5, 70_000, 2, 69_999]), np.arange(1, 3000)):
        got = lr._visits_steps(counts).tolist()
        assert got == [b3py.learning.nodes.visits_step(int(c), power) for c in counts.tolist()]


def test_what_learning_on_arrays_cannot_read_is_refused_with_the_reason():
    data = _tree("actions", "plain")
    data["nodes"]["eat"]["properties"]["state"] = "blackboard.s"
    data["nodes"]["w"]["properties"]["intraOption"] = True
    data["nodes"]["w"]["properties"]["allowed"] = "blackboard.mask"
    with pytest.raises(b3py.TreeError) as e:
        b3py.batch.load(data, {"IsHungry": IsHungry}, agents=2, learning="vectorised")
    msg = str(e.value)
    assert "/nodes/eat" in msg and "its state blackboard.s (only target sources" in msg
    assert "/nodes/w" in msg and "intra-option learning" in msg
    assert "its allowed blackboard.mask (only target sources" in msg
    assert "learning='per-agent' runs it" in msg


def test_an_action_mask_on_arrays_is_read_in_each_form_and_a_wrong_one_is_an_error():
    """``allowed`` on arrays: a method's mapping of names to flags, an attribute's mapping of
    every agent's flags, or a 2-D array (method or attribute), give the same decisions; an
    array of the wrong shape is an error naming the node and the forms it may take."""
    class Forms(Rooms):
        @property
        def mask_map(self):  # every agent's flags
            return self.allowed(np.arange(self.n))

        @property
        def mask_rows(self):
            m = self.allowed(np.arange(self.n))
            return np.stack([m["x"], m["y"], m["z"]], axis=1)

        def bad(self, agents):
            return np.ones((len(agents), 2), bool)
    runs = []
    for src in ("allowed", "mask_map", "mask_rows"):
        data = _tree("actions", "plain")
        data["nodes"]["w"]["properties"]["allowed"] = f"target.{src}"
        bt = b3py.batch.load(data, {"IsHungry": IsHungry}, agents=16, seed=4,
                             learning="vectorised")
        w, trail = Forms(16), []
        for _ in range(30):
            w.step()
            trail.append(bt.tick(w).tolist())
        runs.append((trail, w.acts.tolist(), bt.learner("w", 3)["q"]))
    assert runs[0] == runs[1] == runs[2]
    assert any(F in t for t in runs[0][0])  # (no action allowed: FAILURE, somewhere)
    data = _tree("actions", "plain")
    data["nodes"]["w"]["properties"]["allowed"] = "target.bad"
    bt = b3py.batch.load(data, {"IsHungry": IsHungry}, agents=4, learning="vectorised")
    w = Forms(4)
    w.step()
    with pytest.raises(b3py.TreeError, match=r"allowed \(target.bad\) gave bool of shape "
                       r"\(\d, 2\): on arrays expected a mapping"):
        for _ in range(5):
            w.step()
            bt.tick(w)


def test_a_float_state_on_arrays_is_an_error_naming_the_source():
    class Worlds(Rooms):
        @property
        def hot(self):
            return np.full(self.n, 0.5)
    data = _tree("actions", "plain")
    data["nodes"]["w"]["properties"]["state"] = "target.hot"
    bt = b3py.batch.load(data, {"IsHungry": IsHungry}, agents=3, learning="vectorised")
    w = Worlds(3)
    w.step()
    with pytest.raises(b3py.TreeError, match=r"target.hot gave float64 values"):
        bt.tick(w)


# ---- b3py trials --batch -------------------------------------------------------------------------
_OVERRIDES = {"fire-1": {"Use extinguisher": {"alphaSchedule": "visits", "epsilon": 0.4,
                                              "epsilonSchedule": "linear",
                                              "epsilonDecay": 0.002, "q0": 1.0}},
              "fire-2": {"Choose a behaviour": {"epsilon": 0.6, "epsilonSchedule":
                                                "exponential", "epsilonDecay": 0.99},
                         "Use extinguisher": {"epsilon": 0.2, "gamma": 0.5}}}


@pytest.mark.parametrize("tuned", [False, True])
@pytest.mark.parametrize("scenario", ["fire-1", "fire-2"])
def test_batched_trials_give_the_trial_loops_results_trial_for_trial(scenario, tuned):
    """Every trial's accuracy, counts, curves, policy checks, Q-tables (as saved) and the
    random baseline: equal, whole, to the trial loop's."""
    tree = str(ROOT / "trees" / f"fire-scenario-{scenario[-1]}.json")
    base = trials.Settings(tree=tree, scenario=scenario, trials=25, iterations=150, seed=4,
                           baseline="random", overrides=_OVERRIDES[scenario] if tuned else {})
    loop = trials.run(base)
    base.batch = True
    batch = trials.run(base)
    assert len(batch["results"]) == 50
    for a, b in zip(loop["results"], batch["results"]):
        assert _clean(a) == _clean(b), (a["arm"], a["trial"])


def test_trials_batch_writes_the_report_the_trial_loop_writes(tmp_path):
    run = CliRunner().invoke
    args = ["trials", "--scenario", "fire-2", "--trials", "12", "--iterations", "100",
            "--baseline", "random", "--no-plot", "-q"]
    one = run(cli, [*args, "--out", str(tmp_path / "loop")])
    two = run(cli, [*args, "--out", str(tmp_path / "batch"), "--batch"])
    assert one.exit_code == 0 and two.exit_code == 0, one.output + two.output
    reports = []
    for d in ("loop", "batch"):
        rep = json.loads((tmp_path / d / "report.json").read_text())
        rep.pop("measured")
        reports.append(rep)
    assert reports[1]["settings"].pop("batch") is True
    assert reports[0]["settings"].pop("batch") is False
    assert reports[0] == reports[1]
    for f in sorted((tmp_path / "loop" / "qtables").iterdir()):
        assert f.read_bytes() == (tmp_path / "batch" / "qtables" / f.name).read_bytes()
    assert (tmp_path / "loop" / "curves.csv").read_bytes() == \
        (tmp_path / "batch" / "curves.csv").read_bytes()


def test_trials_batch_is_refused_where_it_cannot_run(tmp_path):
    run = CliRunner().invoke
    got = run(cli, ["trials", "--scenario", "fire-1", "--batch", "-j", "2"])
    assert got.exit_code == 2 and "not with --jobs N or --cluster" in got.output
    got = run(cli, ["trials", "--scenario", "gym:FrozenLake-v1", "--batch"])
    assert got.exit_code == 2 and "has no vectorised world" in got.output
    mod = tmp_path / "myscn.py"
    mod.write_text("from b3py.runs.scenarios.fire import FireScenario\n"
                   "from b3py.runs.scenarios.base import Scenario\n"
                   "class Mine(FireScenario):\n"
                   "    make_batch_world = Scenario.make_batch_world\n"
                   "    def __init__(self):\n"
                   "        super().__init__(1)\n")
    import sys
    sys.path.insert(0, str(tmp_path))
    try:
        got = run(cli, ["trials", "trees/fire-scenario-1.json", "--scenario", "myscn:Mine",
                         "--batch", "--out", str(tmp_path / "o")])
    finally:
        sys.path.remove(str(tmp_path))
    assert got.exit_code != 0 and "has no vectorised world" in got.output, got.output


@pytest.mark.parametrize("kinds", ["b", "i", "bb", "bbb", "bi", "ib", "bbbbbbb", "ii"])
def test_states_on_arrays_are_the_keys_the_scalar_node_makes(kinds):
    """A state of any mix of boolean and integer sources gets the Q-table key the scalar node
    makes of the same values (``state_key``), numbered in the order the states appear."""
    from b3py.batch.learning import Codes
    from b3py.learning.nodes import state_key
    pick = np.random.default_rng(len(kinds))
    codes = Codes("node", [f"s{j}" for j in range(len(kinds))])
    seen: list = []
    for _ in range(5):
        vals = [pick.random(40) < 0.5 if k == "b" else pick.integers(-40, 40, 40)
                for k in kinds]
        got = codes.states(vals, 40)
        for a in range(40):
            key = state_key([bool(v[a]) if k == "b" else int(v[a]) for k, v in zip(kinds, vals)])
            if key not in seen:
                seen.append(key)
            assert codes.keys[got[a]] == key
    assert codes.keys == seen


def test_learning_on_arrays_starts_from_the_trees_loaded_tables():
    """Every agent starts from the tree's own Q-table (one learned before, with its visit
    counts and decisions), as each tree of one agent does."""
    names = {"IsHungry": IsHungry, "IsAlarm": IsAlarm}
    teacher = b3py.load(_tree("composite", "plain"), names, seed=5)
    w = Rooms(1)
    bb = b3py.Blackboard()
    for _ in range(60):
        w.step()
        teacher.tick(View(w, 0), bb)
    learned = {k: (dict(teacher.find(k).q), dict(teacher.find(k).n), teacher.find(k).decisions)
               for k in ("eat", "w", "lc")}
    assert all(v[0] for v in learned.values())

    def fresh(seed):
        t = b3py.load(_tree("composite", "plain"), names, seed=seed)
        for k, (q, n, d) in learned.items():
            node = t.find(k)
            node.q = {s: list(r) for s, r in q.items()}
            node.n = {s: list(r) for s, r in n.items()}
            node.decisions = d
        return t
    agents = 6
    alone = [fresh(np.random.SeedSequence(3, spawn_key=(a,))) for a in range(agents)]
    bt = b3py.batch.BatchTree(fresh(None), agents, seed=3, learning="vectorised")
    _side_by_side(alone, bt, Rooms, 40)
    for k in learned:
        _same_tables(alone, bt, k)


def test_trials_batch_names_each_leaf_that_has_no_batched_tick(tmp_path):
    """A leaf without ``tick_batch`` would get every trial's world at once: refused, named with
    its place in the file, before the first trial."""
    data = json.loads((ROOT / "trees" / "fire-scenario-1.json").read_text())
    for n in data["nodes"].values():
        if n["name"] == "HasFire":
            n["name"] = "Scalar"
    (tmp_path / "t.json").write_text(json.dumps(data))
    (tmp_path / "scalar_leaf.py").write_text(
        "import b3py\n"
        "class Scalar(b3py.Condition):\n"
        "    def tick(self, tick):\n"
        "        return b3py.SUCCESS if tick.target.has_fire else b3py.FAILURE\n")
    import sys
    sys.path.insert(0, str(tmp_path))
    try:
        got = CliRunner().invoke(cli, ["trials", str(tmp_path / "t.json"), "--scenario", "fire-1",
                                       "--nodes", "scalar_leaf:Scalar", "--batch", "--out",
                                       str(tmp_path / "o")])
    finally:
        sys.path.remove(str(tmp_path))
    assert got.exit_code != 0, got.output
    assert "Scalar 'Has fire?' has no tick_batch" in got.output and "/nodes/" in got.output
    assert not (tmp_path / "o" / "report.json").exists()


class Corridors:
    """N agents in corridors: a walk runs for many ticks (its length the agent's own), a try
    succeeds or fails as a bool; a reward every tick."""

    def __init__(self, n):
        self.n, self.t = n, 0
        self.s = np.zeros(n, np.int64)
        self.r = np.zeros(n)
        self.walked = np.zeros(n, np.int64)

    def step(self):
        self.t += 1
        self.s = (np.arange(self.n) * 3 + self.t // 7) % 4

    def walk(self, agents):
        self.walked[agents] += 1
        self.r[agents] = 0.5
        done = self.walked[agents] >= 12 + agents % 9  # 12 to 20 ticks
        self.walked[agents[done]] = 0
        return np.where(done, S, R).astype(np.int8)

    def attempt(self, agents, names):
        self.r[agents] = np.where(names == "b", 1.0, -0.25)
        return _noise(agents, self.t, 3) < np.where(names == "b", 0.3, 0.7)  # a bool per agent


class Walk(b3py.Action):
    def tick(self, tick):
        return tick.target.walk()

    def tick_batch(self, tick):
        return tick.target.walk(tick.agents)


def test_long_choices_and_bool_actions_on_arrays_are_one_tree_per_agents():
    """A composite's choice that runs 12-20 ticks (its return discounted over all of them) and
    an action whose ``perform`` returns a bool: as one tree per agent."""
    data = {"title": "c", "root": "lc", "nodes": {
        "lc": {"id": "lc", "name": "LearningComposite", "children": ["walk", "try"],
               "properties": {"state": "target.s", "reward": "target.r", "gamma": 0.95,
                              "epsilon": 0.3}},
        "walk": {"id": "walk", "name": "Walk"},
        "try": {"id": "try", "name": "LearningAction",
                "properties": {"actions": "a,b", "perform": "target.attempt",
                               "state": "target.s", "reward": "target.r", "epsilon": 0.2}}}}
    agents = 7
    alone = [b3py.load(data, {"Walk": Walk}, seed=np.random.SeedSequence(2, spawn_key=(a,)))
             for a in range(agents)]
    bt = b3py.batch.load(data, {"Walk": Walk}, agents=agents, seed=2, learning="vectorised")
    longest = [0]

    def each(t):
        longest[0] = max(longest[0], int(bt.learners[bt.tree.find("lc")._idx].k.max()))
    _side_by_side(alone, bt, Corridors, 300, each)
    assert longest[0] >= 12  # (long choices were made)
    for k in ("lc", "try"):
        _same_tables(alone, bt, k)


def test_a_class_with_its_own_decision_rule_is_not_run_on_arrays():
    """A subclass that overrides ``decide`` (a rule the arrays would run in its place) is
    refused by a vectorised batch, with the reason (``learning="per-agent"`` runs it)."""
    class Greedy(b3py.LearningAction):
        def decide(self, tick, s, allowed=None):
            return 0
    data = _tree("actions", "plain")
    data["nodes"]["w"]["name"] = "Greedy"
    names = {"IsHungry": IsHungry, "Greedy": Greedy}
    with pytest.raises(b3py.TreeError, match="its class Greedy overrides the learning hooks"):
        b3py.batch.load(data, names, agents=2, learning="vectorised")
    b3py.batch.load(data, names, agents=2, learning="per-agent")
