"""Learning nodes whose table the agents of a batch share (``learning="shared"``): the batch is
one tree ticked for each agent in turn, in index order, exactly."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from test_batch_trials import IsAlarm, IsHungry, Rooms, View, _tree

import b3py
import b3py.batch
from b3py.classic.display import render
from b3py.learning import learning_nodes

NAMES = {"IsHungry": IsHungry, "IsAlarm": IsAlarm}


def _trained(shape: str, settings: str, mode: str) -> b3py.BehaviorTree:
    """The tree, trained by one tree on 5 agents for 60 ticks (``mode`` "fresh": untrained,
    so every state ties until it has a row), then frozen ("frozen", "fresh") or set to the
    random baseline ("random")."""
    tree = b3py.load(_tree(shape, settings), NAMES, seed=5)
    if mode != "fresh":
        w, boards = Rooms(5), [b3py.Blackboard() for _ in range(5)]
        for _ in range(60):
            w.step()
            for a in range(5):
                tree.tick(View(w, a), boards[a])
        for a in range(5):
            tree.close(View(w, a), boards[a])
    for n in learning_nodes(tree):
        n.frozen = mode != "random"
        n.random_policy = mode == "random"
    return tree


@pytest.mark.parametrize("mode", ["frozen", "fresh", "random"])
@pytest.mark.parametrize("settings", ["plain", "schedules", "masked"])
@pytest.mark.parametrize("shape", ["actions", "composite", "mem"])
def test_a_shared_batch_is_one_tree_ticked_for_each_agent_in_turn(shape, settings, mode):
    """Statuses tick by tick, the actions taken, and after the close each node's table (rows
    in the order made: a state's row comes from its first agent), counts, decisions and
    generator state equal one tree's ticked for agents 0, 1, ... in turn each tick."""
    trained = _trained(shape, settings, mode)
    one = copy.deepcopy(trained)
    agents = 37
    bt = b3py.batch.BatchTree(copy.deepcopy(trained), agents, learning="shared")
    w_s, w_b = Rooms(agents), Rooms(agents)
    boards = [b3py.Blackboard() for _ in range(agents)]
    for t in range(50):
        w_s.step()
        w_b.step()
        want = [int(one.tick(View(w_s, a), boards[a])) for a in range(agents)]
        assert bt.tick(w_b).tolist() == want, f"tick {t + 1}\n{render(bt.tree)}"
    for a in range(agents):
        one.close(View(w_s, a), boards[a])
    bt.close(w_b)
    assert np.array_equal(w_s.acts, w_b.acts)
    made = 0
    for mine, theirs in zip(learning_nodes(one), learning_nodes(bt.tree)):
        assert list(mine.q.items()) == list(theirs.q.items()), mine.id
        assert (mine.n, mine.decisions) == (theirs.n, theirs.decisions), mine.id
        assert mine.rng.bit_generator.state == theirs.rng.bit_generator.state, mine.id
        got = bt.learner(theirs.id, agents - 1)
        assert got["q"] is theirs.q and got["decisions"] == theirs.decisions
        made += mine.decisions
    assert made > 0
    if mode == "fresh":  # (ties broken by draws: rows were made during the run)
        assert len(learning_nodes(bt.tree)[0].q) > len(learning_nodes(trained)[0].q)


def test_a_node_that_learns_is_refused_in_a_shared_batch_with_the_reason():
    tree = b3py.load(_tree("actions", "plain"), NAMES, seed=1)
    with pytest.raises(b3py.TreeError) as e:
        b3py.batch.BatchTree(tree, 4, learning="shared")
    msg = str(e.value)
    assert "/nodes/eat" in msg and "/nodes/w" in msg and "frozen is false" in msg
    assert "learning='vectorised'" in msg
    # unfrozen after the batch was made: an error at its next decision, naming the node
    for n in learning_nodes(tree):
        n.frozen = True
    bt = b3py.batch.BatchTree(tree, 4, learning="shared")
    w = Rooms(4)
    w.step()
    bt.tick(w)
    tree.find("w").frozen = False
    w.step()
    with pytest.raises(b3py.TreeError, match=r"LearningAction.*frozen is false"):
        bt.tick(w)


def test_a_shared_batch_takes_one_seed_and_refuses_node_listeners():
    tree = b3py.load(_tree("actions", "plain"), NAMES)
    for n in learning_nodes(tree):
        n.frozen = True
    with pytest.raises(b3py.TreeError, match="takes one seed"):
        b3py.batch.BatchTree(tree, 3, learning="shared", seed=[1, 2, 3])
    a = b3py.batch.BatchTree(copy.deepcopy(tree), 3, learning="shared", seed=9)
    b = b3py.load(_tree("actions", "plain"), NAMES, seed=9)
    assert a.tree.find("w").rng.bit_generator.state == b.find("w").rng.bit_generator.state
    tree.find("w").listeners.append(lambda node, info: None)
    for learning in ("shared", "vectorised"):  # (they are not called on arrays)
        with pytest.raises(b3py.TreeError, match=r"/nodes/w.*listeners \(node.listeners\)"):
            b3py.batch.BatchTree(tree, 3, learning=learning)


class Jumps:
    """Two agents whose states appear first in a bootstrap's read (7, after an action), then
    in decisions in another order than they were first seen (9 for agent 0, 7 for agent 1)."""

    def __init__(self, n):
        self.s, self.r, self.t = np.zeros(n, np.int64), np.zeros(n), 0

    def step(self):
        self.t += 1
        self.s = np.array([5, 5]) if self.t == 1 else np.array([9, 7]) + self.t - 2

    def act(self, agents, names):
        self.s[agents] = 7
        return np.full(len(agents), int(b3py.SUCCESS), np.int8)


def test_a_shared_tables_rows_are_made_in_the_order_of_the_agents_decisions():
    data = {"title": "t", "root": "la", "nodes": {"la": {
        "id": "la", "name": "LearningAction", "properties": {
            "actions": "a,b", "state": "target.s", "reward": "target.r",
            "perform": "target.act", "episodic": False, "frozen": True}}}}
    one = b3py.load(data, seed=3)
    bt = b3py.batch.BatchTree(b3py.load(data, seed=3), 2, learning="shared")
    w_s, w_b = Jumps(2), Jumps(2)
    boards = [b3py.Blackboard(), b3py.Blackboard()]
    for _ in range(3):
        w_s.step()
        w_b.step()
        want = [int(one.tick(View(w_s, a), boards[a])) for a in range(2)]
        assert bt.tick(w_b).tolist() == want
    keys = [k[0] for k in one.find("la").q]
    assert keys == [5, 9, 7, 10, 8]  # (7 was met first, after tick 1's actions)
    assert list(bt.tree.find("la").q) == list(one.find("la").q)
    assert bt.tree.find("la").rng.bit_generator.state == one.find("la").rng.bit_generator.state
