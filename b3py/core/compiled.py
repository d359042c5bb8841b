"""The compiled tick path: built-in Sequence, Priority, MemSequence and MemPriority nodes get one
generated function each that does their own driver bookkeeping, runs their loop unrolled, runs
built-in leaf children and hook-free children's drivers inline, and inlines compiled composite
children (down to ``INLINE_DEPTH`` levels, ``INLINE_SLOTS`` child slots a function: a deep chain
pays no Python call per level). A child run inline has no driver of its own until something
asks for one (``inlined``; ``BaseNode._execute`` makes it then).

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

from b3py.core.actions import Error, Failer, Runner, Succeeder
from b3py.core.blackboard import WIDE
from b3py.core.composites import MemPriority, MemSequence, Priority, Sequence, _Mem
from b3py.core.node import BaseNode, _overrides, close_above
from b3py.core.status import ERROR, FAILURE, RUNNING, SUCCESS

#: built-in leaves whose execution leaves no trace but their status
_DONE = {Succeeder: "SUCCESS", Failer: "FAILURE", Error: "ERROR"}
#: the status that moves a composite on to its next child
_GO_ON = {Sequence: "SUCCESS", Priority: "FAILURE", MemSequence: "SUCCESS",
          MemPriority: "FAILURE"}
_INT = {"SUCCESS": int(SUCCESS), "FAILURE": int(FAILURE)}  # statuses compare as ints (C speed)
_MEM = (MemSequence, MemPriority)  # resume from the child that was RUNNING (kept in their flag)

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
    if _hook_free(c) and not isinstance(c, _Mem):  # (a Mem's flag is more than a flag)
        return "t"  # its driver inline, its tick called
    return "x"


#: a compiled composite child is inlined into its parent's function (no call per level) down to
#: this many levels, and while the function has at most INLINE_SLOTS child slots in all: deep
#: chains lose most of their calls, wide trees do not get functions thousands of lines long
#: (12: a 10-level chain is one function, 5 % faster a tick than at 6; the nested ``while``s
#: stay well under CPython's limit of 20 blocks)
INLINE_DEPTH = 12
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
    out += [node, node._idx]
    for c, kind in zip(node.children, shape[2]):
        if isinstance(kind, tuple):
            _args(c, kind[1], out)
        else:  # a child run inline needs no driver (see ``inlined``)
            out += [c, c._idx, c.tick, c._execute if kind == "x" else None]
    return out


def _body(shape: tuple, pre: str, ind: str, body: list[str]) -> None:
    """Append the code that runs one composite of ``shape`` and leaves its status in ``s``
    (nothing returns: an inlined composite hands ``s`` to its parent's loop). Names are made
    unique by ``pre``, the composite's path from the function's root."""
    cls, compat, kinds = shape
    go_on = _GO_ON[cls]
    mem = cls in _MEM
    node, idx, i = f"n{pre}", f"x{pre}", f"i{pre}"
    body.append(ind + f"push({node})")
    if mem:  # the flag holds 1 + the running child (0: not open, a fresh start at child 0)
        body += [ind + f"{i} = flags[{idx}]", ind + f"if not {i}:",
                 ind + f"    flags[{idx}] = {i} = 1"]
        if len(kinds) > WIDE:  # (index WIDE on: in node memory, composites._Mem)
            body += [ind + f"elif {i} == {WIDE + 1}:",
                     ind + f"    {i} = tick.memory({node})['runningChild'] + 1"]

    def remember(k: int) -> list[str]:  # child k is the running one
        if k < WIDE:
            return [f"flags[{idx}] = {k + 1}"]
        return [f"tick._mem.remember_child({idx}, {node}.id, {k})"]

    if not mem:
        body.append(ind + f"flags[{idx}] = 1")
    # the loop, unrolled: a child's status either moves on or is the composite's status
    body.append(ind + "while True:")
    for k, kind in enumerate(kinds):
        pad = ind + "    "
        if mem:  # resume: children before the running one are skipped
            body.append(pad + f"if {i} <= {k + 1}:")
            pad += "    "
        # running: remember the child (unless it was the one resumed: already remembered)
        leave = [pad + f"    if s == 3 and {i} != {k + 1}:",
                 *(pad + "        " + ln for ln in remember(k))] if mem else []
        if isinstance(kind, tuple):  # a compiled composite child, inline
            _body(kind[1], f"{pre}_{k}", pad, body)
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
                body += [pad + ln for ln in remember(k)]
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
                body += [pad + "    top = pop()", pad + f"    if top is not {c}:",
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
        body += [ind + "    top = pop()", ind + f"    if top is not {node}:",
                 ind + f"        close_above(tick, {node}, top)"]
    body.append(ind + f"    flags[{idx}] = 0")


def _params(shape: tuple, pre: str, out: list[str]) -> list[str]:
    """The factory's parameter names, in ``_args``'s order (``_body`` uses the same names)."""
    out += [f"n{pre}", f"x{pre}"]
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
    _body(shape, "", ind, inner)
    body = [f"def factory({', '.join(params)}):", "    def execute(tick):",
            ind + "push = tick._push", ind + "pop = tick._stack.pop", ind + "flags = tick._flags",
            *inner, ind + "return s", "    return execute"]
    ns: dict[str, Any] = {"SUCCESS": SUCCESS, "FAILURE": FAILURE, "RUNNING": RUNNING,
                          "ERROR": ERROR, "close_above": close_above}
    name = f"<b3py compiled {cls.name} {'compat' if compat else 'default'} {_label(shape)}>"
    exec(compile("\n".join(body), name, "exec"), ns)  # noqa: S102
    f = _CODE[shape] = ns["factory"]
    return f


def inlined(c: BaseNode) -> bool:
    """Does a compiled parent run ``c`` without calling its driver (a built-in leaf folded to
    its status, a Runner, a hook-free node's driver inline)? Then ``c`` needs no driver of its
    own until something asks for it (``BaseNode._execute`` makes it then)."""
    t = type(c)
    v = _INLINED.get(t)
    if v is None:  # (a question about the class: its kind and hooks)
        v = _INLINED[t] = _kind(c) in ("SUCCESS", "FAILURE", "ERROR", "R", "t") and \
            _first_use(t)
    return v


_INLINED: dict[type, bool] = {}


def _first_use(t: type) -> bool:
    """Are ``t``'s driver and ``_execs`` BaseNode's made-on-first-use ones?"""
    return all(next(k.__dict__[a] for k in t.__mro__ if a in k.__dict__) is
               BaseNode.__dict__[a] for a in ("_execute", "_execs"))


#: a composite with more children than this runs its class's loop, not an unrolled function:
#: compiling one of 10,000 child slots took 0.7 s of loading a 100,001-node file, in each new
#: process; the unrolled function ticks a 1,000-wide Sequence 5–8 % faster than the loop
COMPILE_CHILDREN = 1024


def compilable(node: BaseNode) -> bool:
    return type(node) in _GO_ON and len(node.children) <= COMPILE_CHILDREN


def compile_node(node: BaseNode, compat: bool) -> None:
    """Give a built-in Sequence or Priority its compiled ``_execute`` (its children's drivers
    must be final: compile bottom-up)."""
    shape = _shape(node, compat)
    node._execute = _factory(shape)(*_args(node, shape, []))
