"""The node registry: names → classes, with "did you mean", plugins and declared stand-ins.

Lookup order is behavior3js's: the user's names first, then the built-ins.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.util
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

from b3py.base.errors import RegistryError
from b3py.core.node import CATEGORY_BASES, BaseNode, reserved_prop
from b3py.core.properties import Json, Prop
from b3py.core.status import ACTION, COMPOSITE, CONDITION, DECORATOR, SUCCESS

ENTRY_POINT_GROUP = "b3py.nodes"


def builtin_classes() -> list[type[BaseNode]]:
    from b3py.core import actions, composites, decorators
    from b3py.learning import nodes as learning
    return [
        composites.Sequence, composites.Priority, composites.MemSequence,
        composites.MemPriority, composites.Parallel,
        decorators.Inverter, decorators.Limiter, decorators.MaxTime, decorators.Repeater,
        decorators.RepeatUntilFailure, decorators.RepeatUntilSuccess,
        actions.Succeeder, actions.Failer, actions.Runner, actions.Error, actions.Wait,
        learning.LearningAction, learning.LearningComposite,
    ]


class Registry:
    """Node classes by name. ``names`` given to ``load`` may be a dict or a Registry."""

    def __init__(self, classes: Iterable[type[BaseNode]] | Mapping[str, type[BaseNode]] = (),
                 *, builtins: bool = True) -> None:
        self._builtins: dict[str, type[BaseNode]] = (
            {c.name: c for c in builtin_classes()} if builtins else {})
        self._custom: dict[str, type[BaseNode]] = {}
        self._v2: dict[str, type] = {}  # Behavior3 v2 node classes (b3py.v2.runtime.V2Node)
        if isinstance(classes, Mapping):
            for n, c in classes.items():
                self.register(c, name=n)
        else:
            for c in classes:
                self.register(c)

    def register(self, cls: Any = None, *, name: str | None = None) -> Any:
        """Register a node class (usable as a decorator). Its name is ``cls.name`` by default."""
        def do(c: Any) -> Any:
            if isinstance(c, type) and not issubclass(c, BaseNode) and _is_v2_class(c):
                n = name or c.name
                if not isinstance(n, str) or not n:
                    raise RegistryError(f"{c.__name__}: a node name must be a non-empty string")
                self._v2[n] = c  # v2 trees have their own names (their Sequence is not ours)
                return c
            if not (isinstance(c, type) and issubclass(c, BaseNode)):
                raise RegistryError(f"{c!r} is not a b3py node class (subclass b3py.Action, "
                                    "Condition, Composite or Decorator)")
            if c.category not in CATEGORY_BASES:
                raise RegistryError(f"{c.__name__} has no category: subclass b3py.Action, "
                                    "Condition, Composite or Decorator, not BaseNode")
            n = name or c.name
            if not isinstance(n, str) or not n:
                raise RegistryError(f"{c.__name__}: a node name must be a non-empty string")
            self._custom[n] = c
            return c
        return do(cls) if cls is not None else do

    def v2_classes(self) -> dict[str, type]:
        """The Behavior3 v2 node classes registered (for ``b3py.v2.load``)."""
        return dict(self._v2)

    def get(self, name: str) -> type[BaseNode] | None:
        c = self._custom.get(name)
        return c if c is not None else self._builtins.get(name)

    def is_builtin(self, name: str) -> bool:
        return name not in self._custom and name in self._builtins

    def __contains__(self, name: object) -> bool:
        return name in self._custom or name in self._builtins

    def __iter__(self) -> Iterator[str]:
        yield from self._custom
        for n in self._builtins:
            if n not in self._custom:
                yield n

    def items(self) -> Iterator[tuple[str, type[BaseNode]]]:
        for n in self:
            yield n, self.get(n)  # type: ignore[misc]

    def suggest(self, name: str, extra: Iterable[str] = ()) -> list[str]:
        pool = list(dict.fromkeys([*self, *extra]))
        hits = difflib.get_close_matches(name, pool, n=3, cutoff=0.6)
        lower = {p.lower(): p for p in pool}
        if name.lower() in lower and lower[name.lower()] not in hits:
            hits.insert(0, lower[name.lower()])
        return hits

    def copy(self) -> Registry:
        r = Registry(builtins=False)
        r._builtins = dict(self._builtins)
        r._custom = dict(self._custom)
        r._v2 = dict(self._v2)
        return r

    # ---- sources of classes -------------------------------------------------------------
    def add_from(self, obj: Any, where: str = "") -> None:
        """Register a class, an iterable of classes, a dict name→class or another Registry."""
        if isinstance(obj, Registry):
            self._custom.update(obj._custom)
            self._v2.update(obj._v2)
        elif isinstance(obj, Mapping):
            for n, c in obj.items():
                self.register(c, name=n)
        elif isinstance(obj, type):
            self.register(obj)
        elif isinstance(obj, Iterable):
            for c in obj:
                self.register(c)
        else:
            raise RegistryError(f"{where or obj!r}: expected a node class, a list or dict of "
                                "them, or a b3py.Registry")

    def add_module_attr(self, spec: str) -> None:
        """Register what ``module:attr`` names (e.g. ``mygame.ai:NODES``): an importable module,
        a module in the current folder, or a file path (``./mynodes.py:NODES``). A module alone
        (``./mynodes.py``, ``mygame.ai``) gives its ``NODES``, else every node class it
        defines."""
        mod, _, attr = spec.rpartition(":")
        if ":" not in spec:
            self._add_module(spec)
            return
        if not mod or not attr:
            raise RegistryError(f"{spec!r}: expected module:attribute, e.g. mygame.nodes:NODES "
                                "or ./mynodes.py:NODES (or the module alone: its node classes)")
        m = import_user_module(mod)
        try:
            obj = getattr(m, attr)
        except AttributeError:
            raise RegistryError(f"module {mod!r} has no attribute {attr!r}") from None
        self.add_from(obj, spec)

    def _add_module(self, mod: str) -> None:
        m = import_user_module(mod)
        obj = getattr(m, "NODES", None)
        if obj is None:
            obj = [v for v in vars(m).values()
                   if isinstance(v, type) and v.__module__ == m.__name__
                   and (issubclass(v, BaseNode) or _is_v2_class(v))]
            if not obj:
                raise RegistryError(f"{mod!r} defines no node class (no subclass of b3py's "
                                    "Action, Condition, Composite or Decorator) and no NODES")
        self.add_from(obj, mod)

    def add_entry_points(self, group: str = ENTRY_POINT_GROUP) -> list[str]:
        """Register the classes that installed packages publish under the ``b3py.nodes`` group."""
        from importlib.metadata import entry_points
        loaded = []
        for ep in entry_points(group=group):
            try:
                obj = ep.load()
            except Exception as e:
                raise RegistryError(f"entry point {ep.name!r} ({ep.value}) failed to load: "
                                    f"{type(e).__name__}: {e}") from None
            self.add_from(obj, ep.value)
            loaded.append(ep.name)
        return loaded

    def add_stand_ins(self, declarations: Iterable[Mapping[str, Any]]) -> list[str]:
        """Register stand-ins for declared custom nodes that have no class (``--declared``)."""
        added = []
        for d in declarations:
            n = d.get("name")
            if isinstance(n, str) and n and n not in self:
                cat = d.get("category")
                cat = cat if isinstance(cat, str) and cat in CATEGORY_BASES else COMPOSITE
                defaults = d.get("properties") or d.get("parameters")
                self._custom[n] = stand_in(n, cat,
                                           d.get("title"), d.get("description"),
                                           defaults if isinstance(defaults, Mapping) else {})
                added.append(n)
        return added


def _is_v2_class(c: type) -> bool:
    """Is ``c`` a Behavior3 v2 node class? Without importing the v2 line for a classic tree:
    a class can only subclass V2Node once ``b3py.v2.runtime`` has been imported."""
    import sys
    runtime = sys.modules.get("b3py.v2.runtime")
    return runtime is not None and issubclass(c, runtime.V2Node)


def import_user_module(mod: str) -> Any:
    """Import a user's module named on the command line: a file path (``./x.py``, ``a/b.py``)
    or a dotted module name, looked up in the current folder as well as on sys.path."""
    import os
    import sys
    from pathlib import Path

    if mod.endswith(".py") or os.sep in mod or "/" in mod:
        path = Path(mod)
        if not path.is_file():
            raise RegistryError(f"cannot import {mod!r}: no such file")
        name = "_b3py_user_" + path.stem
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise RegistryError(f"cannot import {mod!r}: not a Python file")
        m = importlib.util.module_from_spec(spec)
        sys.modules[name] = m
        try:
            spec.loader.exec_module(m)
        except Exception as e:  # user code can fail in any way
            sys.modules.pop(name, None)
            raise RegistryError(f"cannot import {mod!r}: {type(e).__name__}: {e}") from None
        return m
    cwd = os.getcwd()
    added = cwd not in sys.path and "" not in sys.path
    if added:
        sys.path.insert(0, cwd)
    try:
        return importlib.import_module(mod)
    except Exception as e:  # an import of user code can fail in any way
        raise RegistryError(f"cannot import {mod!r}: {type(e).__name__}: {e}") from None
    finally:
        if added:
            sys.path.remove(cwd)


def stand_in(name: str, category: str, title: Any = None, description: Any = None,
             defaults: Mapping[str, Any] | None = None) -> type[BaseNode]:
    """A class for a node known only from its declaration: actions and conditions succeed,
    composites run as a Sequence, decorators pass their child's status through."""
    from b3py.core.composites import Sequence

    if category == COMPOSITE:
        base: type[BaseNode] = Sequence
    elif category == DECORATOR:
        base = _PassThrough
    elif category == CONDITION:
        base = _SucceedCondition
    else:
        base = _SucceedAction
    attrs = {
        "name": name, "builtin": False, "stand_in": True,
        "title": title if isinstance(title, str) else None,
        "description": description if isinstance(description, str) else "",
        "props": tuple(Prop(k, Json(), v, "declared in the file") for k, v in (defaults or {}).items()
                       if isinstance(k, str) and k and not reserved_prop(base, k)),
        "__doc__": f"Stand-in for the declared {category} {name!r}.",
    }
    # the class's own name only shows in reprs; a file's name may hold anything (a NUL is
    # refused by type()), so it is spelt with escapes there
    return type("StandIn_" + name.encode("unicode_escape").decode("ascii"), (base,), attrs)



class _SucceedAction(CATEGORY_BASES[ACTION]):  # type: ignore[misc,valid-type]
    name = "_StandInAction"

    def tick(self, tick: Any) -> Any:
        return SUCCESS


class _SucceedCondition(CATEGORY_BASES[CONDITION]):  # type: ignore[misc,valid-type]
    name = "_StandInCondition"

    def tick(self, tick: Any) -> Any:
        return SUCCESS


class _PassThrough(CATEGORY_BASES[DECORATOR]):  # type: ignore[misc,valid-type]
    name = "_StandInDecorator"

    def tick(self, tick: Any) -> Any:
        from b3py.core.status import ERROR
        ex = self._child_exec
        return ERROR if ex is None else ex(tick)


def default_registry(*, entry_points: bool = True) -> Registry:
    """Built-ins plus whatever installed packages publish under ``b3py.nodes``."""
    r = Registry()
    if entry_points:
        r.add_entry_points()
    return r
