"""The compiled tick path: built-in Sequence and Priority nodes get one generated function each
that does their own driver bookkeeping, runs their loop unrolled, and runs built-in leaf
children inline.

What a node's generic driver does (``node._factory``) is kept exactly where it can be seen:
the composite is pushed on the open-node stack and flagged open, finishes with the same pop
(fix C: closing open descendants first; compat: quirk C, pop whatever is on top) and clears its
flag; a ``Runner`` child is pushed and flagged and stays open. A ``Succeeder``, ``Failer`` or
``Error`` child is pushed, flagged, ticked, popped and unflagged within its own execution, with
nothing in between and no hook to see it: its net effect is its status, so that is all the
compiled code keeps. Any other child (a decorator, a user's node, a node with hooks) is called
through its own driver, as before. Nothing is compiled while a Tracer is attached: the traced
driver records every hook call.

One code object is generated per shape (class, mode, which children are which leaves) and
shared by every node of that shape.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .actions import Error, Failer, Runner, Succeeder
from .composites import MemPriority, MemSequence, Priority, Sequence
from .node import BaseNode, _overrides, close_above
from .status import ERROR, FAILURE, RUNNING, SUCCESS

#: built-in leaves whose execution leaves no trace but their status
_DONE = {Succeeder: "SUCCESS", Failer: "FAILURE", Error: "ERROR"}
#: the status that moves a composite on to its next child
_GO_ON = {Sequence: "SUCCESS", Priority: "FAILURE", MemSequence: "SUCCESS",
          MemPriority: "FAILURE"}
_INT = {"SUCCESS": int(SUCCESS), "FAILURE": int(FAILURE)}  # statuses compare as ints (C speed)
_MEM = (MemSequence, MemPriority)  # resume from the child that was RUNNING (their open hook)

_CODE: dict[tuple, Callable] = {}


def _hook_free(node: BaseNode) -> bool:
    return not any(_overrides(node, h) for h in ("enter", "open", "close", "exit"))


def _kind(c: BaseNode) -> str:
    t = type(c)
    if t in _DONE:
        return _DONE[t]
    if t is Runner:
        return "R"
    if t in _GO_ON:
        return "x"  # compiled itself: call it
    return "t" if _hook_free(c) else "x"  # "t": its driver inline, its tick called


def _shape(node: BaseNode, compat: bool) -> tuple:
    return (type(node), compat, tuple(_kind(c) for c in node.children))


def _factory(shape: tuple) -> Callable:
    f = _CODE.get(shape)
    if f is not None:
        return f
    cls, compat, kinds = shape
    go_on = _GO_ON[cls]
    mem = cls in _MEM
    ind = "        "
    params = "".join(f", c{k}, i{k}, t{k}, e{k}" for k in range(len(kinds)))
    body = [f"def factory(node, idx, nid{params}):", "    def execute(tick):",
            ind + "push = tick._push", ind + "push(node)", ind + "flags = tick._flags"]
    if mem:  # _Mem.open, inline: a fresh activation starts at the first child
        body += [ind + "nodes = tick._mem.nodes", ind + "if not flags[idx]:",
                 ind + "    flags[idx] = 1", ind + "    m = nodes.get(nid)",
                 ind + "    if m is None:", ind + "        m = nodes[nid] = {'runningChild': 0}",
                 ind + "    else:", ind + "        m['runningChild'] = 0",
                 ind + "else:", ind + "    m = nodes[nid]", ind + "i = m['runningChild']"]
    else:
        body.append(ind + "flags[idx] = 1")
    # the loop, unrolled: a child's status either moves on or is the composite's status
    body.append(ind + "while True:")
    for k, kind in enumerate(kinds):
        pad = ind + "    "
        if mem:  # resume: children before the running one are skipped
            body.append(pad + f"if i <= {k}:")
            pad += "    "
        leave = [pad + "    if s == 3:", pad + f"        m['runningChild'] = {k}"] if mem \
            else []
        if kind in ("SUCCESS", "FAILURE", "ERROR"):
            if kind == go_on:
                body.append(pad + "pass")  # moves on: nothing to do
                continue
            body += [pad + f"s = {kind}", pad + "break"]
            if not mem:
                break  # the children after it are never reached
            continue
        if kind == "R":
            body += [pad + f"push(c{k})", pad + f"flags[i{k}] = 1", pad + "s = RUNNING"]
            if mem:
                body.append(pad + f"m['runningChild'] = {k}")
            body.append(pad + "break")
            if not mem:
                break
            continue
        if kind == "t":  # the generic driver of a hook-free node, inline
            body += [pad + f"push(c{k})", pad + f"flags[i{k}] = 1",
                     pad + f"s = t{k}(tick)", pad + "if s != 3:"]
            if compat:
                body += [pad + "    stack = tick._stack", pad + "    if stack:",
                         pad + "        stack.pop()"]
            else:
                body += [pad + "    top = tick._stack.pop()", pad + f"    if top is not c{k}:",
                         pad + f"        close_above(tick, c{k}, top)"]
            body += [pad + f"    flags[i{k}] = 0"]
        else:
            body.append(pad + f"s = e{k}(tick)")
        body += [pad + f"if s != {_INT[go_on]}:", *leave, pad + "    break"]
    else:
        body += [ind + f"    s = {go_on}", ind + "    break"]
    body.append(ind + "if s != 3:")
    if compat:  # quirk C: pop whatever is on top
        body += [ind + "    stack = tick._stack", ind + "    if stack:", ind + "        stack.pop()"]
    else:  # fix C: close open descendants first (rare: the popped entry is not the node)
        body += [ind + "    top = tick._stack.pop()", ind + "    if top is not node:",
                 ind + "        close_above(tick, node, top)"]
    body += [ind + "    flags[idx] = 0", ind + "return s", "    return execute"]
    ns: dict[str, Any] = {"SUCCESS": SUCCESS, "FAILURE": FAILURE, "RUNNING": RUNNING,
                          "ERROR": ERROR, "close_above": close_above}
    name = f"<b3py compiled {cls.name} {'compat' if compat else 'default'} {''.join(k[0] for k in kinds)}>"
    exec(compile("\n".join(body), name, "exec"), ns)  # noqa: S102
    f = _CODE[shape] = ns["factory"]
    return f


def compilable(node: BaseNode) -> bool:
    return type(node) in _GO_ON


def compile_node(node: BaseNode, compat: bool) -> None:
    """Give a built-in Sequence or Priority its compiled ``_execute`` (its children's drivers
    must be final: compile bottom-up)."""
    kids = tuple(node.children)
    execs = tuple(c._execute for c in kids)
    ticks = tuple(c.tick for c in kids)
    idxs = tuple(c._idx for c in kids)
    args: list = [node, node._idx, node.id]
    for c, e, t, i in zip(kids, execs, ticks, idxs):
        args += [c, i, t, e]
    node._execute = _factory(_shape(node, compat))(*args)
