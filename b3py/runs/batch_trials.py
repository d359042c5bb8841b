"""Every trial of an experiment as one batch (``b3py trials --batch``), trial for trial the
report the trial loop (``trials.run_trial``) gives.

Trial i of an arm is agent i of a ``BatchTree`` with ``learning="vectorised"``: its learning
nodes seeded as trial i's tree is (``SeedSequence(seed, spawn_key=(arm, i))``'s second child),
its world drawn from the first child's generator, in the scenario's vectorised world
(``Scenario.make_batch_world``). Trials share nothing (each its own world, Q-tables and
generators), so running them side by side changes no decision, draw or Q-value; the test
``tests/test_batch_trials.py`` compares the two paths' results whole.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from b3py.base.errors import B3Error, ConfigError, TreeError
from b3py.core.node import where_raised
from b3py.learning.nodes import labels, learning_nodes


def _batched(node: Any) -> bool:
    """Does the node run on the batch's arrays (not agent by agent with the batch target)?"""
    from b3py.batch.nodes import _builtin_class
    t = type(node)
    return (_builtin_class(t) or hasattr(t, "_init_learning") or bool(node.children) or
            node.child is not None or hasattr(node, "tick_batch"))


def refusal(settings: Any) -> str | None:
    """Why these settings cannot run as a batch, or None."""
    from b3py.runs import scenarios
    scn = scenarios.make(settings.scenario)
    if type(scn).make_batch_world is scenarios.Scenario.make_batch_world:
        return (f"the {scn.name} scenario has no vectorised world (Scenario.make_batch_world): "
                "run its trials without --batch")
    if settings.jobs > 1 or settings.cluster:
        return "--batch runs every trial in this process: not with --jobs N or --cluster"
    return None


def run_arm(settings: Any, data: Any, arm: str) -> list[dict]:
    """All trials of one arm ("learning" or "random"), as ``run_trial`` would give each."""
    from b3py.batch.tree import BatchTree
    from b3py.classic.loader import load
    from b3py.learning.qtable import fingerprint, to_document
    from b3py.runs import scenarios
    from b3py.runs.trial_parts import ARMS, _measures, _policies, _registry
    scn = scenarios.make(settings.scenario)
    n, iterations = settings.trials, settings.iterations
    world_seeds, tree_seeds = [], []
    for i in range(n):
        w, t = np.random.SeedSequence(settings.seed, spawn_key=(ARMS[arm], i)).spawn(2)
        world_seeds.append(w)
        tree_seeds.append(t)
    limit = {} if settings.max_nodes is None else {"max_nodes": settings.max_nodes}
    tree = load(data, _registry(scn, settings.nodes), tree=settings.tree_name, qtables=False,
                file=settings.tree, declared=settings.declared, warn=False, _checked=True,
                **limit)
    if settings.tick_budget is not None:
        tree.tick_budget = settings.tick_budget
    scalar = [n for n in tree.nodes() if not _batched(n)]
    if scalar:
        raise ConfigError("--batch: " + "; ".join(
            f"{n._source_ptr + ': ' if n._source_ptr else ''}{type(n).__name__} "
            f"{n.display_title()!r} has no tick_batch" for n in scalar) +
            f" (in a batch of trials a leaf gets the {scn.name} scenario's vectorised world, "
            "every trial at once; give the class a tick_batch, docs/batch.md, or run the "
            "trials without --batch)")
    nodes = learning_nodes(tree)
    for nd in nodes:
        nd.random_policy = arm == "random"
    try:
        bt = BatchTree(tree, n, learning="vectorised", seed=tree_seeds)
    except TreeError as e:
        raise ConfigError(f"--batch: {e}") from None
    world = scn.make_batch_world([np.random.default_rng(s) for s in world_seeds])
    titles = labels(nodes)
    # per node, tick and trial: scored decisions and how many were right (a tick may hold several)
    made = {t: np.zeros((iterations, n), np.int64) for t in titles}
    right = {t: np.zeros((iterations, n), np.int64) for t in titles}
    by_node = {nd._idx: t for nd, t in zip(nodes, titles)}
    now = [0]

    def listener(lr: Any, agents: np.ndarray, values: list[np.ndarray],
                 choices: np.ndarray) -> None:
        ok = scn.score_batch(world, lr.node, agents, values, choices)
        if ok is None:
            return
        t = by_node[lr.node._idx]
        made[t][now[0]][agents] += 1
        right[t][now[0]][agents] += np.asarray(ok, bool)

    for lr in bt.learners.values():
        lr.listeners.append(listener)
    behaviours = scn.behaviours
    wanted = np.empty((iterations, n), np.int64)  # each tick's expected behaviour (a number)
    chosen = np.empty((iterations, n), np.int64)  # and the first one the tree began
    spent = np.zeros(n, np.int64)
    why: list[str | None] = [None] * n
    for it in range(iterations):
        now[0] = it
        try:
            world.begin_tick()
            bt.tick(world)
        except B3Error as e:
            raise TreeError(f"--batch ({arm}), iteration {it + 1}: {e}") from None
        except Exception as e:  # the user's node or world code: report it, no traceback
            raise TreeError(f"--batch ({arm}), iteration {it + 1}: the tree or the "
                            f"{settings.scenario} world raised {type(e).__name__}: {e}"
                            f"{where_raised(e)}") from None
        if len(bt.exhausted):
            spent[bt.exhausted] += 1
            for a in bt.exhausted.tolist():
                if why[a] is None:
                    why[a] = tree.budget_message(bt.exhausted_node(a), tree.tick_budget)
        wanted[it] = world.expected
        chosen[it] = world.first
    bt.close(world)
    expected = np.stack([(wanted == b).sum(axis=0) for b in range(len(behaviours))], axis=1)
    correct = np.stack([((wanted == b) & (chosen == b)).sum(axis=0)
                        for b in range(len(behaviours))], axis=1)
    curves = {}
    with np.errstate(all="ignore"):
        for t in titles:
            m = made[t]
            curves[t] = np.where(m > 0, right[t] / np.maximum(m, 1), math.nan).T
    out = []
    order: dict = {}  # the report's sort key of each state, made once
    print_ = fingerprint(tree)
    doc_cache: dict = {}
    everyone = np.arange(n)
    tables = {nd._idx: bt.learners[nd._idx].tables(everyone) for nd in nodes}
    for i in range(n):
        for nd in nodes:
            nd.q, nd.n, nd.decisions = tables[nd._idx][i]
        w = scn.trial_world(world, i)
        cnt = {b: int(expected[i, j]) for j, b in enumerate(behaviours)}
        acc = {b: (int(correct[i, j]) / cnt[b] if cnt[b] else None)
               for j, b in enumerate(behaviours)}
        r = {"trial": i, "arm": arm, "accuracy": acc, "counts": cnt,
             "curves": {t: curves[t][i].tolist() for t in titles},
             "policy_ok": scn.policy_ok(tree, w), "policies": _policies(tree, order),
             "exhausted_ticks": int(spent[i]), "exhausted": why[i], "measures": _measures(scn, w)}
        if arm == "learning":
            r["qtable"] = to_document(tree, print_=print_, cache=doc_cache)
        out.append(r)
    return out
