"""What a trial's run and report are made of, shared by the trial loop (``trials``) and the
batch of trials (``batch_trials``)."""

from __future__ import annotations

import json
from typing import Any

from b3py.base.errors import TreeError
from b3py.classic.registry import Registry
from b3py.learning.nodes import labels, learning_nodes, plain
from b3py.runs import scenarios

ARMS = {"learning": 0, "random": 1}  #: an arm's part of its trials' seeds


def _registry(scn: scenarios.Scenario, nodes: tuple[str, ...] = ()) -> Registry:
    reg = Registry(scn.nodes())
    for spec in nodes:
        reg.add_module_attr(spec)
    return reg


def _measures(scn: Any, world: Any) -> dict[str, float]:
    got = scn.measures(world) or {}
    if not isinstance(got, dict) or not all(isinstance(k, str) and isinstance(v, (int, float))
                                            and not isinstance(v, bool) for k, v in got.items()):
        raise TreeError(f"{scn.name}.measures() must return {{name: number}}, got {got!r}")
    return {k: float(v) for k, v in got.items()}


def _policies(tree: Any, order: dict | None = None) -> dict[str, list[dict]]:
    """Each learning node's table as report rows, sorted by the state's JSON (``order``: a
    cache of each state's sort key and plain form, for many trials of one tree)."""
    out = {}
    nodes = learning_nodes(tree)
    order = {} if order is None else order

    def key(kv: tuple) -> str:
        k = order.get(kv[0])
        if k is None:
            p = plain(kv[0])
            k = order[kv[0]] = (json.dumps(p), p)
        return k[0]
    for n, label in zip(nodes, labels(nodes)):
        rows = []
        for s, q in sorted(n.q.items(), key=key):
            best = max(q)
            rows.append({"state": list(order[s][1]), "greedy": n.choices[q.index(best)],
                         "q": list(q)})
        out[label] = rows
    return out
