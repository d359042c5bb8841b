"""Static analysis of built trees: which statuses a subtree of built-ins can return.

Used to reject loops that can never end inside one tick (a Repeater with ``maxLoop < 0`` over a
subtree that only ever succeeds or fails). Custom nodes may return anything, so the analysis
only rejects what is certain.
"""

from __future__ import annotations

from collections.abc import Iterator
from itertools import product

from b3py.core.node import BaseNode, SubTree
from b3py.core.status import ERROR, FAILURE, RUNNING, SUCCESS

S, F, R, E = SUCCESS, FAILURE, RUNNING, ERROR
ANY = frozenset({S, F, R, E})


def statuses(node: BaseNode, compat: bool, memo: dict[int, frozenset] | None = None,
             subtrees: dict[str, frozenset] | None = None) -> frozenset:
    """An over-approximation of the statuses ``node`` can return. ``subtrees``: the statuses of
    trees that unexpanded subtree blocks (no child) stand for, by tree id."""
    from b3py.core import actions, composites, decorators

    memo = {} if memo is None else memo
    key = id(node)
    if key in memo:
        return memo[key]
    memo[key] = ANY  # a cycle (reported by the checker) reads as "anything" instead of recursing
    t = type(node)
    kids = [statuses(c, compat, memo, subtrees) for c in node.children]
    child = statuses(node.child, compat, memo, subtrees) if node.child is not None else None
    if child is None and t is SubTree and subtrees and node.tree_id in subtrees:  # type: ignore[attr-defined]
        child = subtrees[node.tree_id]  # type: ignore[attr-defined]
    out: frozenset
    if t is actions.Succeeder:
        out = frozenset({S})
    elif t is actions.Failer:
        out = frozenset({F})
    elif t is actions.Runner:
        out = frozenset({R})
    elif t is actions.Error:
        out = frozenset({E})
    elif t is actions.Wait:
        out = frozenset({S, R})
    elif t in (composites.Sequence, composites.MemSequence):
        out = _chain(kids, S)
    elif t in (composites.Priority, composites.MemPriority):
        out = _chain(kids, F)
    elif t is composites.Parallel:
        out = _parallel(node, kids)
    elif isinstance(node, (SubTree, decorators.Inverter, decorators.Limiter, decorators.MaxTime,
                           decorators.Repeater, decorators.RepeatUntilFailure,
                           decorators.RepeatUntilSuccess)) and t.builtin:
        if child is None:
            out = frozenset({E})
        elif t is SubTree:
            out = child
        elif t is decorators.Inverter:
            out = frozenset({ {S: F, F: S}.get(s, s) for s in child})
        elif t is decorators.Limiter:
            out = child | {F}
        elif t is decorators.MaxTime:
            out = child | ({F} if R in child else set())
        else:
            out = _repeat(t, node.maxLoop, child)  # type: ignore[attr-defined]
    else:
        out = ANY
    memo[key] = out
    return out


def _chain(kids: list[frozenset], go_on: int) -> frozenset:
    """Sequence (go_on=S) / Priority (go_on=F): first status that is not go_on, else go_on."""
    out: set = set()
    for k in kids:
        out |= k - {go_on}
        if go_on not in k:
            return frozenset(out)
    out.add(go_on)
    return frozenset(out)


def _parallel(node: BaseNode, kids: list[frozenset]) -> frozenset:
    n = len(kids)
    combos = 1
    for k in kids:
        combos *= max(1, len(k))
    if combos > 4096:
        return ANY if any(E in k for k in kids) else frozenset({S, F, R})
    need = n if node.minSuccess < 0 else node.minSuccess  # type: ignore[attr-defined]
    out = set()
    for combo in product(*kids):
        if any(s not in (S, F, R) for s in combo):
            out.add(E)
        elif sum(s == S for s in combo) >= need:
            out.add(S)
        elif sum(s == F for s in combo) >= node.minFailure:  # type: ignore[attr-defined]
            out.add(F)
        else:
            out.add(R)
    return frozenset(out)


def _repeat(t: type, max_loop: int, child: frozenset) -> frozenset:
    from b3py.core.decorators import Repeater, RepeatUntilFailure
    again = {S, F} if t is Repeater else ({S} if t is RepeatUntilFailure else {F})
    leave = child - again
    if max_loop < 0:
        return frozenset(leave)
    if t is Repeater:
        return child | ({S} if max_loop == 0 else set())
    return child


def loop_problems(root: BaseNode, compat: bool, subtrees: dict[str, frozenset] | None = None,
                  memo: dict[int, frozenset] | None = None
                  ) -> Iterator[tuple[BaseNode, str, str]]:
    """(node, property, message) for every forever-loop that can never end."""
    from b3py.core.decorators import Repeater, RepeatUntilFailure, RepeatUntilSuccess

    memo = {} if memo is None else memo
    stack = [root]
    seen: set[int] = set()  # a cyclic graph (the checker reports the cycle) is walked once
    while stack:
        n = stack.pop()
        if id(n) in seen:
            continue
        seen.add(id(n))
        stack.extend(n.children)
        if n.child is not None:
            stack.append(n.child)
        if type(n) in (Repeater, RepeatUntilFailure, RepeatUntilSuccess) and n.child is not None \
                and n.maxLoop < 0:  # type: ignore[attr-defined]
            if not statuses(n, compat, memo, subtrees):
                can = ", ".join(s.name for s in sorted(statuses(n.child, compat, memo, subtrees)))
                stop = {Repeater: "RUNNING or ERROR", RepeatUntilFailure: "anything but SUCCESS",
                        RepeatUntilSuccess: "anything but FAILURE"}[type(n)]
                yield (n, "maxLoop", f"{type(n).name} with maxLoop {n.maxLoop} (forever) would "  # type: ignore[attr-defined]
                       f"loop without end inside one tick: its child can only return {can}, and "
                       f"only {stop} ends the loop; give maxLoop a positive count")
