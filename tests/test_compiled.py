"""The compiled tick path (b3py/compiled.py) against the generic drivers it replaces: on random
trees over every core node (Parallel too), with leaves that define hooks and leaves that do not,
both modes, the per-agent state after every tick must be identical: statuses, the open flags of
every node, the open-node stack, node memory, and the order of every user hook call. So must the
tick's shortcut for closing abandoned nodes in trees whose open nodes are always one path."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from helpers import Script, draw, random_tree

import b3py

CALLS: list = []


class Hooked(Script):
    """A scripted leaf that logs every hook call (so it is never inlined)."""

    def enter(self, tick):
        CALLS.append(("enter", self.id))

    def open(self, tick):
        CALLS.append(("open", self.id))

    def close(self, tick):
        CALLS.append(("close", self.id))

    def exit(self, tick):
        CALLS.append(("exit", self.id))

    def tick(self, tick):
        CALLS.append(("tick", self.id))
        return super().tick(tick)


class Quiet(Script):
    """A scripted leaf with no hooks: the compiled path runs its driver inline."""

    def tick(self, tick):
        CALLS.append(("tick", self.id))
        return super().tick(tick)


def variant(tree: dict, rng: np.random.Generator) -> dict:
    """Scripted leaves become Hooked or Quiet at random; some Sequences become Parallels."""
    t = copy.deepcopy(tree)
    for n in t["nodes"].values():
        if n["name"] == "Script":
            n["name"] = "Hooked" if rng.random() < 0.4 else "Quiet"
        elif n["name"] == "Sequence" and rng.random() < 0.15:
            n["name"] = "Parallel"
            n["properties"] = {"minSuccess": int(rng.integers(-1, 3)), "minFailure": 1}
    return t


def state(tree: b3py.BehaviorTree, bb: b3py.Blackboard) -> tuple:
    mem = tree.memory(bb)
    return (bytes(mem.flags), [n.id for n in mem.open_nodes],
            {k: dict(v) for k, v in mem.nodes.items()})


def _trail(tree: b3py.BehaviorTree, bb: b3py.Blackboard, ticks: int) -> list:
    """Each tick's status, the agent's state after it and the hook calls it made."""
    CALLS.clear()
    trail = []
    for _ in range(ticks):
        s = tree.tick(None, bb)
        trail.append((b3py.status.status_name(s), state(tree, bb), list(CALLS)))
        CALLS.clear()
    return trail


def _runs(spec: dict, compat: str | None, paths: tuple, ticks: int) -> tuple[list, list]:
    """Each path's trail over ``ticks`` ticks and the close; a path is (compiled, the one-path
    shortcut of the tick's closing of abandoned nodes)."""
    runs, trees = [], []
    for compiled, shortcut in paths:
        tree = b3py.load(spec, {"Hooked": Hooked, "Quiet": Quiet}, compat=compat, warn=False,
                         clock=lambda: 0)  # Wait/MaxTime: a fixed clock
        if not shortcut:
            tree._one_path = False
        tree.compiled = compiled
        tree._wire()
        bb = b3py.Blackboard()
        trail = _trail(tree, bb, ticks)
        tree.close(None, bb)
        trail.append(("closed", state(tree, bb), list(CALLS)))
        runs.append(trail)
        trees.append(tree)
    return runs, trees


@pytest.mark.parametrize("compat", [None, "behavior3js"])
def test_compiled_path_keeps_every_bit_of_state(compat):
    rng = np.random.default_rng(1234)
    checked = one_path = 0
    for case in range(400):
        spec = variant(random_tree(rng, max_depth=int(rng.integers(2, 6))), rng)
        # the generic drivers, the compiled path, and the compiled path with the tick's closing
        # of abandoned nodes done the general way (the one-path shortcut off)
        runs, trees = _runs(spec, compat, ((False, True), (True, True), (True, False)), 6)
        one_path += sum(t._one_path for t in trees[:2])
        assert runs[0] == runs[1] == runs[2], f"case {case}, compat={compat}:\n{draw(trees[0].root)}"
        checked += 1
    assert checked == 400
    assert one_path > 400  # (most trees have no Parallel: their ticks take the shortcut)


def test_a_child_run_inline_gets_its_driver_when_asked():
    # a compiled parent runs built-in leaves without their drivers: none is made at load, one
    # is made (and kept) the first time something reads it, and it runs the leaf
    leaf = b3py.Failer()
    tree = b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder(), leaf]))
    assert "_execute" not in vars(leaf) and "_execs" not in vars(tree.root)
    ex = leaf._execute
    assert callable(ex) and vars(leaf)["_execute"] is ex and leaf._execute is ex
    assert tree.root._execs == (tree.root.children[0]._execute, ex)
    from b3py.blackboard import Blackboard
    from b3py.tick import Tick
    bb = Blackboard()
    assert ex(Tick(tree, bb, None, tree.memory(bb))) == b3py.FAILURE
    assert b3py.Failer()._execute is None  # (no tree: no driver)


def test_the_paths_are_really_different():
    tree = b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder(), b3py.Priority([b3py.Failer()])]))
    assert "compiled" in tree.root._execute.__code__.co_filename
    tree.compiled = False
    tree._wire()
    assert "compiled" not in tree.root._execute.__code__.co_filename
    traced = b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder()]))
    traced.trace(b3py.Tracer())  # a traced tree runs the generic, traced drivers
    assert "compiled" not in traced.root._execute.__code__.co_filename


def _statuses(letters: str) -> list[int]:
    return [int({"S": b3py.SUCCESS, "F": b3py.FAILURE, "R": b3py.RUNNING}[c]) for c in letters]


@pytest.mark.parametrize("cls", ["Sequence", "Priority", "MemSequence", "MemPriority"])
def test_a_composite_wider_than_the_compile_limit_runs_its_loop_exactly(cls):
    """A composite of more than COMPILE_CHILDREN children is not unrolled (compiling such a
    function cost most of a big file's load): it runs its class's loop, with the same state
    after every tick as the generic drivers give; its narrow children are still compiled."""
    from b3py.core.compiled import COMPILE_CHILDREN
    rng = np.random.default_rng(7)
    reg = {"Hooked": Hooked, "Quiet": Quiet}
    n = COMPILE_CHILDREN + 3
    for case in range(3):
        kids = {}
        for i in range(n):  # mostly leaves that move on, some small compiled composites
            r = rng.random()
            if r < 0.05:
                kids[f"k{i}"] = {"id": f"k{i}", "name": "Sequence",
                                 "children": [f"k{i}a", f"k{i}b"]}
                kids[f"k{i}a"] = {"id": f"k{i}a", "name": "Succeeder"}
                kids[f"k{i}b"] = {"id": f"k{i}b", "name": "Quiet",
                                  "properties": {"script": _statuses("SF")}}
            elif r < 0.1:
                kids[f"k{i}"] = {"id": f"k{i}", "name": "Hooked",
                                 "properties": {"script": _statuses("RSFR")}}
            else:
                kids[f"k{i}"] = {"id": f"k{i}", "name": "Quiet",
                                 "properties": {"script": _statuses(
                                     "SSSSR" if cls.endswith("Sequence") else "FFFFR")}}
        nodes = {"w": {"id": "w", "name": cls, "children": [f"k{i}" for i in range(n)]},
                 **kids}
        spec = {"root": "w", "nodes": nodes}
        runs = []
        for compiled in (False, True):
            tree = b3py.load(spec, reg, warn=False)
            tree.compiled = compiled
            tree._wire()
            if compiled:  # the wide one: a generic driver; a narrow child: compiled
                assert "compiled" not in tree.root._execute.__code__.co_filename
                small = [c for c in tree.root.children if c.name == "Sequence"]
                assert not small or "compiled" in small[0]._execute.__code__.co_filename
            runs.append(_trail(tree, b3py.Blackboard(), 8))
        assert runs[0] == runs[1], f"{cls} case {case}"


def _deep_chain(rng: np.random.Generator, depth: int) -> dict:
    """A chain ``depth`` levels deep of compiled composites (each a scripted leaf, built-in
    leaves at random and the next level, in random order), all inlined into one function."""
    nodes: dict[str, dict] = {}
    below = None
    for d in range(depth):
        kids = []
        for j in range(int(rng.integers(1, 3))):
            nid = f"l{d}_{j}"
            if rng.random() < 0.7:
                nodes[nid] = {"id": nid, "name": "Script", "properties": {"script": [
                    int(x) for x in rng.choice([1, 2, 3], size=int(rng.integers(1, 5)))]}}
            else:
                nodes[nid] = {"id": nid, "name": str(rng.choice(["Succeeder", "Failer",
                                                                   "Runner"]))}
            kids.append(nid)
        if below is not None:
            kids.insert(int(rng.integers(0, len(kids) + 1)), below)
        nid = f"c{d}"
        nodes[nid] = {"id": nid, "name": str(rng.choice(["Sequence", "Priority", "MemSequence",
                                                          "MemPriority"])), "children": kids}
        below = nid
    return {"title": "deep", "root": below, "nodes": nodes}


@pytest.mark.parametrize("compat", [None, "behavior3js"])
def test_deep_chains_inlined_into_one_function_keep_every_bit_of_state(compat):
    # INLINE_DEPTH levels inline: the generated function nests a loop per level
    from b3py.core.compiled import INLINE_DEPTH
    rng = np.random.default_rng(77)
    for case in range(60):
        spec = variant(_deep_chain(rng, int(rng.integers(INLINE_DEPTH - 2, INLINE_DEPTH + 4))),
                       rng)
        runs, trees = _runs(spec, compat, ((False, True), (True, True)), 8)
        assert runs[0] == runs[1], f"case {case}, compat={compat}:\n{draw(trees[0].root)}"
