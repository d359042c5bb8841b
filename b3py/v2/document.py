"""Behavior3 v2 tree files: reading each generation, resolving subtrees and overrides, checking.

A v2 tree is one nested ``root`` per file; subtrees are other files, named by ``path`` relative to
the work folder, and a tree may patch nodes inside the subtrees it uses (``$override`` in
1.8.5–2.0, ``overrides`` in 2.1+, keyed by the nodes' stable ids ``$id`` / ``uuid``). Resolving
follows the VS Code editor: a subtree is read, its own subtrees resolved and patched by it, then
the including file's patches are applied, so the outermost patch wins; ``args`` merge key by
key, ``desc/input/output/debug/disabled`` replace.

Every problem is reported in one pass, each at the place it was made: the file (the subtree's
own file for its nodes; the patching file for a patched value) and a JSON pointer inside it.
"""

from __future__ import annotations

import copy
import difflib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from b3py.base.errors import LoadError, Problem, pointer, short_json
from b3py.base.limits import MAX_DEPTH
from b3py.v2 import expr as _expr
from b3py.v2.palette import NO_DEFAULT, ArgDef, NodeDef, Palette, valid_variable_name

FORMAT = "behavior3 v2 tree"
SCHEMAS = {"pre-1.8": "behavior3-v2-tree-1.8.schema.json",
           "1.8": "behavior3-v2-tree-1.8.schema.json",
           "1.8.5-2.0": "behavior3-v2-tree-2.0.schema.json",
           "2.1+": "behavior3-v2-tree-2.1.schema.json"}
PATCH_KEYS = ("desc", "input", "output", "args", "debug", "disabled")


def is_v2(data: Any) -> bool:
    """A v2 tree by shape: a nested ``root`` object, no classic ``nodes`` map."""
    return isinstance(data, dict) and isinstance(data.get("root"), dict) and "nodes" not in data


def generation(version: Any) -> str:
    """pre-1.8 (no version), 1.8 (1.8.0–1.8.4), 1.8.5-2.0, or 2.1+."""
    if not isinstance(version, str):
        return "pre-1.8"
    try:
        parts = tuple(int(x) for x in version.split(".")[:3])
    except ValueError:
        return "2.1+" if version[:1].isdigit() and version >= "2.1" else "pre-1.8"
    parts = parts + (0,) * (3 - len(parts))
    if parts < (1, 8, 0):
        return "pre-1.8"
    if parts < (1, 8, 5):
        return "1.8"
    if parts < (2, 1, 0):
        return "1.8.5-2.0"
    return "2.1+"


def stable_id(node: dict) -> str | None:
    v = node.get("uuid", node.get("$id"))
    return v if isinstance(v, str) else None


@dataclass
class TreeFile:
    """One v2 tree file as written, with its generation."""

    file: str
    path: Path | None
    data: dict
    generation: str
    warnings: list = field(default_factory=list)

    @property
    def overrides(self) -> tuple[str, dict]:
        """(key, patches): ``overrides`` (2.1+) or ``$override`` (1.8.5–2.0)."""
        for key in ("overrides", "$override"):
            if isinstance(self.data.get(key), dict):
                return key, self.data[key]
        return "overrides", {}

    @property
    def imports(self) -> list[str]:
        v = self.data.get("variables")
        if isinstance(v, dict):
            return [x for x in v.get("imports") or [] if isinstance(x, str)]
        return [x for x in self.data.get("import") or [] if isinstance(x, str)]

    @property
    def locals(self) -> list[str]:
        v = self.data.get("variables")
        decls = v.get("locals") if isinstance(v, dict) else self.data.get("vars")
        return [d["name"] for d in decls or [] if isinstance(d, dict) and isinstance(d.get("name"), str)]


def parse_tree(data: Any, file: str, path: Path | None = None) -> TreeFile:
    """A parsed v2 tree file, schema-checked for its generation; LoadError with every
    schema problem."""
    if not is_v2(data):
        raise LoadError([Problem(file, "", "not a Behavior3 v2 tree: expected {name, root: {name, "
                                 f"children: [...]}}, ...}}, got {short_json(data)}")])
    gen = generation(data.get("version"))
    probs = _schema_problems(data, gen, file)
    if probs:
        raise LoadError(probs)
    return TreeFile(file, path, data, gen)


def _schema_problems(data: dict, gen: str, file: str) -> list[Problem]:
    """The file against its generation's schema, one node at a time (iteratively, so a deeply
    nested file cannot exhaust the stack; each node shape is validated once)."""
    from b3py.base import schemas
    name = SCHEMAS[gen]
    shallow = dict(data)
    shallow["root"] = {"name": "-"}
    probs = list(schemas.check(shallow, name, file))
    nodes_ck = schemas._NodeChecker(schemas.schema(name)["$id"] + "#/$defs/node")
    stack = [(data["root"], "/root", 1)]
    while stack:
        n, ptr, depth = stack.pop()
        if depth > MAX_DEPTH:
            probs.append(Problem(file, ptr, f"the tree nests deeper than {MAX_DEPTH:,} levels; "
                                 "b3py reads at most that"))
            break
        kids = n.get("children") if isinstance(n, dict) else None
        flat = dict(n) if isinstance(n, dict) else n
        if isinstance(kids, list):
            flat["children"] = [{"name": "-"}] * bool(kids)  # the children: checked each
            stack.extend((c, f"{ptr}/children/{i}", depth + 1)
                         for i, c in reversed(list(enumerate(kids))))
        probs += nodes_ck.check(flat, file, ptr)
    return probs


def read_tree(path: str | Path, shown: str | None = None, data: Any = None,
              parse_warnings: list | None = None) -> TreeFile:
    """A v2 tree file; ``data``: its parse when the caller has it already (not read again)."""
    from b3py.base.jsonfile import read_source
    warnings: list = list(parse_warnings or [])
    name = str(path)
    if data is None:
        data, name = read_source(str(path), warnings)
    tf = parse_tree(data, shown or name, Path(path))
    tf.warnings = warnings
    return tf


# ---- resolving subtrees -------------------------------------------------------------------
@dataclass
class Node:
    """A node of the resolved tree, with where each part of it was written."""

    data: dict  # id, name, desc, args, input, output, debug, disabled, path, uuid/$id
    children: list[Node]
    file: str  # the file that holds the node
    ptr: str  # its place in that file
    arg_src: dict[str, tuple[str, str]] = field(default_factory=dict)  # arg -> (file, ptr)
    subtree: str | None = None  # the subtree file it was replaced by

    def walk(self) -> list[Node]:
        out, stack = [], [self]
        while stack:
            n = stack.pop()
            out.append(n)
            stack.extend(reversed(n.children))
        return out

    @property
    def name(self) -> str:
        return self.data.get("name", "")


@dataclass
class Resolved:
    """A tree with its subtrees inlined and patched; every file it read."""

    main: TreeFile
    root: Node
    workdir: Path
    files: dict[str, TreeFile]
    problems: list[Problem]
    warnings: list[Problem]


def _inside(workdir: Path, target: Path) -> bool:
    try:
        target.resolve().relative_to(workdir.resolve())
        return True
    except ValueError:
        return False


def _shown(p: Path) -> str:
    """A path as messages show it: relative to the current folder when inside it."""
    rel = os.path.relpath(p, Path.cwd())
    return rel if not rel.startswith("..") else str(p)


def _place(workdir: Path, sub: str, memo: dict) -> tuple[Path, str, bool, bool]:
    """(path, resolved key, a .json inside the work folder, is a file) of a relative path a
    tree names, looked up once per resolve (resolving a path costs a system call per part)."""
    got = memo.get(sub)
    if got is None:
        target = workdir / sub
        key = str(target.resolve())
        ok = sub.endswith(".json") and not os.path.isabs(sub) and _inside(workdir, target)
        got = memo[sub] = (target, key, ok, ok and target.is_file())
    return got


def _subtree_target(raw: dict, is_root: bool, workdir: Path) -> Path | None:
    """The file a subtree reference names (None: the node is no subtree reference, or one
    that already carries its children, i.e. build output)."""
    sub = raw.get("path")
    if isinstance(sub, str) and sub and not is_root and not raw.get("children"):
        return workdir / sub
    return None


def _expanded_size(tf: TreeFile, workdir: Path, cache: dict[str, TreeFile], limit: int,
                   places: dict) -> tuple[int, str, str]:
    """(nodes once every subtree is inlined, file, pointer of the reference past which the
    count first passes ``limit``) without inlining anything: each file is counted once and its
    count reused (30 files each using the next one twice are 30 counts, not 2^30 nodes).
    Unreadable files and cycles count as one node here; ``resolve`` reports them."""
    sizes: dict[str, int] = {}
    worst = ["", ""]

    def count(tfile: TreeFile, key: str, stack: tuple[str, ...]) -> int:
        if key in sizes:
            return sizes[key]
        total = 0
        todo = [(tfile.data.get("root"), "/root", True)]
        while todo:
            raw, ptr, is_root = todo.pop()
            if not isinstance(raw, dict):
                continue
            target = _subtree_target(raw, is_root, workdir)
            if target is not None:
                target, k, _, is_file = _place(workdir, raw["path"], places)
                n = 1
                if is_file and k not in stack:
                    st = cache.get(k)
                    if st is None:
                        try:
                            st = cache[k] = read_tree(target, _shown(target))
                        except LoadError:
                            st = None
                    if st is not None:
                        n = count(st, k, (*stack, k))
                total += n
                if total > limit and not worst[0] and len(stack) == 1:
                    worst[:] = [tfile.file, f"{ptr}/path"]
                continue
            total += 1
            kids = raw.get("children")
            if isinstance(kids, list):
                todo.extend(reversed([(c, f"{ptr}/children/{i}", False)
                                      for i, c in enumerate(kids)]))  # (in document order)
        sizes[key] = total
        return total

    key = str(tf.path.resolve()) if tf.path else tf.file
    return count(tf, key, (key,)), worst[0], worst[1]


def resolve(tf: TreeFile, workdir: Path, max_nodes: int | None = None) -> Resolved:
    """Inline every subtree of ``tf`` (paths relative to ``workdir`` and inside it), apply the
    overrides innermost first; problems (missing files, cycles, bad files, unknown override
    targets) are collected, not raised. A tree whose subtrees would expand past ``max_nodes``
    (default: the classic limit, 1,000,000) is an error, counted before anything is inlined;
    its subtrees are then left out."""
    from b3py.base.limits import DEFAULT_MAX_NODES
    probs: list[Problem] = []
    warns: list[Problem] = []
    files: dict[str, TreeFile] = {tf.file: tf}
    cache: dict[str, TreeFile] = {}
    limit = DEFAULT_MAX_NODES if max_nodes is None else max_nodes
    places: dict = {}
    size, where_file, where_ptr = _expanded_size(tf, workdir, cache, limit, places)
    expand = size <= limit
    if not expand:
        probs.append(Problem(where_file or tf.file, where_ptr or "/root",
                             f"with its subtrees expanded the tree would have {size:,} nodes, over "
                             f"the limit of {limit:,}: b3py refuses to build it (raise it with "
                             "max_nodes=, or --max-nodes)"))

    shown = _shown

    def load(tfile: TreeFile, stack: tuple[str, ...], start: int = 1) -> Node:
        def visit(raw: dict, ptr: str, is_root: bool, depth: int) -> Node:
            data = {k: copy.deepcopy(v) for k, v in raw.items() if k != "children"}
            node = Node(data, [], tfile.file, ptr,
                        {k: (tfile.file, f"{ptr}/args/{pointer(k)[1:]}")
                         for k in (raw.get("args") or {})} if isinstance(raw.get("args"), dict)
                        else {})
            if depth > MAX_DEPTH:  # a subtree chain: each file is shallow, together too deep
                probs.append(Problem(tfile.file, ptr, f"with its subtrees the tree nests deeper "
                                     f"than {MAX_DEPTH:,} levels; b3py reads at most that"))
                return Node(data, [], tfile.file, ptr)
            sub = raw.get("path")
            # a subtree reference; one that already carries its children is build output
            target = _subtree_target(raw, is_root, workdir)
            if target is not None:
                node.children = []
                if not expand:
                    return node
                where = f"{ptr}/path"
                target, key, inside, is_file = _place(workdir, sub, places)
                if not inside:
                    probs.append(Problem(tfile.file, where, f"subtree path {sub!r} must be a .json "
                                         f"file inside the work folder {shown(workdir)}"))
                    return node
                if key in stack:
                    chain = " → ".join(Path(s).name for s in (*stack, key))
                    probs.append(Problem(tfile.file, where, f"subtree cycle: {chain}"))
                    return node
                if not is_file:
                    probs.append(Problem(tfile.file, where, f"subtree file {shown(target)} does "
                                         "not exist"))
                    return node
                try:
                    st = files.get(key) or cache.get(key) or read_tree(target, shown(target))
                except LoadError as e:
                    probs.extend(e.problems)
                    return node
                files[key] = st
                inner = load(st, (*stack, key), depth)
                _apply(inner, tfile, probs, warns)
                node.subtree = st.file
                for k in ("name", "desc", "args", "input", "output"):
                    if k in inner.data:
                        node.data[k] = inner.data[k]
                    else:
                        node.data.pop(k, None)
                node.arg_src = inner.arg_src
                node.children = inner.children
                return node
            for i, c in enumerate(raw.get("children") or []):
                if isinstance(c, dict):
                    node.children.append(visit(c, f"{ptr}/children/{i}", False, depth + 1))
            return node

        return visit(tfile.data["root"], "/root", True, start)

    from b3py.base.limits import room_for
    room_for(MAX_DEPTH)  # visit and load recurse once per level (2,000 at most)
    root = load(tf, (str(tf.path.resolve()) if tf.path else tf.file,))
    return Resolved(tf, root, workdir, files, probs, warns)


def _apply(sub: Node, tfile: TreeFile, probs: list, warns: list) -> None:
    """Patch the nodes of a resolved subtree with ``tfile``'s overrides (its outer patches come
    later and win)."""
    key, patches = tfile.overrides
    if not patches:
        return
    by_id = {stable_id(n.data): n for n in sub.walk() if stable_id(n.data)}
    for sid, patch in patches.items():
        n = by_id.get(sid)
        if n is None or not isinstance(patch, dict):
            continue
        base = pointer(key, sid)
        for k, v in patch.items():
            if k == "args" and isinstance(v, dict):
                args = n.data.setdefault("args", {})
                if not isinstance(args, dict):
                    n.data["args"] = args = {}
                for ak, av in v.items():
                    args[ak] = copy.deepcopy(av)
                    n.arg_src[ak] = (tfile.file, f"{base}/args/{pointer(ak)[1:]}")
            elif k in PATCH_KEYS:
                n.data[k] = copy.deepcopy(v)


def _raw_ids(tf: TreeFile) -> set:
    out, stack = set(), [tf.data.get("root")]
    while stack:
        n = stack.pop()
        if isinstance(n, dict):
            out.add(stable_id(n))
            stack.extend(n.get("children") or [])
    return out


def unknown_override_targets(res: Resolved) -> list[Problem]:
    """Override keys that name no node of another file the tree uses (a stale patch)."""
    out = []
    ids = {key: _raw_ids(tf) for key, tf in res.files.items()}
    for key, tf in res.files.items():
        okey, patches = tf.overrides
        others = set().union(*(v for k, v in ids.items() if k != key)) if len(ids) > 1 else set()
        for sid in patches:
            if sid not in others:
                out.append(Problem(tf.file, pointer(okey, sid), f"this override names node "
                                   f"{sid!r}, which no subtree of the tree has: it changes "
                                   "nothing", "warning"))
    return out


# ---- checking -----------------------------------------------------------------------------
@dataclass
class Context:
    palette: Palette | None
    groups: set | None  # the tree's enabled groups (None: the tree enables none)
    variables: set | None  # declared variables (None: the tree declares and imports none)
    check_expr: bool
    #: the node classes the tree will run with (name -> class): the children a class takes,
    #: where the palette does not say (a palette entry of Listen without ``children``)
    classes: dict | None = None


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and float(v).is_integer()


def _arg_value_problem(arg: ArgDef, v: Any) -> str | None:
    t = arg.type
    if t == "float":
        ok = (isinstance(v, (int, float)) and not isinstance(v, bool)) or \
            (v is None and arg.optional)
        return None if ok else "expected a number"
    if t == "int":
        return None if _is_int(v) or (v is None and arg.optional) else "expected an integer"
    if t in ("string", "expr"):
        ok = (isinstance(v, str) and v != "") or (v in (None, "") and arg.optional)
        what = "a non-empty string" if t == "string" else "an expression (a non-empty string)"
        return None if ok else f"expected {what}"
    if t == "json":
        return None if (v is not None and v != "") or arg.optional else "expected a value"
    if t == "bool":
        return None if isinstance(v, bool) or v is None else "expected true or false"
    return f"unknown argument type {arg.spelled!r}"


def rule_known(n: Node, d: NodeDef | None, ctx: Context) -> list[Problem]:
    if d is not None or ctx.palette is None:
        return []
    names = list(ctx.palette.defs)
    close = difflib.get_close_matches(n.name, names, n=2, cutoff=0.6)
    return [Problem(n.file, n.ptr + "/name", f"undefined node {n.name!r}" +
                    (f"; did you mean {' or '.join(map(repr, close))}?" if close else "") +
                    f" (the palette {ctx.palette.file} has {len(names)} nodes)",
                    group="unknown node name", subject=n.name)]


def rule_group(n: Node, d: NodeDef | None, ctx: Context) -> list[Problem]:
    if d is None or not d.group or (ctx.groups and any(g in ctx.groups for g in d.group)):
        return []
    return [Problem(n.file, n.ptr + "/name", f"{n.name} belongs to group(s) "
                    f"{', '.join(d.group)}, which this tree does not enable (its group: "
                    f"{', '.join(sorted(ctx.groups or [])) or 'none'})")]


def rule_children(n: Node, d: NodeDef | None, ctx: Context) -> list[Problem]:
    if (d is None or d.children is None) and ctx.classes:  # (the class says, as it will run)
        return _class_children(n, ctx.classes.get(n.name))
    if d is None or d.children is None or d.children == -1:
        return []
    count = sum(1 for c in n.children if not c.data.get("disabled"))
    if count == d.children:
        return []
    where = n.ptr + ("/path" if n.subtree else "/children")
    return [Problem(n.file, where, f"{n.name} takes {d.children} "
                    f"child{'ren' if d.children != 1 else ''}, got {count}")]


def rule_args(n: Node, d: NodeDef | None, ctx: Context) -> list[Problem]:
    if d is None:
        return []
    probs = []
    args = n.data.get("args") if isinstance(n.data.get("args"), dict) else {}
    inputs = n.data.get("input") if isinstance(n.data.get("input"), list) else []

    def at(key: str) -> tuple[str, str]:
        return n.arg_src.get(key, (n.file, f"{n.ptr}/args/{pointer(key)[1:]}"))

    known = {a.name for a in d.args}
    for a in d.args:
        v = args.get(a.name)
        if v is None and a.default is not NO_DEFAULT:
            v = a.default
        file, where = at(a.name)
        label = f"{n.name}.{a.name} ({a.spelled})"
        if a.array:
            if not isinstance(v, list) or not v:
                if not a.optional:
                    probs.append(Problem(file, where, f"{label}: expected a non-empty array, got "
                                         f"{short_json(v)}"))
                values = v if isinstance(v, list) else []
            else:
                values = v
            for j, x in enumerate(values):
                why = _arg_value_problem(a, x)
                if why:
                    probs.append(Problem(file, f"{where}/{j}", f"{label}: {why}, got "
                                         f"{short_json(x)}"))
        else:
            values = [v]
            why = _arg_value_problem(a, v)
            if why:
                probs.append(Problem(file, where, f"{label}: {why}, got {short_json(v)}"))
        allowed = a.allowed(args)
        if allowed is not None:
            for x in values:
                if x is None and a.optional:
                    continue
                if x not in allowed:
                    probs.append(Problem(file, where, f"{label}: {short_json(x)} is not one of "
                                         f"its options ({', '.join(map(short_json, allowed))})"))
        if a.type == "expr":
            # (checked as it will run: b3py's own node classes compile their expressions when
            # the node is made, and refuse a bad one, whatever the workspace's checkExpr says)
            cls = ctx.classes.get(n.name) if ctx.classes else None
            fatal = ctx.check_expr or (cls is not None and cls.__module__.startswith("b3py."))
            for j, x in enumerate(values):
                if isinstance(x, str) and x:
                    why = _expr.dry_run(x)
                    if why:
                        probs.append(Problem(file, where + (f"/{j}" if a.array else ""),
                                             f"{label}: {why}",
                                             "error" if fatal else "warning"))
                    if ctx.variables is not None:
                        for name in _expr.variables(x):
                            if name not in ctx.variables:
                                probs.append(Problem(file, where, f"{label}: the expression "
                                                     f"reads {name!r}, which the tree does not "
                                                     "declare (vars/variables or an import)"))
        if a.oneof is not None:
            idx = next((i for i, s in enumerate(d.input) if d.slot_name(s).startswith(a.oneof)),
                       -1)
            slot = inputs[idx] if 0 <= idx < len(inputs) else ""
            has_arg = not (v is None or v == "" or (a.array and isinstance(v, list) and not v))
            has_in = bool(slot)
            if has_arg == has_in:
                probs.append(Problem(file, where, f"{label}: give either this argument or the input "
                                     f"{a.oneof!r}, exactly one of them" +
                                     (f" (both are set: input {slot!r})" if has_arg else
                                      " (neither is set)")))
    for k in args:
        if k not in known:
            file, where = at(k)
            probs.append(Problem(file, where, f"{n.name} has no argument {k!r}: nothing reads it"
                                 f" (its arguments: {', '.join(sorted(known)) or 'none'})",
                                 "warning"))
    return probs


def _slots(n: Node, d: NodeDef, kind: str, ctx: Context) -> list[Problem]:
    slots = d.input if kind == "input" else d.output
    given = n.data.get(kind) if isinstance(n.data.get(kind), list) else []
    probs = []
    where = f"{n.ptr}/{kind}"
    for i in range(len(slots)):
        v = given[i] if i < len(given) else ""
        if not v and not d.slot_optional(slots, i) and not (i == len(slots) - 1 and
                                                              d.variadic(slots)):
            probs.append(Problem(n.file, where, f"{n.name}: the {kind} {d.slot_name(slots[i])!r} "
                                 f"(slot {i}) is required"))
    variadic = d.variadic(slots)
    for i, v in enumerate(given):
        if not isinstance(v, str):
            probs.append(Problem(n.file, f"{where}/{i}", f"expected a variable name, got "
                                 f"{short_json(v)}"))
            continue
        if v and not valid_variable_name(v):
            keyword = bool(re.fullmatch(r"[a-zA-Z_$][a-zA-Z_$0-9]*", v))
            # (a JavaScript keyword such as `in`: both editors build the tree, and a blackboard
            # key of that name works; an expression cannot read it, so it is worth a warning)
            probs.append(Problem(n.file, f"{where}/{i}", f"{v!r} is a JavaScript keyword: an "
                                 "expression cannot name this variable (the editors build it)",
                                 "warning") if keyword else
                         Problem(n.file, f"{where}/{i}", f"{v!r} is not a valid variable name "
                                 "(a letter, _ or $, then letters, digits, _ or $)"))
        elif v and ctx.variables is not None and v not in ctx.variables:
            probs.append(Problem(n.file, f"{where}/{i}", f"{kind} variable {v!r} is not declared "
                                 "(vars/variables or an import)"))
        if i >= len(slots) and not variadic and v:
            probs.append(Problem(n.file, f"{where}/{i}", f"{n.name} has {len(slots)} {kind} "
                                 f"slot(s); {v!r} is not read (the build drops it)", "warning"))
    return probs


def rule_slots(n: Node, d: NodeDef | None, ctx: Context) -> list[Problem]:
    if d is None:
        return []
    return _slots(n, d, "input", ctx) + _slots(n, d, "output", ctx)


def _class_children(n: Node, cls: Any) -> list[Problem]:
    """The children a node class takes, checked as 1.3.0 checks them when it makes the node:
    fewer is an error (it throws), more or any for a leaf a warning (it runs the first)."""
    want = getattr(cls, "children", None)
    if want is None or want == -1:
        return []
    count = sum(1 for c in n.children if not c.data.get("disabled"))
    where = n.ptr + ("/path" if n.subtree else "/children")
    if count < want:
        return [Problem(n.file, where, f"{n.name} takes {want} child{'ren' if want != 1 else ''}"
                        f", got {count}")]
    if count > want:
        return [Problem(n.file, where, f"{n.name} takes {want} child{'ren' if want != 1 else ''}"
                        f", got {count}: " + ("they are not run" if want == 0 else
                                              f"only the first {want} run" if want > 1 else
                                              "only the first runs"), "warning")]
    return []


RULES = (rule_known, rule_group, rule_children, rule_args, rule_slots)


def _import_entries(tf: TreeFile) -> list[tuple[str, str]]:
    """(path, pointer) of each file ``tf`` imports variables from."""
    v = tf.data.get("variables")
    key, raw = (("/variables/imports", v.get("imports")) if isinstance(v, dict)
                else ("/import", tf.data.get("import")))
    return [(x, f"{key}/{i}") for i, x in enumerate(raw or []) if isinstance(x, str)] \
        if isinstance(raw, list) else []


def declared_variables(res: Resolved) -> tuple[set | None, list[Problem]]:
    """The variables a tree may use: its own, those of the files it imports (transitively) and
    of its subtrees; None when it declares and imports none (then nothing is checked). With the
    problems of the imports: an error for one outside the work folder (absolute, ``..``, or a
    symlink leading out), a warning for a missing or unreadable one. Each file is read once,
    however many entries name it."""
    names: set = set()
    any_decl = False
    probs: list[Problem] = []
    seen: set = set()
    places: dict = {}
    todo = [res.main, *[f for f in res.files.values() if f is not res.main]]
    queued = {str(tf.path.resolve()) if tf.path else tf.file for tf in todo}
    while todo:
        tf = todo.pop()
        key = str(tf.path.resolve()) if tf.path else tf.file
        if key in seen:
            continue
        seen.add(key)
        if tf.locals or tf.imports:
            any_decl = True
        names.update(tf.locals)
        for imp, ptr in _import_entries(tf):
            target, k, inside, is_file = _place(res.workdir, imp, places)
            if not inside:
                probs.append(Problem(tf.file, ptr, f"variable import {imp!r} must be a .json file "
                                     f"inside the work folder {_shown(res.workdir)}: it is not read"))
                continue
            if k in queued:
                continue
            queued.add(k)
            if not is_file:
                probs.append(Problem(tf.file, ptr, f"variable import {_shown(target)} does not "
                                     "exist: its variables are not declared", "warning"))
                continue
            try:
                todo.append(read_tree(target, _shown(target)))
            except LoadError as e:
                probs.append(Problem(tf.file, ptr, f"variable import {_shown(target)} cannot be "
                                     f"read ({e.problems[0].message if e.problems else e}): its "
                                     "variables are not declared", "warning"))
    return (names if any_decl else None), probs


def check(res: Resolved, palette: Palette | None, check_expr: bool = False,
          classes: dict | None = None) -> list[Problem]:
    """Every problem of a resolved tree against the palette, in one pass (errors and warnings);
    ``classes``: the node classes it will run with (name -> class)."""
    groups = res.main.data.get("group")
    variables, import_problems = declared_variables(res)
    ctx = Context(palette, set(groups) if isinstance(groups, list) and groups else None,
                  variables, check_expr, classes)
    out = list(res.problems) + list(res.warnings) + import_problems + unknown_override_targets(res)
    for tf in res.files.values():
        out += tf.warnings
    for n in res.root.walk():
        d = palette.defs.get(n.name) if palette else None
        for rule in RULES:
            out += rule(n, d, ctx)
    return list(dict.fromkeys(out))
