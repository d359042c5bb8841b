"""The checks of a classic tree file before anything is built, as small named rules, every
problem reported in one pass with its pointer. Node rules (``NODE_RULES``: the node's class,
with "did you mean"; its id; its links against its category; dangling and shared references;
0.1.x parameters in compat mode) run in one pass over the node entries; tree rules
(``TREE_RULES``: the root, no cycle, no orphan) once a tree's entries are through.
``_Checker`` holds the file-wide part (the trees of a project, the ``custom_nodes``
declarations and those a built-in shadows) and runs the rules tree by tree (``check_tree``;
``TreeInfo`` holds what they found, for the builder)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from b3py.base.errors import (
    _Collector,
    hint,
    pointer,
)
from b3py.classic.formats import Document, _clean_tree
from b3py.classic.registry import Registry
from b3py.core.status import CATEGORIES, COMPOSITE, DECORATOR


def _a(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word


# ---- checking one tree ------------------------------------------------------------------
@dataclass
class TreeInfo:
    """What checking a tree found: resolved classes, structure and problems."""

    spec: dict
    ptr: str  # pointer of the tree object
    classes: dict[str, Any] = field(default_factory=dict)  # key -> class or ("tree", id)
    kids: dict[str, list[str]] = field(default_factory=dict)
    reachable: list[str] = field(default_factory=list)
    ok: bool = True
    deepest: int = 0  # levels of the tree as reached from its root (subtrees not expanded)
    refs: list[tuple[str, int]] = field(default_factory=list)  # (subtree id, level) of its blocks


class _Checker:
    def __init__(self, doc: Document, registry: Registry, compat: bool, declared: bool,
                 draw: bool = False):
        self.doc = doc
        self.draw = draw  # unknown names become stand-ins shaped as the file says (show)
        self.col = _Collector(doc.file)
        self.col.warnings.extend(doc.warnings)
        self.registry = registry
        self.compat = compat
        proj = doc.project if isinstance(doc.project, dict) else {}
        if doc.format.endswith(("project", "file")):
            raw = proj.get("trees") if isinstance(proj.get("trees"), list) else []
            self.trees: list[dict] = [_clean_tree(t, not doc.problems) for t in raw]
        else:
            self.trees = [_clean_tree(proj, not doc.problems)]
        self.tree_ptrs = ([f"{doc.base}/trees/{i}" for i in range(len(self.trees))]
                          if doc.format.endswith(("project", "file")) else [""])
        self.tree_ids = {t.get("id"): i for i, t in enumerate(self.trees) if t.get("id")}
        custom = proj.get("custom_nodes") if isinstance(proj.get("custom_nodes"), list) else []
        entries = [(f"{doc.base}/custom_nodes/{j}", d) for j, d in enumerate(custom)]
        for t, tp in zip(self.trees, self.tree_ptrs):
            raw_cn = t.get("custom_nodes") or []
            entries += [(f"{tp}/custom_nodes/{j}", d) for j, d in enumerate(raw_cn)]
        self.declared = {}
        self.declared_ptr: dict[str, str] = {}
        for dp, d in entries:
            if isinstance(d, dict) and isinstance(d.get("name"), str):
                self.declared[d["name"]] = d
                self.declared_ptr.setdefault(d["name"], dp)
        self._shadowed_declarations()
        if declared or draw:
            self.registry = registry.copy()
            self.registry.add_stand_ins(self.declared.values())
        self.infos: dict[int, TreeInfo] = {}

    def _shadowed_declarations(self) -> None:
        """A custom_nodes declaration whose name is a b3py built-in: the built-in runs. Silent
        when the declaration is the built-in's own (same category, only its properties), as
        ``b3py nodes --format editor`` writes for the editor."""
        for name, d in self.declared.items():
            if not self.registry.is_builtin(name):
                continue
            cls = self.registry.get(name)
            dc = d.get("category") if isinstance(d.get("category"), str) else COMPOSITE
            dprops = d.get("properties") if isinstance(d.get("properties"), dict) else {}
            known = {p.key for p in cls.props}  # type: ignore[union-attr]
            extra = [k for k in dprops if k not in known]
            if dc == cls.category and not extra:  # type: ignore[union-attr]
                continue
            what = f"{_a(dc)}" + (f" with properties {', '.join(map(repr, extra))}" if extra else "")
            has = ", ".join(p.key for p in cls.props) or "none"  # type: ignore[union-attr]
            self.col.warn(f"{self.declared_ptr[name]}/name",
                          f"custom_nodes declares {name!r} as {what}, but {name!r} is b3py's "
                          f"built-in {cls.category} and the built-in runs (its properties: "  # type: ignore[union-attr]
                          f"{has}); rename the custom node, or register your class for it "
                          + hint("(names={" + repr(name) + ": YourClass})",
                                 "(--nodes module:attr)"),
                          "shadowed declaration", name)

    def check_tree(self, i: int) -> TreeInfo:
        """Run the rules on tree ``i`` (once: the result is kept): the node rules on every node
        entry in one pass, then the tree rules (``NODE_RULES``, ``TREE_RULES``)."""
        if i in self.infos:
            return self.infos[i]
        t = _TreeCheck(self, i)
        self.infos[i] = t.info
        n_before = len(self.col.errors)
        known: dict[str, tuple[Any, Any]] = {}  # name -> (class, category), found cleanly
        col, info, compat = self.col, t.info, self.compat
        for key, ns in t.nodes.items():
            name = ns["name"]
            hit = known.get(name)
            if hit is not None:
                cls, category = hit
                info.classes[key] = cls
            else:
                if ns.get("_bad"):  # its schema problem is reported; keep it for reachability
                    info.kids[key] = ()
                    continue
                said = len(col.errors) + len(col.warnings)
                cls, category = rule_node_class(t, key, ns, name)
                if cls is not None:
                    info.classes[key] = cls
                    if len(col.errors) + len(col.warnings) == said:
                        known[name] = (cls, category)
            if "id" in ns and ns["id"] != key:
                rule_id_is_its_key(t, key, ns)
            children = ns.get("children") or ()
            child = ns.get("child") or None  # behavior3js treats "" as no child
            if children or child is not None:  # (most entries are leaves: nothing to check)
                children, child = rule_links_fit_category(t, key, name, category, children,
                                                          child)
                info.kids[key] = rule_links_resolve(t, key, children, child)
            else:
                info.kids[key] = ()
            if compat and ns.get("parameters"):
                rule_compat_ignores_parameters(t, key, ns, name)
        for rule in TREE_RULES:
            rule(t)
        info.ok = len(self.col.errors) == n_before
        return info


class _TreeCheck:
    """One tree being checked: where it is, its node entries, what the rules have found."""

    def __init__(self, checker: _Checker, i: int):
        self.c = checker
        self.col = checker.col
        self.spec = checker.trees[i]
        self.ptr = checker.tree_ptrs[i]
        self.info = TreeInfo(self.spec, self.ptr)
        self.nodes: dict = self.spec.get("nodes") or {}
        self.parents: dict[str, tuple[str, int]] = {}
        self.root: str | None = None

    def at(self, key: str) -> str:  # a node's pointer, made only for a message
        return self.ptr + pointer("nodes", key)

    def ref_at(self, ref: tuple[str, int]) -> str:  # (parent key, child index or -1: child)
        return f"{self.at(ref[0])}/child" if ref[1] < 0 else f"{self.at(ref[0])}/children/{ref[1]}"


# ---- the rules -----------------------------------------------------------------------------
# Node rules run on one node entry (the checker's single pass calls each where it applies);
# tree rules run once a tree's entries are through. Each reports its problems with their
# pointers and returns what the next rules need.
def rule_node_class(t: _TreeCheck, key: str, ns: dict, name: str) -> tuple[Any, Any]:
    """The node's name is a registered class, a declared custom node with a class, or a tree
    of the project (a subtree block); "did you mean" otherwise. (class, category), or (None,
    None) when there is no class for it; each problem is reported at the entry."""
    c = t.c
    cls: Any = c.registry.get(name)
    if cls is None and name in c.tree_ids:
        cls = ("tree", name)
    if cls is None and c.draw and name:
        from b3py.classic.registry import stand_in
        shape = (COMPOSITE if ns.get("children") else
                 DECORATOR if ns.get("child") else "action")
        cls = stand_in(name, shape)
        c.registry._custom[name] = cls
        c.col.warn(f"{t.at(key)}/name", f"unknown node name {name!r} (neither registered "
                   f"nor declared in custom_nodes): drawn as {_a(shape)}, as the file "
                   "connects it", "unknown node name", name)
    if cls is None:
        hint_names = c.registry.suggest(name, [*c.declared, *c.tree_ids])
        msg = f"unknown node name {name!r}"
        if name in c.declared:
            d = c.declared[name]
            dc = d.get("category")
            dc = dc if isinstance(dc, str) and dc in CATEGORIES else COMPOSITE
            msg += (f": it is declared in custom_nodes as {_a(dc)} but no class is "
                    "registered for it; " + hint(
                        "pass names={" + repr(name) + ": YourClass}, or declared=True "
                        "for stand-ins", "register it with --nodes module:attr (or "
                        "--nodes ./file.py:attr; a scenario's own nodes with --scenario NAME), "
                        "or use --declared stand-ins"))
        elif hint_names:
            msg += "; did you mean " + " or ".join(repr(h) for h in hint_names) + "?"
        else:
            msg += "; register a class for it " + hint(
                "(names={" + repr(name) + ": YourClass})", "(--nodes module:attr)")
        c.col.error(f"{t.at(key)}/name", msg, "unknown node name", name)
    category = None if cls is None else ("tree" if isinstance(cls, tuple) else cls.category)
    d = c.declared.get(name)
    if d is not None and cls is not None and not isinstance(cls, tuple) and not cls.builtin:
        dc = d.get("category") or COMPOSITE
        if isinstance(dc, str) and dc in CATEGORIES and dc != category:
            c.col.error(f"{t.at(key)}/name", f"{name!r} is declared in custom_nodes as "
                        f"{_a(dc)}, but the registered class {cls.__name__} is "
                        f"{_a(category)}")
    return cls, category


def rule_id_is_its_key(t: _TreeCheck, key: str, ns: dict) -> None:
    """A node's ``id`` equals its key in ``nodes`` (children and root refer to keys)."""
    t.col.error(f"{t.at(key)}/id", f"id {ns['id']!r} differs from its key {key!r} in /nodes; "
                "children and root refer to nodes by key")


def rule_links_fit_category(t: _TreeCheck, key: str, name: str, category: Any,
                            children: Any, child: Any) -> tuple[Any, Any]:
    """Only composites have ``children``, only decorators a ``child``: (children, child) with
    what does not fit left out."""
    if children and category not in (COMPOSITE, None):
        t.col.error(f"{t.at(key)}/children", f"{name!r} is {_a(category)}: only composites have "
                    "children" + ("; use child" if category == DECORATOR else ""))
        children = []
    if child is not None and category not in (DECORATOR, None):
        t.col.error(f"{t.at(key)}/child", f"{name!r} is {_a(category)}: only decorators have a "
                    "child" + ("; use children" if category == COMPOSITE else ""))
        child = None
    return children, child


def rule_links_resolve(t: _TreeCheck, key: str, children: Any, child: Any) -> list[str]:
    """Each child names a node of the tree, and no node has two parents: the keys linked."""
    kid_keys = []
    nodes, parents, err = t.nodes, t.parents, t.col.error
    for j, c in enumerate(children if child is None else (*children, child)):
        if child is not None and j == len(children):
            j = -1
        if c not in nodes:
            err(t.ref_at((key, j)), f"no node with id {c!r} in {t.ptr}/nodes")
            continue
        if c in parents:
            err(t.ref_at((key, j)), f"node {c!r} has two parents: {t.ref_at(parents[c])} and "
                f"{t.ref_at((key, j))}; a node has one parent (give the second use its own node)")
            continue
        parents[c] = (key, j)
        kid_keys.append(c)
    return kid_keys


def rule_compat_ignores_parameters(t: _TreeCheck, key: str, ns: dict, name: str) -> None:
    """In compat mode, editor 0.1.x ``parameters`` are not read (as behavior3js 0.2.2)."""
    params = ns["parameters"]
    c = t.c
    lost = [k for k in params if k not in (ns.get("properties") or {})]
    if lost:
        c.col.warn(f"{t.at(key)}/parameters", "compat='behavior3js' ignores 0.1.x parameters "
                   f"as behavior3js 0.2.2 does: {', '.join(map(repr, lost))} not read "
                   "(the default mode reads them; `b3py upgrade` moves them to "
                   "properties)", "ignored 0.1.x parameter", name)


def rule_root(t: _TreeCheck) -> None:
    """The root names a node of the tree; a tree without one is a warning (it ticks ERROR)."""
    root = t.spec.get("root") or None
    if root is None:
        if t.nodes:
            t.col.warn(f"{t.ptr}/root", "the tree has no root (nothing is connected to the "
                       "editor's Root block): ticking it returns ERROR")
    elif root not in t.nodes:
        t.col.error(f"{t.ptr}/root", f"no node with id {root!r} in {t.ptr}/nodes")
        root = None
    t.root = root


def rule_no_cycle(t: _TreeCheck) -> None:
    """No node is its own ancestor (the cycle is named); walks the tree from the root once,
    iteratively (a deep tree cannot exhaust the stack), and notes what the builder needs: the
    nodes in walk order (preorder), the deepest level, the subtree blocks and their levels.

    ``rule_links_resolve`` gave every node one parent at most, so a walk from the root meets
    no node twice, except the root itself when a descendant names it as a child: the only
    cycle the walk can find, named by following the parents back up."""
    info, err = t.info, t.col.error
    order: list[str] = []
    classes, refs = info.classes, info.refs
    root = t.root
    if root is not None:
        kids_of = info.kids
        get = kids_of.get
        deepest = 1
        stack: list[tuple[str, int]] = [(root, 1)]
        pop, push, add = stack.pop, stack.extend, order.append
        while stack:
            k, level = pop()
            add(k)
            if level > deepest:
                deepest = level
            cls = classes.get(k)
            if type(cls) is tuple:
                refs.append((cls[1], level))
            kids = get(k)
            if kids:
                if root in kids:
                    ring = [k]
                    while ring[-1] != root:
                        ring.append(t.parents[ring[-1]][0])
                    ring = [root, *reversed(ring[:-1]), root]
                    err(t.ref_at(t.parents[root]), f"cycle: node {root!r} is its own ancestor ("
                        + " → ".join(repr(e) for e in ring) + ")")
                    kids = [c for c in kids if c != root]
                push([(c, level + 1) for c in reversed(kids)])
        info.deepest = deepest
    info.reachable = order


def rule_no_orphan(t: _TreeCheck) -> None:
    """A node the root does not reach is a warning (kept, never ticked)."""
    if len(t.info.reachable) == len(t.nodes):
        return
    seen = set(t.info.reachable)
    for k, ns in t.nodes.items():
        if k in seen:
            continue
        title = ns.get("title")
        label = f"{ns['name']!r} node" + (f" {title!r}" if title and title != ns["name"] else "")
        t.col.warn(t.ptr + pointer("nodes", k), f"{label} is not reachable from the root (an "
                   "orphan): it is kept but never ticked", "orphan node", ns["name"])


NODE_RULES = (rule_node_class, rule_id_is_its_key, rule_links_fit_category, rule_links_resolve,
              rule_compat_ignores_parameters)
TREE_RULES = (rule_root, rule_no_cycle, rule_no_orphan)
