"""The CPython limit: hand-written plain-Python functions that tick bench.py's trees with the
same control flow and the same per-node bookkeeping as b3py (push on the open-node stack, set
the open flag, tick, pop and clear unless RUNNING; a MemSequence's resume index in its flag),
and nothing else: no generic drivers, no hook dispatch. A limit replaces the root's driver, so
the tick around it (the Tick object, closing abandoned nodes) is b3py's own.

``verify(name)`` runs the limit and b3py side by side and checks, tick by tick, that statuses,
open flags, the open-node stack and node memory are identical; bench.py runs it before timing.

Built-in leaves are kept in the limit (each one pushed, flagged, ticked and popped): b3py's
compiled path folds them to their status, so on those trees b3py is ahead of this limit.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import b3py

SUCCESS, FAILURE, RUNNING = 1, 2, 3


def seq_of_seqs(tree: b3py.BehaviorTree) -> Callable[[Any], Any]:
    """Sequence or Priority over Sequences of leaves."""
    root = tree.root
    go_outer = SUCCESS if type(root) is b3py.Sequence else FAILURE
    ri = root._idx
    groups = [(c, c._idx, [(leaf, leaf._idx, leaf.tick) for leaf in c.children])
              for c in root.children]
    done = b3py.SUCCESS if go_outer == SUCCESS else b3py.FAILURE

    def execute(t: Any) -> Any:
        stack = t._stack
        push = stack.append
        flags = t._flags
        push(root)
        flags[ri] = 1
        s = done
        for c, ci, leaves in groups:
            push(c)
            flags[ci] = 1
            si = b3py.SUCCESS
            for leaf, li, tick in leaves:
                push(leaf)
                flags[li] = 1
                si = tick(t)
                if si != RUNNING:
                    stack.pop()
                    flags[li] = 0
                if si != SUCCESS:
                    break
            if si != RUNNING:
                stack.pop()
                flags[ci] = 0
            if si != go_outer:
                s = si
                break
        if s != RUNNING:
            stack.pop()
            flags[ri] = 0
        return s

    return execute


def mem_chain(tree: b3py.BehaviorTree) -> Callable[[Any], Any]:
    """MemSequence([leaf, MemSequence([leaf, ... leaf])])."""
    levels = []
    node = tree.root
    while type(node) is b3py.MemSequence:
        leaf, nxt = node.children
        levels.append((node, node._idx, leaf, leaf._idx, leaf.tick))
        node = nxt
    last, last_i, last_tick = node, node._idx, node.tick

    def run(t: Any, k: int) -> Any:
        stack = t._stack
        flags = t._flags
        if k == len(levels):
            stack.append(last)
            flags[last_i] = 1
            s = last_tick(t)
            if s != RUNNING:
                stack.pop()
                flags[last_i] = 0
            return s
        node, ni, leaf, li, tick = levels[k]
        stack.append(node)
        i = flags[ni]  # 1 + the running child while open (b3py.composites._Mem)
        if not i:
            flags[ni] = i = 1
        s = b3py.SUCCESS
        if i <= 1:
            stack.append(leaf)
            flags[li] = 1
            s = tick(t)
            if s != RUNNING:
                stack.pop()
                flags[li] = 0
            if s == RUNNING and i != 1:
                flags[ni] = 1
        if s == SUCCESS:
            s = run(t, k + 1)
            if s == RUNNING and i != 2:
                flags[ni] = 2
        if s != RUNNING:
            stack.pop()
            flags[ni] = 0
        return s

    return lambda t: run(t, 0)


LIMITS = {"sequence-1101": seq_of_seqs, "priority-1101": seq_of_seqs,
          "sequence-1101-own-leaves": seq_of_seqs, "priority-1101-own-leaves": seq_of_seqs,
          "memsequence-chain-10": mem_chain, "memsequence-chain-500": mem_chain,
          "tree-10001": seq_of_seqs}


def limited(tree: b3py.BehaviorTree, name: str) -> b3py.BehaviorTree:
    """The tree with its root's driver replaced by the limit."""
    tree.root._execute = LIMITS[name](tree)
    return tree


def verify(name: str, make: Callable[[], Any], ticks: int = 40) -> None:
    """The limit keeps b3py's exact bookkeeping: compared tick by tick."""
    a = b3py.BehaviorTree(make())
    b = limited(b3py.BehaviorTree(make()), name)
    ba, bb = b3py.Blackboard(), b3py.Blackboard()
    for k in range(ticks):
        sa, sb = a.tick(None, ba), b.tick(None, bb)
        ma, mb = a.memory(ba), b.memory(bb)
        got = (int(sb), bytes(mb.flags), [n._idx for n in mb.open_nodes], mb.nodes)
        want = (int(sa), bytes(ma.flags), [n._idx for n in ma.open_nodes], ma.nodes)
        # node memory is keyed by node id: compare by position in the tree
        ida = {n.id: n._idx for n in a.nodes()}
        idb = {n.id: n._idx for n in b.nodes()}
        want = (*want[:3], {ida[i]: v for i, v in want[3].items()})
        got = (*got[:3], {idb[i]: v for i, v in got[3].items()})
        if got != want:
            raise AssertionError(f"{name}: the limit differs from b3py at tick {k + 1}")
