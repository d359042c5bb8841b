"""Node base classes and the fixed driver that runs their hooks.

User code overrides the hooks ``enter/open/tick/close/exit(self, tick)``; the driver that calls
them (behavior3js's ``_execute``) is not a method to override but a closure the tree builds for
each node when it is wired: it knows the tree's mode, whether the class overrides any hook, and
whether tracing is on, so the hot path does only the work that node needs.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

from b3py.base.errors import RegistryError, pointer
from b3py.core.properties import Prop
from b3py.core.status import ACTION, COMPOSITE, CONDITION, DECORATOR, ERROR, RUNNING, TREE, Status

if TYPE_CHECKING:
    from b3py.core.tick import Tick

# attribute names a declared property may not take (they are the node's own)
RESERVED_PROPS = {"id", "name", "title", "description", "properties", "children", "child",
                  "category", "display", "props", "memory"}


def reserved_prop(cls: type, key: str) -> bool:
    """May ``key`` not be a property of ``cls``? Its value becomes an attribute, so it must not
    hide the node's own attributes, methods or properties (``check``, ``tick``, ``choices``...)."""
    if key in RESERVED_PROPS or key.startswith("_") or hasattr(BaseNode, key):
        return True
    return callable(getattr(cls, key, None)) or isinstance(getattr(cls, key, None), property)
_TEMPLATE = re.compile(r"<(\w+)>")


class _OnFirstUse:
    """A node attribute made when it is first read, then an ordinary instance attribute (a
    non-data descriptor: the instance's own value, once set, is found first)."""

    __slots__ = ("make",)

    def __init__(self, make: Callable[[Any], Any]) -> None:
        self.make = make

    def __get__(self, node: Any, owner: Any = None) -> Any:
        if node is None:
            return self
        return self.make(node)


class BaseNode:
    """Base of every node. Subclass one of Action, Condition, Composite, Decorator.

    Class attributes: ``name`` (registry name, default the class name), ``title`` (default
    title, may hold ``<key>`` templates), ``description``, ``props`` (declared properties).
    """

    category: ClassVar[str] = ""
    name: ClassVar[str] = "BaseNode"
    title: ClassVar[str | None] = None
    description: ClassVar[str] = ""
    props: ClassVar[tuple[Prop, ...]] = ()
    builtin: ClassVar[bool] = False

    def _closer(self, tick: Tick) -> None:
        """Close the node from outside its driver (the tree closing what was left open): one
        method for every node instead of a closure each (the traced driver sets its own, which
        records the event). A class that does not override ``close`` runs the no-op."""
        tick._flags[self._idx] = 0
        self.close(tick)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" not in cls.__dict__:
            cls.name = cls.__name__
        if "builtin" not in cls.__dict__:
            cls.builtin = False
        seen = set()
        for p in cls.props:
            if not isinstance(p, Prop):
                raise RegistryError(f"{cls.__name__}.props must hold Prop objects, got {p!r}")
            if reserved_prop(cls, p.key) or p.key in seen:
                raise RegistryError(f"{cls.__name__}: property name {p.key!r} is reserved or repeated")
            seen.add(p.key)

    def __init__(self, *, id: str | None = None, title: str | None = None,
                 description: str | None = None, properties: dict | None = None,
                 display: dict | None = None, **props: Any) -> None:
        cls = type(self)
        self.id: str = id if id else _new_id()
        default = cls.title or cls.name
        # a title the class has already is its string, not the file's copy of it
        self.title = title if title and title != default else default  # type: ignore[misc]
        self.description = description if description else (cls.description or "")  # type: ignore[misc]
        defaults = _DEFAULTS.get(cls)
        if defaults is None or defaults[0] is not cls.props:
            defaults = _DEFAULTS[cls] = (cls.props, {p.key: p.default for p in cls.props
                                                      if p.default is not None})
        merged = dict(defaults[1])
        if properties:
            merged.update(properties)
        merged.update(props)
        self.properties: dict[str, Any] = merged
        self._display: Any = _compact(display)
        # a leaf's children: the empty tuple every leaf shares (Composite makes its own list)
        self.children: list[BaseNode] = ()  # type: ignore[assignment]
        self.child: BaseNode | None = None
        self._idx = -1
        self._tree: Any = None
        self._compat = False
        self._configured = False
        # set later (by the loader and the tree), made here in one fixed order: instances of a
        # class then share one key table (a loaded node's __dict__ was 832 bytes, now ~300)
        # where it is in its file: (tree pointer, node key), or the key alone in a tree file
        self._source_at: tuple[str, str] | str | None = None
        self._execs: tuple = ()
        self._execute: Any = None

    # The driver of a node whose compiled parent runs it inline is made on first use (a
    # 10,001-node tree of built-in leaves makes 9,000 fewer closures); so is such a parent's
    # ``_execs``: ``tree._wire`` removes the instance attributes, these make them again when
    # read. (Descriptors, not ``__getattr__``: on CPython 3.11 a class with ``__getattr__``
    # reads every attribute of its instances the slow way, ~34 ns a read instead of ~7.)
    def _wire_on_use(self) -> Any:
        tree = self._tree
        if tree is None:
            return None
        wire(self, tree.compat == "behavior3js", tree.tracer)
        return self._execute  # (the instance's own now: wire set it)

    def _execs_on_use(self) -> tuple:
        self._execs = tuple(c._execute for c in self.children)
        return self._execs

    _execute = _OnFirstUse(_wire_on_use)
    _execs = _OnFirstUse(_execs_on_use)

    @property
    def display(self) -> dict | None:
        """The node's place in the editor (``{"x": ..., "y": ...}`` as in the file). An {x, y}
        pair is kept as a tuple until it is read (a dict each was 184 bytes of a loaded node);
        the dict made then is kept, so changes to it stay."""
        d = self._display
        if type(d) is tuple:
            d = self._display = {"x": d[0], "y": d[1]}
        return d

    @display.setter
    def display(self, value: dict | None) -> None:
        self._display = _compact(value)

    @property
    def _source_ptr(self) -> str:
        """Where the node is in its file (a JSON pointer), "" for a node made in code: made
        when a message needs it, not for every node of every loaded tree."""
        at = self._source_at
        if at is None:
            return ""
        ptr, key = ("", at) if type(at) is str else at
        return ptr + pointer("nodes", key)

    # ---- configuration -------------------------------------------------------------------
    def _configure(self, compat: bool) -> list[tuple[str, str]]:
        """Convert declared properties to attributes; return (key, message) for each bad one."""
        self._compat = compat
        errors: list[tuple[str, str]] = []
        for p in type(self).props:
            raw = self.properties.get(p.key, p.default)
            try:
                value = self._convert(p, raw, compat)
            except ValueError as e:
                errors.append((p.key, str(e)))
                value = p.default
            setattr(self, p.key, value)
        if not errors:
            errors.extend(self.check(compat))
        self._configured = not errors
        return errors

    def _convert(self, p: Prop, raw: Any, compat: bool) -> Any:
        return p.convert(raw)

    def check(self, compat: bool) -> list[tuple[str, str]]:
        """Cross-property checks after conversion; return (key, message) pairs. Override."""
        return []

    # ---- the user hooks ----------------------------------------------------------------
    def enter(self, tick: Tick) -> None:
        """Called every time the node is executed, before anything else."""

    def open(self, tick: Tick) -> None:
        """Called when the node starts an activation (it was not open)."""

    def tick(self, tick: Tick) -> Status:
        """The node's work; return a Status."""
        return None  # type: ignore[return-value]  # as behavior3js's base: undefined

    def close(self, tick: Tick) -> None:
        """Called once an activation ends: it returned non-RUNNING, or it was abandoned."""

    def exit(self, tick: Tick) -> None:
        """Called every time the node is executed, last."""

    # ---- helpers ------------------------------------------------------------------------
    def display_title(self) -> str:
        """The title with ``<key>`` templates filled from the properties, as the editor shows it."""
        def sub(m: re.Match) -> str:
            k = m.group(1)
            return str(self.properties[k]) if k in self.properties else m.group(0)
        return _TEMPLATE.sub(sub, self.title or "")

    def __repr__(self) -> str:
        return f"<{type(self).name} {self.title!r} id={self.id[:8]}>"


class Action(BaseNode):
    """A leaf that does something."""

    category = ACTION
    name = "Action"


class Condition(BaseNode):
    """A leaf that checks something; should return SUCCESS or FAILURE."""

    category = CONDITION
    name = "Condition"


class Composite(BaseNode):
    """A node with ordered children."""

    category = COMPOSITE
    name = "Composite"

    def __init__(self, children: list[BaseNode] | tuple = (), **kw: Any) -> None:
        super().__init__(**kw)
        self.children = list(children)
        self._execs: tuple = ()


class Decorator(BaseNode):
    """A node with at most one child; without a child it returns ERROR."""

    category = DECORATOR
    name = "Decorator"

    def __init__(self, child: BaseNode | None = None, **kw: Any) -> None:
        super().__init__(**kw)
        self.child = child
        self._child_exec: Callable | None = None


class SubTree(BaseNode):
    """A project's subtree reference: runs the referenced tree's root in place, as its child."""

    category = TREE
    name = "SubTree"
    builtin = True

    def __init__(self, child: BaseNode | None = None, *, tree_id: str = "", **kw: Any) -> None:
        super().__init__(**kw)
        self.child = child
        self.tree_id = tree_id
        self._child_exec: Callable | None = None

    def tick(self, tick: Tick) -> Status:
        ex = self._child_exec
        if ex is None:
            return ERROR
        return ex(tick)


def raised_in(exc: BaseException) -> BaseNode | None:
    """The deepest node whose own method the exception ``exc`` came through (its traceback's
    frames with a node as ``self``), to name it in the error; None when no node's did."""
    found = None
    tb = exc.__traceback__
    while tb is not None:
        me = tb.tb_frame.f_locals.get("self")
        if isinstance(me, BaseNode):
            found = me
        tb = tb.tb_next
    return found


def where_raised(exc: BaseException) -> str:
    """`` in <node> (its pointer)`` for the node ``exc`` came from, or ""."""
    n = raised_in(exc)
    if n is None:
        return ""
    ptr = getattr(n, "_source_ptr", "") or ""
    return f" in {n!r}" + (f" at {ptr}" if ptr else "")


def _new_id() -> str:
    import uuid
    return str(uuid.uuid4())


_HOOKS: dict[tuple[type, str], bool] = {}
_DEFAULTS: dict[type, tuple[tuple, dict]] = {}  # class -> (its props, their defaults)
_NUMBERS = (int, float)  # (not bool: type() is exact)


def _compact(display: Any) -> Any:
    """An editor position {"x": number, "y": number} as the tuple (x, y); anything else as is."""
    if type(display) is dict and len(display) == 2:
        x, y = display.get("x"), display.get("y")
        if type(x) in _NUMBERS and type(y) in _NUMBERS and next(iter(display)) == "x":
            return (x, y)
    return display


def _overrides(node: BaseNode, hook: str) -> bool:
    """Does the node's class override ``hook``? (Asked once per class and hook.)"""
    key = (type(node), hook)
    v = _HOOKS.get(key)
    if v is None:
        v = _HOOKS[key] = getattr(type(node), hook) is not getattr(BaseNode, hook)
    return v


# ---- the driver ------------------------------------------------------------------------
def close_above(tick: Tick, node: BaseNode, popped: BaseNode) -> None:
    """Fix C: ``node`` finished but ``popped`` (taken off the top) is a descendant still open.

    Close the open descendants deepest first, down to ``node``, which leaves the stack too.
    """
    stack = tick._stack
    flags = tick._flags
    d = popped
    while d is not node:
        if flags[d._idx]:
            d._closer(tick)
        if not stack:
            return
        d = stack.pop()


_FACTORIES: dict[tuple, Callable] = {}


def _factory(key: tuple) -> Callable:
    """The driver for one combination of (compat, enter, open, close, exit overridden).

    Generated once per combination so the hot path has no "is this hook overridden?" tests:
    a node that overrides nothing runs push, flag, tick, pop. Hooks a class does not override are
    no-ops, so skipping them is unobservable; only the traced driver calls every hook.
    """
    f = _FACTORIES.get(key)
    if f is not None:
        return f
    compat, has_enter, has_open, has_close, has_exit = key
    ind = "        "
    if compat:  # quirk C: pop whatever is on top
        finish = [ind + "    stack = tick._stack", ind + "    if stack:", ind + "        stack.pop()"]
    else:  # fix C: close open descendants first (rare: the popped entry is not the node)
        finish = [ind + "    top = tick._stack.pop()", ind + "    if top is not node:",
                  ind + "        close_above(tick, node, top)"]
    lines = ["def factory(node, idx, tick_fn, enter, open_, close, exit_):",
             "    def execute(tick):", ind + "tick._push(node)"]
    if has_enter:
        lines.append(ind + "enter(tick)")
    lines.append(ind + "flags = tick._flags")
    # (set only if not: a Mem composite's flag holds its running child)
    lines += [ind + "if not flags[idx]:", ind + "    flags[idx] = 1"]
    if has_open:
        lines.append(ind + "    open_(tick)")
    lines += [ind + "s = tick_fn(tick)", ind + "if s != RUNNING:", *finish,
              ind + "    flags[idx] = 0"]
    if has_close:
        lines.append(ind + "    close(tick)")
    if has_exit:
        lines.append(ind + "exit_(tick)")
    lines += [ind + "return s", "    return execute"]
    ns: dict[str, Any] = {"RUNNING": RUNNING, "close_above": close_above}
    exec(compile("\n".join(lines), f"<b3py driver {key}>", "exec"), ns)  # noqa: S102
    f = _FACTORIES[key] = ns["factory"]
    return f


_TRACED: dict[tuple, Callable] = {}


def _traced_factory(key: tuple) -> Callable:
    """The traced driver for one combination of (compat, hooks overridden): every hook call is
    recorded as an event (the hooks a class does not override are no-ops: recorded, not called),
    appended straight to the tracer's list, at most ``tracer.max_events`` a tick."""
    f = _TRACED.get(key)
    if f is not None:
        return f
    compat, has_enter, has_open, has_close, has_exit = key
    ind = "        "

    def rec(kind: str, extra: str = "", test: str = "len(events) < cap") -> list[str]:
        # the event lists of a node are made once and appended again each time (no allocation)
        item = f"E_{kind.upper()}" if not extra else "event"
        return [ind + f"if {test}:", ind + f"    append({item})",
                ind + "else:", ind + "    tracer.dropped += 1"]

    def rec_ok(kind: str, extra: str = "") -> list[str]:  # within one execution: asked once
        return rec(kind, extra, "ok")

    lines = ["def factory(node, idx, tick_fn, enter, open_, close, exit_, nid, tracer):",
             "    events = tracer.events", "    append = events.append",
             "    cap = tracer.max_events",
             "    E_ENTER, E_OPEN, E_CLOSE, E_EXIT = (['enter', nid], ['open', nid], ['close', nid],",
             "                                        ['exit', nid])",
             "    TICKS = {}",
             "    def closer(tick):", "        tick._flags[idx] = 0", *rec("close")]
    if has_close:
        lines.append("        close(tick)")
    lines += ["    def execute(tick):", ind + "tick._push(node)", ind + "ok = len(events) < cap",
              *rec_ok("enter")]
    if has_enter:
        lines.append(ind + "enter(tick)")
    lines += [ind + "flags = tick._flags", ind + "if not flags[idx]:", ind + "    flags[idx] = 1"]
    lines += ["    " + x for x in rec_ok("open")]
    if has_open:
        lines.append(ind + "    open_(tick)")
    lines += [ind + "s = tick_fn(tick)", ind + "try:", ind + "    name = NAMES[s]",
              ind + "except (KeyError, TypeError):  # not a status: shown as it is",
              ind + "    name = label(s)", ind + "event = TICKS.get(name)", ind + "if event is None:",
              ind + "    event = TICKS[name] = ['tick', nid, name]",
              *rec_ok("tick", ", name"), ind + "if s != RUNNING:"]
    if compat:
        lines += [ind + "    stack = tick._stack", ind + "    if stack:", ind + "        stack.pop()"]
    else:
        lines += [ind + "    top = tick._stack.pop()", ind + "    if top is not node:",
                  ind + "        close_above(tick, node, top)"]
    lines += [ind + "    flags[idx] = 0"]
    lines += ["    " + x for x in rec_ok("close")]
    if has_close:
        lines.append(ind + "    close(tick)")
    lines += rec_ok("exit")
    if has_exit:
        lines.append(ind + "exit_(tick)")
    lines += [ind + "return s", "    return execute, closer"]
    from b3py.core.status import Status, status_name
    ns: dict[str, Any] = {"RUNNING": RUNNING, "close_above": close_above,
                          "NAMES": {s: s.name for s in Status}, "label": status_name}
    exec(compile("\n".join(lines), f"<b3py traced driver {key}>", "exec"), ns)  # noqa: S102
    f = _TRACED[key] = ns["factory"]
    return f


def wire(node: BaseNode, compat: bool, tracer: Any) -> None:
    """Build ``node._execute`` and ``node._closer`` for the tree's mode and tracing state."""
    idx = node._idx
    tick_fn = node.tick
    enter, open_, close, exit_ = node.enter, node.open, node.close, node.exit
    nid = node.id

    key = _KEYS.get((type(node), compat))
    if key is None:
        key = _KEYS[type(node), compat] = (compat,) + tuple(
            _overrides(node, h) for h in ("enter", "open", "close", "exit"))
    if tracer is not None:
        execute, closer = _traced_factory(key)(node, idx, tick_fn, enter, open_, close, exit_,
                                               nid, tracer)
        node._closer = closer  # type: ignore[method-assign]
    else:
        idle = getattr(type(node), "_idle_close", None)  # (close, tick) of a class whose close
        if key[3] and idle and idle == (type(node).close, type(node).tick):  # does nothing
            key = (*key[:3], False, key[4])  # when its tick finishes: not called then
        execute = _factory(key)(node, idx, tick_fn, enter, open_, close, exit_)
        try:  # a traced closer no longer: the class's method (del, not __dict__.pop: on
            del node._closer  # CPython 3.11 reading __dict__ makes every later read slower)
        except AttributeError:
            pass
    node._execute = execute


_KEYS: dict[tuple[type, bool], tuple] = {}  # (class, compat) -> the driver's key


__all__ = ["BaseNode", "Action", "Condition", "Composite", "Decorator", "SubTree",
           "CATEGORY_BASES"]

CATEGORY_BASES: dict[str, type[BaseNode]] = {
    ACTION: Action, CONDITION: Condition, COMPOSITE: Composite, DECORATOR: Decorator,
}
