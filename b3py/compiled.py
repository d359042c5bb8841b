"""The compiled tick path: built-in Sequence, Priority, MemSequence and MemPriority nodes get one
generated function each that does their own driver bookkeeping, runs their loop unrolled, runs
built-in leaf children and hook-free children's drivers inline, and inlines compiled composite
children (down to ``INLINE_DEPTH`` levels, ``INLINE_SLOTS`` child slots a function: a deep chain
pays no Python call per level). A child run inline has no driver of its own until something
asks for one (``inlined``; ``BaseNode.__getattr__`` makes it then).

What a node's generic driver does (``node._factory``) is kept exactly where it can be seen:
the composite is pushed on the open-node stack and flagged open, finishes with the same pop
(fix C: closing open descendants first; compat: quirk C, pop whatever is on top) and clears its
flag; a ``Runner`` child is pushed and flagged and stays open. A ``Succeeder``, ``Failer`` or
``Error`` child is pushed, flagged, ticked, popped and unflagged within its own execution, with
nothing in between and no hook to see it: its net effect is its status, so that is all the
compiled code keeps. Any other child (a decorator, a user's node, a node with hooks) is called
through its own driver, as before. Nothing is compiled while a Tracer is attached: the traced
driver records every hook call.

One code object is generated per shape (class, mode, which children are which leaves, the
shapes of the inlined children) and shared by every node of that shape.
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


#: a compiled composite child is inlined into its parent's function (no call per level) down to
#: this many levels, and while the function has at most INLINE_SLOTS child slots in all: deep
#: chains lose most of their calls, wide trees do not get functions thousands of lines long
INLINE_DEPTH = 6
INLINE_SLOTS = 40


def _shape(node: BaseNode, compat: bool, depth: int | None = None,
           room: list[int] | None = None) -> tuple:
    """(class, mode, a kind per child); a child inlined is ("c", its own shape)."""
    if depth is None:
        depth = INLINE_DEPTH
    if room is None:
        room = [INLINE_SLOTS]
    room[0] -= len(node.children)
    kinds: list[Any] = []
    for c in node.children:
        k = _kind(c)
        if k == "x" and type(c) in _GO_ON and depth > 0 and room[0] >= len(c.children):
            kinds.append(("c", _shape(c, compat, depth - 1, room)))
        else:
            kinds.append(k)
    return (type(node), compat, tuple(kinds))


def _args(node: BaseNode, shape: tuple, out: list) -> list:
    """The factory's arguments for ``node`` of ``shape``, in the order ``_body`` names them."""
    out += [node, node._idx, node.id]
    for c, kind in zip(node.children, shape[2]):
        if isinstance(kind, tuple):
            _args(c, kind[1], out)
        else:  # a child run inline needs no driver (see ``inlined``)
            out += [c, c._idx, c.tick, c._execute if kind == "x" else None]
    return out


def _body(shape: tuple, pre: str, ind: str, body: list[str]) -> bool:
    """Append the code that runs one composite of ``shape`` and leaves its status in ``s``
    (nothing returns: an inlined composite hands ``s`` to its parent's loop). Names are made
    unique by ``pre``, the composite's path from the function's root. Returns whether node
    memory (``nodes``) is used."""
    cls, compat, kinds = shape
    go_on = _GO_ON[cls]
    mem = cls in _MEM
    node, idx, nid, m, i = (f"n{pre}", f"x{pre}", f"d{pre}", f"m{pre}", f"i{pre}")
    body.append(ind + f"push({node})")
    used = mem
    if mem:  # _Mem.open, inline: a fresh activation starts at the first child
        body += [ind + f"if not flags[{idx}]:", ind + f"    flags[{idx}] = 1",
                 ind + f"    {m} = nodes.get({nid})", ind + f"    if {m} is None:",
                 ind + f"        {m} = nodes[{nid}] = {{'runningChild': 0}}",
                 ind + "    else:", ind + f"        {m}['runningChild'] = 0",
                 ind + "else:", ind + f"    {m} = nodes[{nid}]", ind + f"{i} = {m}['runningChild']"]
    else:
        body.append(ind + f"flags[{idx}] = 1")
    # the loop, unrolled: a child's status either moves on or is the composite's status
    body.append(ind + "while True:")
    for k, kind in enumerate(kinds):
        pad = ind + "    "
        if mem:  # resume: children before the running one are skipped
            body.append(pad + f"if {i} <= {k}:")
            pad += "    "
        # running: remember the child (unless it was the one resumed: already remembered)
        leave = [pad + f"    if s == 3 and {i} != {k}:",
                 pad + f"        {m}['runningChild'] = {k}"] if mem else []
        if isinstance(kind, tuple):  # a compiled composite child, inline
            used = _body(kind[1], f"{pre}_{k}", pad, body) or used
            body += [pad + f"if s != {_INT[go_on]}:", *leave, pad + "    break"]
            continue
        c, ci, ct, ce = f"c{pre}_{k}", f"i{pre}_{k}", f"t{pre}_{k}", f"e{pre}_{k}"
        if kind in ("SUCCESS", "FAILURE", "ERROR"):
            if kind == go_on:
                body.append(pad + "pass")  # moves on: nothing to do
                continue
            body += [pad + f"s = {kind}", pad + "break"]
            if not mem:
                break  # the children after it are never reached
            continue
        if kind == "R":
            body += [pad + f"push({c})", pad + f"flags[{ci}] = 1", pad + "s = RUNNING"]
            if mem:
                body.append(pad + f"{m}['runningChild'] = {k}")
            body.append(pad + "break")
            if not mem:
                break
            continue
        if kind == "t":  # the generic driver of a hook-free node, inline
            body += [pad + f"push({c})", pad + f"flags[{ci}] = 1",
                     pad + f"s = {ct}(tick)", pad + "if s != 3:"]
            if compat:
                body += [pad + "    stack = tick._stack", pad + "    if stack:",
                         pad + "        stack.pop()"]
            else:
                body += [pad + "    top = tick._stack.pop()", pad + f"    if top is not {c}:",
                         pad + f"        close_above(tick, {c}, top)"]
            body += [pad + f"    flags[{ci}] = 0"]
        else:
            body.append(pad + f"s = {ce}(tick)")
        body += [pad + f"if s != {_INT[go_on]}:", *leave, pad + "    break"]
    else:
        body += [ind + f"    s = {go_on}", ind + "    break"]
    body.append(ind + "if s != 3:")
    if compat:  # quirk C: pop whatever is on top
        body += [ind + "    stack = tick._stack", ind + "    if stack:", ind + "        stack.pop()"]
    else:  # fix C: close open descendants first (rare: the popped entry is not the node)
        body += [ind + "    top = tick._stack.pop()", ind + f"    if top is not {node}:",
                 ind + f"        close_above(tick, {node}, top)"]
    body.append(ind + f"    flags[{idx}] = 0")
    return used


def _params(shape: tuple, pre: str, out: list[str]) -> list[str]:
    """The factory's parameter names, in ``_args``'s order (``_body`` uses the same names)."""
    out += [f"n{pre}", f"x{pre}", f"d{pre}"]
    for k, kind in enumerate(shape[2]):
        if isinstance(kind, tuple):
            _params(kind[1], f"{pre}_{k}", out)
        else:
            out += [f"c{pre}_{k}", f"i{pre}_{k}", f"t{pre}_{k}", f"e{pre}_{k}"]
    return out


def _label(shape: tuple) -> str:
    return "".join(f"({_label(k[1])})" if isinstance(k, tuple) else k[0] for k in shape[2])


def _factory(shape: tuple) -> Callable:
    f = _CODE.get(shape)
    if f is not None:
        return f
    cls, compat = shape[0], shape[1]
    ind = "        "
    params = _params(shape, "", [])
    inner: list[str] = []
    uses_mem = _body(shape, "", ind, inner)
    body = [f"def factory({', '.join(params)}):", "    def execute(tick):",
            ind + "push = tick._push", ind + "flags = tick._flags"]
    if uses_mem:
        body.append(ind + "nodes = tick._mem.nodes")
    body += [*inner, ind + "return s", "    return execute"]
    ns: dict[str, Any] = {"SUCCESS": SUCCESS, "FAILURE": FAILURE, "RUNNING": RUNNING,
                          "ERROR": ERROR, "close_above": close_above}
    name = f"<b3py compiled {cls.name} {'compat' if compat else 'default'} {_label(shape)}>"
    exec(compile("\n".join(body), name, "exec"), ns)  # noqa: S102
    f = _CODE[shape] = ns["factory"]
    return f


def inlined(c: BaseNode) -> bool:
    """Does a compiled parent run ``c`` without calling its driver (a built-in leaf folded to
    its status, a Runner, a hook-free node's driver inline)? Then ``c`` needs no driver of its
    own until something asks for it (``BaseNode.__getattr__`` makes it then)."""
    t = type(c)
    v = _INLINED.get(t)
    if v is None:  # (a question about the class: its kind and hooks)
        v = _INLINED[t] = _kind(c) in ("SUCCESS", "FAILURE", "ERROR", "R", "t") and \
            t.__getattr__ is BaseNode.__getattr__
    return v


_INLINED: dict[type, bool] = {}


def compilable(node: BaseNode) -> bool:
    return type(node) in _GO_ON


def compile_node(node: BaseNode, compat: bool) -> None:
    """Give a built-in Sequence or Priority its compiled ``_execute`` (its children's drivers
    must be final: compile bottom-up)."""
    shape = _shape(node, compat)
    node._execute = _factory(shape)(*_args(node, shape, []))
