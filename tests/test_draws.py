"""A learning node's read-ahead draws are its generator's own draws, value for value."""

from __future__ import annotations

import numpy as np
import pytest

import b3py
from b3py.learning.draws import BLOCK_FIRST, Draws


def _script(seed: int, n: int) -> list[tuple]:
    """A mixed sequence of calls: random(), integers(k) for small and large bounds (large ones
    are rejected often: 2^31 + 1 rejects almost half of its 32-bit draws), bound 1."""
    pick = np.random.default_rng(seed)
    bounds = [1, 2, 3, 4, 6, 7, 500, 2 ** 31 + 1, 2 ** 32 - 1]
    out = []
    for _ in range(n):
        if pick.random() < 0.4:
            out.append(("random",))
        else:
            out.append(("integers", bounds[int(pick.integers(len(bounds)))]))
    return out


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_draws_give_the_generators_values_across_blocks(seed):
    calls = _script(seed, 5000)  # (several blocks, of growing size)
    want = np.random.default_rng(seed)
    got = Draws(np.random.default_rng(seed))
    for i, c in enumerate(calls):
        if c[0] == "random":
            w, g = want.random(), got.random()
        else:
            w, g = int(want.integers(c[1])), got.integers(c[1])
        assert type(g) is type(w) and g == w, (i, c, w, g)
    # given back: the generator's state is exactly the one the direct calls left
    assert got.generator().bit_generator.state == want.bit_generator.state


def test_the_generator_given_back_goes_on_where_the_draws_left_it():
    want = np.random.default_rng(3)
    d = Draws(np.random.default_rng(3))
    for k in range(1, 200):
        # an odd number of 32-bit draws leaves a high half waiting, in the generator's state
        for _ in range(k % 5):
            assert d.integers(5) == int(want.integers(5))
        if k % 3 == 0:
            g = d.generator()  # drawn from directly, in between
            assert g.bit_generator.state == want.bit_generator.state
            assert g.integers(9) == want.integers(9)
            assert g.random() == want.random()
        assert d.random() == want.random()
    assert d.generator().bit_generator.state == want.bit_generator.state


def test_a_generator_that_holds_a_high_half_is_read_from_it():
    want = np.random.default_rng(11)
    g = np.random.default_rng(11)
    assert g.integers(3) == want.integers(3)  # (a 32-bit draw: the high half is kept)
    assert g.bit_generator.state["has_uint32"] == 1
    d = Draws(g)
    for _ in range(3 * BLOCK_FIRST):
        assert d.integers(7) == int(want.integers(7))
        assert d.random() == want.random()


def test_another_bit_generator_is_called_directly():
    want = np.random.Generator(np.random.MT19937(5))
    d = Draws(np.random.Generator(np.random.MT19937(5)))
    for _ in range(100):
        assert d.random() == want.random()
        assert d.integers(6) == int(want.integers(6))


def _walk_tree() -> b3py.BehaviorTree:
    node = b3py.LearningAction(actions="a,b,c", perform="blackboard.act", state="blackboard.s",
                               reward="blackboard.r", epsilon=0.5, episodic=False)
    return b3py.BehaviorTree(root=node)


@pytest.mark.parametrize("mask", [False, True])
def test_a_node_decides_as_with_every_draw_made_on_its_generator(mask):
    """A node reading ahead against the same node calling its generator for every draw:
    the same decisions, Q-values and visit counts, and ``node.rng`` ends in the same state
    (read in between too: that changes nothing of what comes next)."""
    runs = []
    for read_ahead in (True, False):
        tree, bb = _walk_tree(), b3py.Blackboard()
        node = tree.root
        if mask:
            node.allowed = "blackboard.ok"
            node.check(False)
        node._draws = Draws(np.random.default_rng(21), read_ahead=read_ahead)
        seen = []
        node.listeners.append(lambda n, info, seen=seen: seen.append((info["choice"], info["explored"])))
        states = []
        for t in range(400):
            bb.set("s", t % 4)
            bb.set("r", float(t % 3))
            if mask:
                bb.set("ok", ["a", "b", "c"][: 1 + t % 3])
            tree.tick(None, bb)
            if t % 37 == 0:
                states.append(node.rng.bit_generator.state)
        runs.append((seen, node.q, node.n, states, node.rng.bit_generator.state))
    assert runs[0] == runs[1]
    if mask:  # (the mask held: one action allowed every third tick)
        assert {c for c, _ in runs[0][0][::3]} == {"a"}
    assert sum(e for _, e in runs[0][0]) > 50  # (it explored: integers() ran too)
