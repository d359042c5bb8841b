"""Building checked trees: the expanded size counted on the reference graph before anything is
built (``_expansion``, ``_too_big``), the node objects made and wired (``_Builder``), and the
project's tree picked (``_pick_tree``)."""

from __future__ import annotations

from b3py.base.errors import (
    B3Error,
    LoadError,
    Problem,
    hint,
    pointer,
)
from b3py.base.limits import max_depth
from b3py.classic.checks import _Checker
from b3py.core.node import BaseNode, SubTree
from b3py.core.status import COMPOSITE, DECORATOR


# ---- expanded size ----------------------------------------------------------------------
def _expansion(checker: _Checker) -> dict[int, tuple[int, int]]:
    """(nodes, levels) of every tree with its subtrees expanded, computed on the reference graph
    without building anything (iteratively: a 1,000-deep chain of subtrees is fine). A reference
    cycle counts as nothing here; the builder reports it."""
    local: dict[int, tuple[int, list[tuple[int, int]], int]] = {}
    for i in range(len(checker.trees)):
        info = checker.check_tree(i)  # (its walk from the root found the levels and blocks)
        refs = [(checker.tree_ids[t], d) for t, d in info.refs if t in checker.tree_ids]
        local[i] = (len(info.reachable), refs, info.deepest)
    out: dict[int, tuple[int, int]] = {}
    state: dict[int, int] = {}  # 1 on the path, 2 done
    checker.tree_order = []  # dependencies first
    checker.cycles = []  # (tree index, depth of the block, used tree index) closing a cycle
    for start in local:
        if start in state:
            continue
        state[start] = 1
        stack = [(start, iter(local[start][1]))]
        while stack:
            i, it = stack[-1]
            nxt = next(it, None)
            if nxt is not None:
                j = nxt[0]
                if state.get(j) is None:
                    state[j] = 1
                    stack.append((j, iter(local[j][1])))
                elif state[j] == 1:
                    checker.cycles.append((i, j))
                continue
            stack.pop()
            n, refs, deepest = local[i]
            for j, d in refs:
                if j in out:
                    n += out[j][0]
                    deepest = max(deepest, d + out[j][1])
            out[i] = (n, deepest)
            state[i] = 2
            checker.tree_order.append(i)
    return out


def _too_big(checker: _Checker, i: int, sizes: dict[int, tuple[int, int]], max_nodes: int
             ) -> bool:
    """Report (at the reference that crosses it) a tree over the node or depth limit."""
    n, levels = sizes.get(i, (0, 0))
    limit = max_depth()
    if n <= max_nodes and levels <= limit:
        return False
    info = checker.check_tree(i)
    total = 0
    for key in info.reachable:
        total += 1
        cls = info.classes.get(key)
        if isinstance(cls, tuple) and cls[1] in checker.tree_ids:
            j = checker.tree_ids[cls[1]]
            sub_n, sub_levels = sizes.get(j, (0, 0))
            total += sub_n
            ptr = info.ptr + pointer("nodes", key) + "/name"
            title = checker.trees[j].get("title") or cls[1]
            if total > max_nodes:
                checker.col.error(ptr, f"expanding subtree {title!r} here gives {n:,} nodes in "
                                  f"all (subtrees expanded), over the limit of {max_nodes:,}; "
                                  + hint("raise it with max_nodes=", "raise it with --max-nodes"))
                return True
            if sub_levels >= limit:
                checker.col.error(ptr, f"subtree {title!r} nests {sub_levels:,} levels deep "
                                  f"(subtrees expanded); b3py ticks at most {limit} levels")
                return True
    if levels > limit:
        checker.col.error(f"{info.ptr}/root", f"the tree is {levels:,} levels deep (subtrees "
                          f"expanded); b3py ticks at most {limit} levels")
        return True
    checker.col.error(f"{info.ptr}/root", f"the tree has {n:,} nodes, over the limit of "
                      f"{max_nodes:,}; " + hint("raise it with max_nodes=",
                                                "raise it with --max-nodes"))
    return True


# ---- building ---------------------------------------------------------------------------
class _Builder:
    def __init__(self, checker: _Checker, expand: bool = True):
        self.c = checker
        self.expand = expand  # False: subtree blocks get no child (validate checks each tree once)

    def build(self, i: int, prefix: str, active: tuple[int, ...], via: str) -> BaseNode | None:
        info = self.c.check_tree(i)
        if not info.reachable:
            return None
        # a tree with problems is built all the same (nodes with unknown names left out), so
        # that property problems of the other nodes are reported in the same pass
        nodes = info.spec["nodes"]
        made: dict[str, BaseNode] = {}

        def at(key: str) -> str:  # a node's pointer, made only for a message
            return info.ptr + pointer("nodes", key)

        keys_of: dict[type, frozenset] = {}  # a class's property keys
        compat, col, tree_ptr = self.c.compat, self.c.col, info.ptr
        for key in info.reachable:
            ns = nodes[key]
            cls = info.classes.get(key)
            if cls is None:  # unknown name or a bad entry: already reported
                continue
            nid = prefix + key  # (an "id" that differs from its key is an error already)
            title, description, display = ns.get("title"), ns.get("description"), \
                ns.get("display")
            if type(cls) is tuple:
                common = dict(id=nid, title=title or None, description=description or None,
                              display=display)
                j = self.c.tree_ids[cls[1]]
                if j in active and self.expand:
                    chain = " → ".join(repr(self.c.trees[a].get("title")) for a in (*active, j))
                    self.c.col.error(f"{at(key)}/name", f"subtree reference cycle: {chain}")
                    return None
                node: BaseNode = SubTree(tree_id=cls[1], **common)
                node.properties = dict(ns.get("properties") or {})
                node.child = self.build(j, nid + "/", (*active, j), at(key)) if self.expand else None
            else:
                props = ns.get("properties") or {}  # (the node copies what it is given)
                params = None if compat else ns.get("parameters")  # 0.1.x
                if params:
                    props = {**params, **props}
                declared = keys_of.get(cls)
                if declared is None:
                    declared = keys_of[cls] = frozenset(p.key for p in cls.props)
                for k in props:
                    if k not in declared:
                        where = "properties" if k in (ns.get("properties") or {}) else "parameters"
                        has = ", ".join(sorted(declared)) or "none"
                        self.c.col.warn(f"{at(key)}/{where}/{pointer(k)[1:]}",
                                        f"{ns['name']} has no property {k!r}: nothing reads it "
                                        f"(its properties: {has})", "undeclared property",
                                        f"{ns['name']}.{k}")
                try:
                    node = cls(properties=props, id=nid, title=title or None,
                               description=description or None, display=display)
                except B3Error:
                    raise
                except Exception as e:  # user constructors may fail in any way
                    self.c.col.error(at(key), f"constructing {cls.__name__} failed: "
                                     f"{type(e).__name__}: {e}")
                    continue
                for key2, msg in node._configure(compat):
                    col.error(f"{at(key)}/properties/{pointer(key2)[1:]}",
                              f"{ns['name']}.{key2}: {msg}")
            node._source_at = (tree_ptr, key) if tree_ptr else key  # (a tree file: its key)
            made[key] = node
        kids_of = info.kids
        for key in info.reachable:
            kk = kids_of.get(key)
            if not kk:
                continue  # a leaf: nothing to connect
            node = made.get(key)
            if node is None:
                continue
            kids = [made[k] for k in kk if k in made]
            if node.category == COMPOSITE:
                node.children = kids
            elif node.category == DECORATOR:
                node.child = kids[0] if kids else None
        return made.get(info.reachable[0])


def _pick_tree(checker: _Checker, tree: str | None) -> int:
    proj = checker.doc.project if isinstance(checker.doc.project, dict) else {}
    trees = checker.trees
    if tree is None:
        sel = proj.get("selectedTree") if len(trees) > 1 or "trees" in proj else None
        if isinstance(sel, str) and sel in checker.tree_ids:
            return checker.tree_ids[sel]
        return 0
    for i, t in enumerate(trees):
        if t.get("id") == tree:
            return i
    hits = [i for i, t in enumerate(trees) if t.get("title") == tree]
    if len(hits) == 1:
        return hits[0]
    names = [t.get("title") or t.get("id") for t in trees]
    why = "is ambiguous (several trees have that title)" if hits else "matches no tree"
    raise LoadError([Problem(checker.doc.file, checker.doc.base + "/trees",
                             f"tree {tree!r} {why}; the trees are: {', '.join(map(repr, names))}")])
