"""Q-table files: JSON, validated against ``schemas/qtable.schema.json`` and the live tree.

One document per tree, keyed by each learning node's id; a tree is a classic ``BehaviorTree``
or a Behavior3 v2 ``b3py.v2.runtime.Tree`` (the same format for both). States are canonical
JSON values (lists of scalars), actions are action names or child ids. Writes are atomic; NaN
and infinity are refused; a file that does not fit the tree is an error naming the node, never
a silent reset. Never pickled.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any

from b3py.base import schemas
from b3py.base.atomic import write_json
from b3py.base.errors import Problem, QTableError, hint, pointer
from b3py.core.node import SubTree
from b3py.learning.nodes import LearningAction, _Learner, learning_nodes, plain, state_key

FORMAT = "b3py-qtable"
VERSION = 1


# ---- classic and v2 trees, read alike --------------------------------------------------------
def _is_v2(tree: Any) -> bool:
    """A v2 runtime Tree, or a subclass of it? (Asked without importing the v2 runtime.)"""
    return any(k.__name__ == "Tree" and k.__module__ == "b3py.v2.runtime"
               for k in type(tree).__mro__)


def _nodes(tree: Any) -> list:
    """Every node, in tree order (classic and v2 trees both list theirs, depth first)."""
    return list(tree.nodes())


def _kids(n: Any, v2: bool) -> list:
    if v2:
        return list(n.kids)
    return list(n.children) or ([n.child] if n.child is not None else [])


def _learners(tree: Any) -> list:
    return [n for n in _nodes(tree) if isinstance(n, _Learner)] if _is_v2(tree) \
        else learning_nodes(tree)


def _tree_title(tree: Any) -> str:
    return tree.name if _is_v2(tree) else tree.title


def fingerprint(tree: Any) -> str:
    """A hash of the tree's structure: node ids, names and child order, and learning choices."""
    parts = []
    v2 = _is_v2(tree)
    for n in _nodes(tree):
        name = n.name if v2 else n.tree_id if isinstance(n, SubTree) else type(n).name
        entry: list = [n.id, name, [c.id for c in _kids(n, v2)]]
        if isinstance(n, _Learner):
            entry.append(list(n.choices))
        parts.append(entry)
    blob = json.dumps(parts, separators=(",", ":"), ensure_ascii=False)
    return "sha256:" + hashlib.sha256(blob.encode()).hexdigest()


def to_document(tree: Any, nodes_only: list | None = None, print_: str | None = None,
                cache: dict | None = None) -> dict:
    """The Q-table document of the tree's learning nodes (or of ``nodes_only``). For many
    documents of one tree (a batch of trials): ``print_``, the tree's ``fingerprint``; ``cache``,
    a dict kept between the calls for what does not change (each node's description, each
    state's plain form)."""
    nodes = {}
    v2 = _is_v2(tree)
    cache = {} if cache is None else cache
    shown = cache.setdefault("states", {})
    finite = math.isfinite
    for n in (_learners(tree) if nodes_only is None else nodes_only):
        for s, row in n.q.items():
            if not all(map(finite, row)):
                v = next(v for v in row if not finite(v))
                raise QTableError(f"{n!r}: Q-value {v} in state {plain(s)} is not finite; "
                                  "refusing to save it (the file on disk is unchanged)")
        about = cache.get(n)
        if about is None:
            kids = _kids(n, v2)
            about = cache[n] = (
                type(n).name,  # type: ignore[attr-defined]
                n.title,
                "actions" if (n.type == "Action" if v2 else isinstance(n, LearningAction))
                else "children",
                list(n.choices),
                [str(c.cfg.get("desc") or c.name) if v2 else c.title for c in kids]
                if kids else list(n.choices),
                # a v2 node's state: the variables of its input slots after the reward's
                n.in_names[1:] if v2 else list(n.state),
                n.hyperparameters())
        states = []
        for s, row in n.q.items():
            p = shown.get(s)
            if p is None:
                p = shown[s] = plain(s)
            states.append({"state": list(p), "q": list(row),
                           "n": list(n.n.get(s, [0] * len(row)))})
        name, title, kind, actions, labels, state_names, hyper = about
        nodes[n.id] = {"name": name, "title": title, "kind": kind, "actions": list(actions),
                       "labels": list(labels), "state_names": list(state_names),
                       "hyperparameters": dict(hyper), "decisions": n.decisions,
                       "states": states}
    return {"format": FORMAT, "version": VERSION,
            "tree": {"title": _tree_title(tree), "id": None if v2 else tree.file_id,
                     "fingerprint": print_ or fingerprint(tree)},
            "nodes": nodes}


def save(tree: Any, path: str | os.PathLike, nodes: list | None = None) -> None:
    """Write every learning node's table (or those of ``nodes``) atomically."""
    write_json(path, to_document(tree, nodes))


def read(path: str | os.PathLike) -> dict:
    """Read and schema-check a Q-table file (no tree needed)."""
    from b3py.base.errors import LoadError
    from b3py.base.jsonfile import read_source
    name = str(path)
    try:
        data, _ = read_source(Path(path))
    except LoadError as e:
        raise QTableError("; ".join(str(p) for p in e.problems)) from None
    probs = check(data, name)
    if probs:
        raise QTableError("\n".join(str(p) for p in probs))
    return data


def check(data: Any, name: str) -> list[Problem]:
    """Every problem of a parsed Q-table document (``read`` and ``b3py validate`` use this).
    The schema checks everything but the state entries; those (a million, in a big table) are
    checked by hand in one iterative pass: jsonschema costs ~80 µs a state and recurses."""
    return [*schemas.check(_without_states(data), "qtable.schema.json", name),
            *_state_problems(data, name)]


def _without_states(data: Any) -> Any:
    """The document with every node's states left out (``_state_problems`` checks them)."""
    if not isinstance(data, dict) or not isinstance(data.get("nodes"), dict):
        return data
    nodes = {nid: {**n, "states": []} if isinstance(n, dict) and isinstance(n.get("states"), list)
             else n for nid, n in data["nodes"].items()}
    return {**data, "nodes": nodes}


MAX_STATE_DEPTH = 16  # lists inside a state value (states are tuples of scalars)
FLOAT_MAX = 1.7976931348623157e308


def _number(v: Any) -> bool:
    """A finite 64-bit JSON number (not a bool)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    return abs(v) <= FLOAT_MAX and (not isinstance(v, float) or math.isfinite(v))


def _state_value(v: Any) -> str | None:
    """What is wrong with a state value (JSON scalars, lists of them, bounded nesting)."""
    stack = [(v, 0)]
    while stack:
        x, d = stack.pop()
        if isinstance(x, list):
            if d > MAX_STATE_DEPTH:
                return f"the state nests lists more than {MAX_STATE_DEPTH} deep"
            stack.extend((y, d + 1) for y in x)
        elif not (x is None or isinstance(x, (str, bool, int, float))):
            return f"expected JSON scalars or lists of them, got {type(x).__name__}"
    return None


def _fine(state: list, q: Any, n: Any, width: int | None) -> bool:
    """A plain entry: flat state of strings/ints/bools/None/finite floats, plain float or int
    Q-values and int counts, one each per action."""
    for x in state:
        t = type(x)
        if not (t is int or t is str or t is bool or x is None or
                (t is float and -FLOAT_MAX <= x <= FLOAT_MAX)):
            return False
    if type(q) is not list or type(n) is not list or len(q) != len(n):
        return False
    if width is not None and len(q) != width:
        return False
    for v in q:
        t = type(v)
        if not ((t is float or t is int) and -FLOAT_MAX <= v <= FLOAT_MAX):
            return False
    for v in n:
        if type(v) is not int or v < 0:
            return False
    return True


def _state_problems(data: Any, name: str) -> list[Problem]:
    """Every state entry of every node, in one pass: ``{state, q, n}`` with a state of JSON
    scalars, one finite Q-value and one visit count (an integer ≥ 0) per action."""
    probs: list[Problem] = []
    nodes = data.get("nodes") if isinstance(data, dict) else None
    if not isinstance(nodes, dict):
        return probs
    for nid, node in nodes.items():
        states = node.get("states") if isinstance(node, dict) else None
        if not isinstance(states, list):
            continue
        actions = node.get("actions")
        width = len(actions) if isinstance(actions, list) else None
        for i, st in enumerate(states):
            if (type(st) is dict and len(st) == 3 and type(st.get("state")) is list
                    and _fine(st["state"], st.get("q"), st.get("n"), width)):
                continue  # the common entry, checked without building anything
            where = pointer("nodes", nid, "states", i)
            if not isinstance(st, dict):
                probs.append(Problem(name, where, f"expected object, got {type(st).__name__}"))
                continue
            missing = [k for k in ("state", "q", "n") if k not in st]
            if missing:
                probs.append(Problem(name, where, "missing required key " +
                                     ", ".join(map(repr, missing))))
                continue
            s = st["state"]
            why = _state_value(s) if isinstance(s, list) else "expected a list of JSON scalars"
            if why:
                probs.append(Problem(name, where + "/state", why))
            for key in ("q", "n"):
                vals = st[key]
                if not isinstance(vals, list):
                    probs.append(Problem(name, f"{where}/{key}", "expected a list of numbers"))
                    continue
                for j, v in enumerate(vals):
                    if not _number(v):
                        probs.append(Problem(name, f"{where}/{key}/{j}", (
                            f"{str(v)[:20]}… is out of range: Q-values and counts must be "
                            "finite 64-bit numbers") if isinstance(v, (int, float)) and
                            not isinstance(v, bool) else f"expected a number, got {v!r}"[:80]))
                    elif key == "n" and (v < 0 or v != int(v)):
                        probs.append(Problem(name, f"{where}/n/{j}",
                                             f"a visit count is an integer ≥ 0, got {v}"))
                if width is not None and len(vals) != width:
                    probs.append(Problem(name, f"{where}/{key}",
                                         f"has {len(vals)} values for {width} actions"))
            if len(probs) > 100:
                return probs
    return probs

def load(tree: Any, path: str | os.PathLike, *, check_fingerprint: bool = True,
         nodes: list | None = None) -> None:
    """Load a file into the tree's learning nodes (or only into ``nodes``). All-or-nothing: on
    any mismatch nothing changes and a QTableError names each node and problem."""
    data = read(path)
    name = str(path)
    probs: list[str] = []
    fp = fingerprint(tree)
    if check_fingerprint and data["tree"]["fingerprint"] != fp:
        probs.append(f"{name}:/tree/fingerprint: the table belongs to another tree structure "
                     f"(file {data['tree']['fingerprint'][:19]}…, tree {fp[:19]}…); "
                     + hint("the tree was edited since the table was written: "
                            "b3py.qtable.rebind(path, tree) keeps the tables of the learning "
                            "nodes that did not change (or load with check_fingerprint=False)",
                            "the tree was edited since the table was written: `b3py qtable "
                            "rebind FILE --tree TREE` keeps the tables of the learning nodes "
                            "that did not change (or remove the file to start over)"))
    live = {n.id: n for n in (_learners(tree) if nodes is None else nodes)}
    staged = []
    for nid, entry in data["nodes"].items():
        where = f"{name}:{pointer('nodes', nid)}"
        node = live.get(nid)
        if node is None:
            probs.append(f"{where}: no learning node with this id in tree {_tree_title(tree)!r}")
            continue
        if list(node.choices) != entry["actions"]:
            probs.append(f"{where}/actions: node {node.title!r} has actions {list(node.choices)}, "
                         f"the file has {entry['actions']}")
            continue
        staged.append((node, entry))
    if probs:
        raise QTableError("\n".join(probs))
    for node, entry in staged:
        node.q = {state_key(st["state"]): [float(v) for v in st["q"]] for st in entry["states"]}
        node.n = {state_key(st["state"]): [int(v) for v in st["n"]] for st in entry["states"]}
        node.decisions = int(entry.get("decisions", 0))


def find_node(data: dict, path: Any, node: str) -> str:
    """The node id that ``node`` names in a Q-table document: an id, a unique id prefix, or a
    title. QTableError listing the nodes otherwise."""
    nodes = data["nodes"]
    if node in nodes:
        return node
    hits = [nid for nid in nodes if nid.startswith(node)]
    if not hits:
        hits = [nid for nid, e in nodes.items() if e.get("title") == node]
    if len(hits) == 1:
        return hits[0]
    listed = ", ".join(f"{nid} ({e.get('title')!r})" for nid, e in nodes.items())
    why = "is ambiguous" if hits else "matches no node id, id prefix or title"
    raise QTableError(f"{path}: --node {node!r} {why}; the file has {listed}")


def reset(path: str | os.PathLike, node: str | None = None) -> list[str]:
    """Empty the tables in a file (all nodes, or one by id, id prefix or title); atomic, mode
    kept. Returns the ids reset."""
    data = read(path)
    ids = list(data["nodes"]) if node is None else [find_node(data, path, node)]
    for nid in ids:
        data["nodes"][nid]["states"] = []
        data["nodes"][nid]["decisions"] = 0
    write_json(path, data)
    return ids


def rebind(path: str | os.PathLike, tree: Any) -> dict[str, list[str]]:
    """Make a Q-table file fit ``tree`` after the tree was edited: the tree's fingerprint, and
    for each of its learning nodes the file's table where a node of that id had the same
    actions, else an empty one; the file's nodes the tree no longer has are dropped. Atomic,
    mode kept. Returns the node ids {"kept": ..., "emptied": ..., "dropped": ...}."""
    data = read(path)
    old = data["nodes"]
    doc = to_document(tree)
    kept, emptied = [], []
    for nid, entry in doc["nodes"].items():
        was = old.get(nid)
        if was is not None and was["actions"] == entry["actions"]:
            entry["states"] = was["states"]
            entry["decisions"] = was.get("decisions", 0)
            kept.append(nid)
        else:
            entry["states"], entry["decisions"] = [], 0
            emptied.append(nid)
    write_json(path, doc)
    return {"kept": kept, "emptied": emptied, "dropped": [n for n in old if n not in doc["nodes"]]}


def state_label(entry: dict, state: list) -> str:
    """A state named by its variables: ``has_victim=true, has_fire=false``."""
    names = [n.split(".", 1)[-1] for n in entry.get("state_names") or []]
    vals = [json.dumps(v, ensure_ascii=False) for v in state]
    if len(names) == len(vals) and names:
        return ", ".join(f"{k}={v}" for k, v in zip(names, vals))
    return "(any)" if not vals else ", ".join(vals)


def node_label(nid: str, entry: dict) -> str:
    return f"{entry.get('title') or nid}  ({entry.get('name')}, id {nid[:8]}…)" if len(nid) > 12 \
        else f"{entry.get('title') or nid}  ({entry.get('name')}, id {nid})"


def resolve(tree: Any, name: Any, where: str = "/properties/qtable") -> Path | None:
    """A Q-table path named inside a tree file, confined to the tree file's folder (the current
    folder for a tree given as data): relative, no ``..`` out of it, no symlink leading out.
    QTableError (with the pointer ``where``) otherwise. The command line's ``--qtables`` is not
    confined: that is the user speaking, not the file."""
    if not isinstance(name, (str, os.PathLike)) or not str(name):
        return None
    src = tree.source.file if getattr(tree, "source", None) is not None else "<data>"
    base = Path.cwd() if src.startswith("<") else Path(src).resolve().parent
    shown = f"{src}:{where}"
    text = str(name)
    p = Path(text)
    if p.is_absolute() or text.startswith(("~", "\\")) or (len(text) > 1 and text[1] == ":"):
        raise QTableError(f"{shown}: {text!r} is an absolute path; a tree file may name only "
                          "files in its own folder (or give --qtables on the command line)")
    full = base / p
    real = Path(os.path.realpath(full))
    if not real.is_relative_to(Path(os.path.realpath(base))):
        why = "a symlink leads" if ".." not in p.parts else "it leads"
        raise QTableError(f"{shown}: {text!r} is outside the tree file's folder ({why} out of "
                          f"{base}); a tree file may name only files inside its own folder")
    return full


def files(tree: Any, default: str | os.PathLike | None = None) -> dict[Path, list]:
    """Which learning nodes live in which file: a node's own ``qtable`` property, else
    ``default``, else the tree's ``qtable`` property. Nodes with no file are left out."""
    tree_file = Path(default) if default else resolve(tree, tree.properties.get("qtable"))
    out: dict[Path, list] = {}
    for n in learning_nodes(tree):
        p = resolve(tree, n.qtable, getattr(n, "_source_ptr", "") + "/properties/qtable") \
            or tree_file
        if p is not None:
            out.setdefault(p, []).append(n)
    return out


def load_all(tree: Any, default: str | os.PathLike | None = None) -> list[Path]:
    """Load every existing file of ``files(tree, default)``; returns the files read. The tree's
    own file must match its fingerprint; a node's own file only its actions."""
    shared = Path(default) if default else resolve(tree, tree.properties.get("qtable"))
    read_ = []
    for p, nodes in files(tree, default).items():
        if p.exists():
            load(tree, p, nodes=nodes, check_fingerprint=p == shared)
            read_.append(p)
    return read_


def save_all(tree: Any, default: str | os.PathLike | None = None) -> list[Path]:
    """Save each file of ``files(tree, default)`` atomically; returns the files written."""
    out = []
    for p, nodes in files(tree, default).items():
        save(tree, p, nodes)
        out.append(p)
    return out


def attach(tree: Any, path: str | os.PathLike | None = None, *, save_at_exit: bool = True) -> None:
    """Load the tree's Q-table files that exist (``path``, or the tree's and nodes' qtable
    properties) and save them back when the process exits."""
    load_all(tree, path)
    if save_at_exit:
        atexit.register(save_all, tree, path)


def _value_key(v: Any) -> tuple:
    if v is None:
        return (0, 0)
    if isinstance(v, bool):
        return (1, int(v))
    if isinstance(v, (int, float)):
        return (2, v)
    if isinstance(v, str):
        return (3, v)
    return (4, json.dumps(v, sort_keys=True))


def state_order(state: list) -> tuple:
    """A sort key that puts states in the order a reader expects: numbers by value (2 before
    10), false before true, then text; the same order in ``show`` and ``diff``."""
    return tuple(_value_key(v) for v in state) if isinstance(state, list) else (_value_key(state),)


def greedy(entry: dict) -> list[tuple[list, str, list[float]]]:
    """(state, greedy action, Q-values) for each state of a node entry, in ``state_order``."""
    out = []
    for st in sorted(entry["states"], key=lambda st: state_order(st["state"])):
        q = st["q"]
        best = max(q) if q else 0
        out.append((st["state"], entry["actions"][q.index(best)] if q else "", q))
    return out
