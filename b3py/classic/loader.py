"""Reading Behavior3 files: detect the format, check it in one pass, build the tree.

Every defect found is collected with the file, a JSON pointer and what was expected, and raised
together as one ``LoadError``. Nothing else escapes: user node constructors that raise are
reported as problems too.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from typing import Any

from b3py.base.errors import (
    B3Error,
    LoadError,
    Problem,
    hint,
    pointer,
)
from b3py.base.jsonfile import (  # noqa: F401  (their old place: b3py.loader.read_source, ...)
    MAX_FILE_BYTES,
    _lone_surrogate,
    _printable_ptr,
    parse_json,
    read_source,
    surrogate_problems,
)
from b3py.base.limits import DEFAULT_MAX_NODES, MAX_DEPTH, max_depth  # noqa: F401
from b3py.classic.building import _Builder, _expansion, _pick_tree, _too_big
from b3py.classic.checks import TreeInfo, _a, _Checker  # noqa: F401  (their old place)
from b3py.classic.formats import (  # noqa: F401  (their old place: b3py.loader.V2TreeFile, ...)
    Document,
    V2TreeFile,
    _clean_tree,
    detect,
    read_document,
)
from b3py.classic.registry import Registry
from b3py.core.analysis import loop_problems
from b3py.core.node import BaseNode, SubTree
from b3py.core.tree import BehaviorTree


def _registry(names: Any) -> Registry:
    if names is None:
        from b3py.classic.registry import default_registry
        return default_registry()
    if isinstance(names, Registry):
        return names
    if isinstance(names, Mapping):
        from b3py.classic.registry import default_registry
        r = default_registry()
        for n, c in names.items():
            r.register(c, name=n)
        return r
    raise LoadError([Problem("<names>", "", "names must be a dict name→class or a b3py.Registry")])


class LoadWarning(UserWarning):
    """A file loaded, but something in it may not mean what its author meant (an undeclared
    property, a declaration a built-in shadows, an orphan node...). ``tree.warnings`` has them
    all as Problems with pointers."""


def load(source: Any, names: Any = None, *, tree: str | None = None,
         compat: str | None = None, clock: Callable[[], float] | None = None,
         declared: bool = False, seed: Any = None, qtables: Any = None,
         file: str | None = None, warn: bool = True, draw: bool = False,
         max_nodes: int = DEFAULT_MAX_NODES, _checked: bool = False) -> BehaviorTree:
    """Load a Behavior3 file into a BehaviorTree.

    ``source``: a path, a JSON string or parsed data. ``names``: a dict name → class (as
    behavior3js's ``load(data, names)``) or a Registry. ``tree``: for a project, the tree's id
    or title (default: the project's selectedTree, else the first). ``declared``: accept the
    file's own custom_nodes declarations as stand-ins for unregistered classes. ``seed``: seeds
    every learning node (numpy SeedSequence keyed by node id). ``qtables``: a Q-table file to load
    into the learning nodes (a missing file is fine: learning starts from scratch); by default
    the tree's ``qtable`` property names it, and a learning node's own ``qtable`` property names
    a file for that node; ``qtables=False`` loads none.
    ``file``: the name messages give parsed data (default ``<data>``). ``warn``: also issue
    each warning as a Python ``LoadWarning``. ``draw``: accept unknown names as stand-ins shaped
    as the file connects them (for drawing a tree, never for running it). ``max_nodes``: the
    most nodes the tree may have with its subtrees expanded (checked before building).
    Raises LoadError with every problem found; warnings are in ``tree.warnings``.
    """
    if compat not in (None, "behavior3js"):
        raise LoadError([Problem("<load>", "", f"compat must be None or 'behavior3js', got "
                                 f"{compat!r}")])
    import gc
    paused = gc.isenabled()
    if paused:  # building makes many objects and no cycles to collect: the cyclic GC would
        gc.disable()  # run over them again and again (superlinear past ~10 k nodes)
    try:
        return _load_all(source, names, tree, compat, clock, declared, seed, qtables, file, warn,
                         draw, max_nodes, _checked)
    finally:
        if paused:
            gc.enable()


def _load_all(source: Any, names: Any, tree: str | None, compat: str | None, clock: Any,
              declared: bool, seed: Any, qtables: Any, file: str | None, warn: bool, draw: bool,
              max_nodes: int, _checked: bool) -> BehaviorTree:
    try:
        # _checked: the same data already passed every check (b3py trials loads it per trial)
        doc = read_document(source, lenient=True, file=file, _checked=_checked)
        if doc.format == "node list":
            if doc.problems:
                raise LoadError(doc.problems)
            raise LoadError([Problem(doc.file, "", "this is a node list (custom node "
                                     "declarations), not a tree: " + hint(
                                         "read it with b3py.read_node_list()",
                                         "give it to `b3py validate`, or use the tree file"))])
        bt = _load(doc, _registry(names), tree, compat, clock, declared, draw, max_nodes)
    except B3Error:
        raise
    except RecursionError:
        raise LoadError([Problem(str(source)[:80], "", "the file nests too deeply to read")]) from None
    if warn and bt.warnings:
        import warnings
        for p in bt.warnings:
            warnings.warn(str(p), LoadWarning, stacklevel=2)
    from b3py.learning.nodes import seed_tree
    seed_tree(bt, seed)
    if qtables is not False:
        from b3py.learning import qtable
        qtable.load_all(bt, qtables)
    return bt


def _load(doc: Document, registry: Registry, tree: str | None, compat: str | None,
          clock: Any, declared: bool, draw: bool = False,
          max_nodes: int = DEFAULT_MAX_NODES) -> BehaviorTree:
    checker = _Checker(doc, registry, compat == "behavior3js", declared, draw)
    checker.col.errors.extend(doc.problems)
    for i in range(len(checker.trees)):
        checker.check_tree(i)
    sel = _pick_tree(checker, tree)
    if not checker.trees:
        checker.col.error(doc.base + "/trees", "the project has no trees")
        checker.col.raise_if_errors()
    sizes = _expansion(checker)
    if _too_big(checker, sel, sizes, max_nodes):
        checker.col.raise_if_errors()
    from b3py.base.limits import room_for
    room_for(2 * sizes.get(sel, (0, 0))[1])  # building a subtree level takes a few frames too
    root = _Builder(checker).build(sel, "", (sel,), "")
    checker.col.raise_if_errors()
    spec = checker.trees[sel]
    ptr = checker.tree_ptrs[sel]
    if root is not None:
        _structure_checks(checker, root, ptr)
    checker.col.raise_if_errors()
    try:
        bt = BehaviorTree(root, title=spec.get("title") or "The behavior tree",
                          description=spec.get("description") or "",
                          properties=spec.get("properties") or {}, compat=compat, clock=clock,
                          id=spec.get("id"))
    except B3Error as e:
        raise LoadError([Problem(doc.file, ptr, str(e))]) from None
    bt.display = spec.get("display")
    bt.source = _slim_source(doc, checker, sel, root)
    checker.col.dedupe()
    bt.warnings = checker.col.warnings  # type: ignore[attr-defined]
    bt.selected_index = sel  # type: ignore[attr-defined]
    bt.declared = checker.declared  # type: ignore[attr-defined]
    return bt


def _slim_source(doc: Document, checker: _Checker, sel: int, root: BaseNode | None) -> Document:
    """What ``tree.dump()`` needs of the file, not the whole parse: the trees that were built
    keep their own keys and only the node entries the tree does not rebuild (orphans); the
    other trees are kept whole. A loaded tree then does not hold its file's node entries twice
    (about 0.6 KiB per node)."""
    proj = doc.project
    if not isinstance(proj, dict):
        return doc
    built = {sel}
    stack = [root] if root is not None and len(checker.trees) > 1 else []  # (subtrees)
    while stack:
        n = stack.pop()
        if isinstance(n, SubTree) and n.tree_id in checker.tree_ids:
            built.add(checker.tree_ids[n.tree_id])
        stack.extend(n.children or ([n.child] if n.child is not None else []))

    def slim(i: int, t: Any) -> Any:
        info = checker.infos.get(i)
        if i not in built or info is None or not isinstance(t, dict) or \
                not isinstance(t.get("nodes"), dict):
            return t
        if len(info.reachable) == len(t["nodes"]):  # every entry was built: no orphans kept
            return {**t, "nodes": {}}
        rebuilt = set(info.reachable)
        return {**t, "nodes": {k: v for k, v in t["nodes"].items() if k not in rebuilt}}

    if doc.format.endswith(("project", "file")):
        raw = proj.get("trees")
        if not isinstance(raw, list):
            return doc
        new: Any = {**proj, "trees": [slim(i, t) for i, t in enumerate(raw)]}
    else:
        new = slim(0, proj)
    data = {**doc.data, "data": new} if doc.format == "editor .b3 file" else new
    return Document(data, doc.format, doc.file, doc.base, [], doc.warnings)


def _structure_checks(checker: _Checker, root: BaseNode, ptr: str,
                      subtrees: dict[str, frozenset] | None = None) -> None:
    # (the depth was checked before building: ``_too_big`` on the expanded reference graph)
    from b3py.core.decorators import Repeater, RepeatUntilFailure, RepeatUntilSuccess
    kinds: set = set()
    for info in checker.infos.values():
        kinds.update(info.classes.values())
    if kinds.isdisjoint((Repeater, RepeatUntilFailure, RepeatUntilSuccess)):
        return  # (only these loop for ever: no walk of a tree without one)
    for node, key, msg in loop_problems(root, checker.compat, subtrees):
        p = getattr(node, "_source_ptr", "") or ptr
        checker.col.error(f"{p}/properties/{key}", msg)


def validate(source: Any, names: Any = None, *, compat: str | None = None,
             declared: bool = False, file: str | None = None,
             max_nodes: int = DEFAULT_MAX_NODES, palette: Any = None
             ) -> tuple[list[Problem], list[Problem], str | None]:
    """Check a file without keeping the tree: (errors, warnings, format). Every tree of a
    project is checked and built. A Behavior3 v2 tree file is checked against its palette
    (``b3py.v2.open_tree``)."""
    try:
        doc = read_document(source, lenient=True, file=file)
    except V2TreeFile as e:
        if not isinstance(source, (str, os.PathLike)):  # a v2 tree needs its work folder
            return e.problems, [], "behavior3 v2 tree"
        from b3py import v2
        try:
            classes = _registry(names).v2_classes()  # (a class given is a palette entry)
            proj = v2.open_tree(source, palette, data=e.data, parse_warnings=e.parse_warnings,
                                max_nodes=max_nodes, nodes=classes or None, runtime=True)
        except LoadError as e2:
            return e2.problems, [], v2.FORMAT
        return proj.errors, proj.warnings, f"{v2.FORMAT} ({proj.tree.main.generation})"
    except LoadError as e:
        return e.problems, e.warnings, None
    if doc.format == "node list":
        return doc.problems, [], doc.format
    registry = _registry(names)
    checker = _Checker(doc, registry, compat == "behavior3js", declared)
    checker.col.errors.extend(doc.problems)
    if not checker.trees:
        checker.col.error(doc.base + "/trees", "the project has no trees")
    for i in range(len(checker.trees)):
        checker.check_tree(i)
    sizes = _expansion(checker)
    from b3py.base.limits import room_for
    room_for(2 * max((lv for _, lv in sizes.values()), default=0))
    for i, j in checker.cycles:
        info = checker.check_tree(i)
        tid = checker.trees[j].get("id")
        for key in info.reachable:
            cls = info.classes.get(key)
            if isinstance(cls, tuple) and cls[1] == tid:
                chain = " → ".join(repr(checker.trees[a].get("title")) for a in (i, j))
                checker.col.error(info.ptr + pointer("nodes", key) + "/name",
                                  f"subtree reference cycle: {chain} → …")
                break
    # each tree is built once, its subtree blocks unexpanded (the used trees are checked on
    # their own, dependencies first; their statuses feed the loop analysis): linear in the file
    # (only a tree some subtree block stands for needs its statuses: most are nobody's subtree)
    done: dict[str, frozenset] = {}
    used = {t for i in checker.tree_order for t, _ in checker.check_tree(i).refs}
    from b3py.core.analysis import statuses
    for i in checker.tree_order:
        before = len(checker.col.errors)
        if _too_big(checker, i, sizes, max_nodes):
            continue
        root = _Builder(checker, expand=False).build(i, "", (i,), "")
        if root is not None and len(checker.col.errors) == before:
            _structure_checks(checker, root, checker.tree_ptrs[i], done)
        tid = checker.trees[i].get("id")
        if root is not None and tid in used:
            done[tid] = statuses(root, compat == "behavior3js", None, done)
    errors = list(dict.fromkeys(checker.col.errors))
    warnings = list(dict.fromkeys(checker.col.warnings))
    return errors, warnings, doc.format


def read_node_list(source: Any) -> list[dict]:
    """The custom-node declarations of a node-list file (or of a tree/project's custom_nodes)."""
    doc = read_document(source)
    if doc.format == "node list":
        return list(doc.data)
    proj = doc.project
    out = list(proj.get("custom_nodes") or [])
    for t in proj.get("trees", []):
        out += t.get("custom_nodes") or []
    return out
