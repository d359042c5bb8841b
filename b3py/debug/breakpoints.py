"""Breakpoint files (``--breakpoints FILE``, ``schemas/breakpoints.schema.json``): read before
the run starts, so no breakpoint races the first tick. Every problem is reported in one pass,
each with its place in the file; a node is named by its id, or by its title where no other node
has it."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

from b3py.base.errors import ConfigError, Problem, pointer
from b3py.debug.engine import Breakpoint, DebugError, title_of


def _resolve(ref: str, nodes: dict, where: str, problems: list[Problem], file: str) -> str | None:
    if ref in nodes:
        return ref
    same = [i for i, n in nodes.items() if title_of(n) == ref]
    if len(same) == 1:
        return same[0]
    if same:
        problems.append(Problem(file, where, f"{ref!r} is the title of {len(same)} nodes "
                                f"({', '.join(same[:5])}): name one by its id"))
        return None
    titles = sorted({title_of(n) for n in nodes.values()} | set(nodes))
    near = difflib.get_close_matches(ref, titles, n=3)
    problems.append(Problem(file, where, f"no node with the id or title {ref!r}" +
                            (f" (did you mean {', '.join(repr(x) for x in near)}?)" if near
                             else "")))
    return None


def _check(spec: dict, nodes: dict, where: str, file: str, problems: list[Problem]) -> dict:
    out = dict(spec)
    if "node" in spec:
        nid = _resolve(spec["node"], nodes, where + pointer("node"), problems, file)
        if nid is not None:
            out["node"] = nid
            if spec.get("explore") and not hasattr(nodes[nid], "decide"):
                problems.append(Problem(file, where + pointer("node"), f"{spec['node']!r} is "
                                        "not a learning node: only they explore"))
    if spec.get("status") and spec.get("when") == "before":
        problems.append(Problem(file, where + pointer("status"), "a status is known after the "
                                "node's work: give when: after (or leave when out)"))
    if spec.get("explore") and ("status" in spec or "when" in spec or "blackboard" in spec):
        problems.append(Problem(file, where, "explore: true pauses at a learning node's "
                                "decision: it takes node, agent and tick only"))
    cond = spec.get("blackboard")
    if isinstance(cond, dict):
        if "node" in spec:
            problems.append(Problem(file, where + pointer("node"), "a blackboard breakpoint is "
                                    "checked before every node's work: it takes no node (the "
                                    "key's own node goes inside blackboard)"))
        if cond.get("scope") == "node":
            if "node" not in cond:
                problems.append(Problem(file, where + pointer("blackboard"), "scope node needs "
                                        "the node whose key it is (blackboard.node)"))
            else:
                nid = _resolve(cond["node"], nodes, where + pointer("blackboard", "node"),
                               problems, file)
                if nid is not None:
                    out["blackboard"] = dict(cond, node=nid)
    return out


def check_breakpoint(spec: Any, nodes: dict, where: str = "", file: str = "breakpoint") -> dict:
    """One breakpoint (from the protocol) checked and its nodes resolved: DebugError if not."""
    from b3py.base import schemas
    doc = {"breakpoints": [spec]}
    probs = [Problem(file, where + p.pointer.removeprefix("/breakpoints/0"), p.message)
             for p in schemas.check(doc, "breakpoints.schema.json", file)]
    out = _check(spec, nodes, where, file, probs) if not probs else spec
    if probs:
        raise DebugError("; ".join(f"{p.pointer or '/'}: {p.message}" for p in probs))
    return out


def read(path: str | Path, nodes: dict) -> list[Breakpoint]:
    """The breakpoints of a file (JSON or YAML), checked against the schema and the tree's
    nodes (``nodes``: id -> node); ConfigError listing every problem."""
    from b3py.base import schemas
    from b3py.base.errors import LoadError
    from b3py.runs.experiment import read as read_yaml
    name = str(path)
    data, _warnings = read_yaml(path)  # (JSON is YAML: one safe reader for both)
    probs = list(schemas.check(data, "breakpoints.schema.json", name))
    out: list[dict] = []
    items = data.get("breakpoints") if isinstance(data, dict) else None
    if isinstance(items, list):  # the nodes of every breakpoint the schema passed, in one pass
        bad = {p.pointer.split("/")[2] for p in probs if p.pointer.startswith("/breakpoints/")}
        for i, spec in enumerate(items):
            if str(i) not in bad and isinstance(spec, dict):
                out.append(_check(spec, nodes, pointer("breakpoints", i), name, probs))
    if probs:
        raise LoadError(probs)
    return [Breakpoint(s) for s in out]


__all__ = ["read", "check_breakpoint", "ConfigError"]
