"""What a learning node reads and how: its sources (``target.x``, ``blackboard.x``, ``tree.x``)
parsed once and read by generated code, the performer of a chosen action, and the typed state
keys (``true``, ``1`` and ``1.0`` are three states, as they are three JSON values)."""

from __future__ import annotations

import keyword
import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from b3py.base.errors import TreeError
from b3py.core.node import BaseNode
from b3py.core.status import FAILURE, SUCCESS

if TYPE_CHECKING:
    from b3py.core.tick import Tick

SOURCE_KINDS = ("target", "blackboard", "tree")


def parse_source(spec: str, allow_empty: bool = False) -> tuple[str, str] | None:
    """``target.x`` / ``blackboard.x`` / ``tree.x`` → (kind, name); raises ValueError."""
    if not spec:
        if allow_empty:
            return None
        raise ValueError("expected target.<name>, blackboard.<name> or tree.<name>, got nothing")
    kind, dot, name = spec.partition(".")
    if not dot or kind not in SOURCE_KINDS or not name:
        raise ValueError(f"expected target.<name>, blackboard.<name> or tree.<name>, got {spec!r}")
    if kind == "target" and (name.startswith("_") or not name.isidentifier()):
        # a file may name the world's attributes and methods, never its internals
        # (target.__init__, target.__class__ ...)
        raise ValueError(f"target.{name}: a target name must be a plain attribute or method name "
                         "(letters, digits, _; not starting with _)")
    return kind, name


def _how(src: tuple[str, str], tt: type) -> tuple[str, Any]:
    """How a source is read on targets of type ``tt``: a kind of read and what it needs (the
    name, or a property's getter). A target is read as a key of a mapping or as an attribute
    (a property's getter is called directly: a data descriptor no instance attribute can
    shadow, unless the class defines ``__getattribute__``). A target class may define a
    classmethod ``__b3py_source__(name)``, called here with each name a tree reads from it, to
    make attributes it provides on demand (the gym target's reward channels)."""
    kind, name = src
    if kind != "target":
        return kind, name
    if issubclass(tt, Mapping):
        return "key", name
    hook = getattr(tt, "__b3py_source__", None)
    if hook is not None:  # (a target class that makes some attributes on first use)
        hook(name)
    found = next((k.__dict__[name] for k in tt.__mro__ if name in k.__dict__), None)
    if type(found) is property and found.fget is not None and \
            tt.__getattribute__ is object.__getattribute__:
        return "prop", found.fget
    return "attr", name


#: the read of each kind: ``{v}`` the value, ``{a}`` what it needs, ``{i}`` the source's place
_READ = {
    "blackboard": ["{v} = tick.blackboard.get({a})"],
    "tree": ["{v} = tick.blackboard.get({a}, tick.tree.id)"],
    "key": ["try:", "    {v} = t[{a}]", "except KeyError:", "    raise missing({i}, t) from None",
            "if callable({v}):", "    {v} = {v}()"],
    "prop": ["try:", "    {v} = {a}(t)", "except AttributeError:",
             "    raise missing({i}, t) from None", "if callable({v}):", "    {v} = {v}()"],
    "attr": ["try:", "    {v} = getattr(t, {a})", "except AttributeError:",
             "    raise missing({i}, t) from None", "if callable({v}):", "    {v} = {v}()"],
}
_READERS: dict[tuple, Callable] = {}


#: a reward read: a channel on the blackboard is reset to 0 once it read a value (rule 4)
_RESET = {"blackboard": ["if v0:", "    tick.blackboard.set(a0, 0)"],
          "tree": ["if v0:", "    tick.blackboard.set(a0, 0, tick.tree.id)"]}


def inline_name(kind: str, need: Any) -> str | None:
    """The attribute name a generated read may write out (``t.name``), or None."""
    if kind == "attr" and isinstance(need, str) and need.isidentifier() and \
            not keyword.iskeyword(need):
        return need
    return None


def read_code(kinds: tuple[str, ...], mode: str, tag: str = "",
              names: Any = None) -> tuple[list[str], str]:
    """The lines that read sources of ``kinds`` (unindented; the target is ``t``, the tick
    ``tick``) and the expression of their value in ``mode`` (see ``reader``). Names are
    prefixed with ``tag``: values ``{tag}v0``..., what each read needs ``{tag}a0``..., the
    missing-source error ``{tag}missing(i, t)``. ``names``: per source, an attribute name to
    write out in the code (``inline_name``) instead of reading the one its argument holds."""
    body = []
    for i, k in enumerate(kinds):
        v, a = f"{tag}v{i}", f"{tag}a{i}"
        read = [ln.format(v=v, a=a, i=i).replace("missing(", f"{tag}missing(")
                for ln in _READ[k]]
        name = names[i] if names is not None else None
        if name is not None:  # (attr) t.name: no getattr call
            read[1] = f"    {v} = t.{name}"
        if mode == "state":
            # a state value: ints and strings as they are, the rest (a method's result too)
            # as JSON; a value that is an int or a str is not callable, so is not called
            call = read[-2:] if k in ("key", "prop", "attr") else []
            body += read[:len(read) - len(call)] + [
                f"c = type({v})", "if not (c is int or c is str):",
                *("    " + ln for ln in call), f"    {v} = _scalar({v})"]
        else:
            body += read
    if mode == "reward":
        body += [ln.replace("v0", f"{tag}v0").replace("a0", f"{tag}a0")
                 for ln in _RESET.get(kinds[0], ())]
    v0 = f"{tag}v0"
    out = {"state": "(" + "".join(f"{tag}v{i}, " for i in range(len(kinds))) + ")",
           "reward": f"float({v0}) if {v0} else 0.0", "value": v0}[mode]
    return body, out


def read_needs(node: BaseNode, srcs: list[tuple[str, str]], tt: type
               ) -> tuple[tuple[str, ...], list[Any], Callable[[int, Any], TreeError]]:
    """For reading ``srcs`` on targets of type ``tt``: the kinds of read, what each needs and
    the error a missing target source raises."""
    hows = [_how(s, tt) for s in srcs]

    def missing(i: int, t: Any) -> TreeError:
        return TreeError(f"{node!r}: the target ({type(t).__name__}) has no {srcs[i][1]!r} "
                         f"(read as target.{srcs[i][1]})")
    return tuple(h[0] for h in hows), [h[1] for h in hows], missing


def reader(node: BaseNode, srcs: list[tuple[str, str]], tt: type,
           mode: str) -> Callable[[Tick, Any], Any]:
    """``read(tick, target)`` of the sources for ``node`` on targets of type ``tt``, made once
    per node and target type (one code object per combination of kinds): the hot path makes
    no decisions about the kind of source and calls no getter per source. ``mode`` "state":
    the values as a state key (a tuple of JSON scalars); "reward": the one source's value as
    a float (0.0 when false; a blackboard channel is reset); "value": the one source's value.
    A callable value read from the target is called."""
    kinds, needs, missing = read_needs(node, srcs, tt)
    make = _READERS.get((kinds, mode))
    if make is None:
        body, out = read_code(kinds, mode)
        args = "".join(f"a{i}, " for i in range(len(kinds)))
        code = [f"def make({args}missing):", "    def read(tick, t):",
                *("        " + ln for ln in body), f"        return {out}", "    return read"]
        ns: dict[str, Any] = dict(READ_NAMES)
        exec(compile("\n".join(code), f"<b3py source reader {kinds} {mode}>",  # noqa: S102
                     "exec"), ns)
        make = _READERS[kinds, mode] = ns["make"]
    return make(*needs, missing)


def performer(node: BaseNode, src: tuple[str, str]) -> Callable[[Tick, str], Any]:
    """A function carrying a chosen action out on ``src`` (``perform``), built once at load."""
    kind, name = src
    if kind == "target":
        methods: dict[type, bool] = {}  # target type -> is it a Mapping

        def call(tick: Tick, action: str) -> Any:
            t = tick.target
            m = methods.get(type(t))
            if m is None:
                m = methods[type(t)] = isinstance(t, Mapping)
            f = t.get(name) if m else getattr(t, name, None)
            if not callable(f):
                raise TreeError(f"{node!r}: target.{name} is not a method of the target")
            s = f(action)
            if s is True or s is None:
                return SUCCESS
            if s is False:
                return FAILURE
            return s
        return call
    if kind == "blackboard":
        def put(tick: Tick, action: str) -> Any:
            tick.blackboard.set(name, action)
            return SUCCESS
        return put

    def put_tree(tick: Tick, action: str) -> Any:
        tick.blackboard.set(name, action, tick.tree.id)
        return SUCCESS
    return put_tree


class _Mark:
    """Tags JSON types in state keys; no JSON value can produce one."""

    __slots__ = ("name",)

    def __init__(self, name: str) -> None:
        self.name = name

    def __repr__(self) -> str:
        return self.name

    def __reduce__(self) -> Any:  # worker processes get the same singletons
        return (_mark, (self.name,))


_BOOL, _FLOAT = _Mark("bool"), _Mark("float")


def _mark(name: str) -> _Mark:
    return _BOOL if name == "bool" else _FLOAT


# ``true`` and ``false`` in a state: keys apart from the numbers 1 and 0 (Python's True == 1
# would merge them); a tuple with a marker hashes and compares in C
TRUE, FALSE = (_BOOL, 1), (_BOOL, 0)


def _scalar(v: Any) -> Any:
    if type(v) is tuple and len(v) == 2 and type(v[0]) is _Mark:
        return v  # already a typed key (a subclass returning its parent's observe())
    if v is True:
        return TRUE
    if v is False:
        return FALSE
    t = type(v)
    if t is int or t is str or v is None:
        return v
    if isinstance(v, np.generic):
        return _scalar(v.item())
    if isinstance(v, float):
        if not math.isfinite(v):
            raise TreeError(f"state values must be finite, got {v!r}")
        # an integral float (1.0) is a key apart from the integer 1, as in JSON
        return (_FLOAT, float(v)) if v.is_integer() else float(v)
    if isinstance(v, int):
        return int(v)
    if isinstance(v, (list, tuple)):
        return tuple(_scalar(x) for x in v)
    raise TreeError(f"state values must be JSON scalars (bool, number, string, null), got {v!r}")


#: what generated reads use besides their arguments
READ_NAMES: dict[str, Any] = {"TRUE": TRUE, "FALSE": FALSE, "_scalar": _scalar}


def state_key(values: Any) -> tuple:
    """The Q-table key of a state given as plain values (a list or tuple): JSON types stay
    apart, so ``true``, ``1`` and ``1.0`` are three states, as they are three JSON values."""
    return tuple(_scalar(v) for v in values)


def plain(v: Any) -> Any:
    """A state key (or one of its values) back as plain JSON-ready values."""
    if type(v) is tuple:
        if len(v) == 2 and type(v[0]) is _Mark:
            return bool(v[1]) if v[0] is _BOOL else float(v[1])
        return [plain(x) for x in v]
    return v
