"""Many agents of one tree: b3py.batch against the scalar tick and behavior3js, side by side.

Run from the repository root after the README's set-up:  .venv/bin/python bench/bench_batch.py
Options: --seconds S (per row, default 4), --agents N (the NPC rows, default 100,000),
--skip-js.

Rows (agent ticks per second, best of 4 rounds; the machine is shared):
- npc-7: Priority(Sequence(IsEnemyVisible, Attack), Sequence(IsHungry, Eat), Wander) for N
  agents, 30 % of them seeing an enemy and 30 % hungry. b3py.batch with vectorised leaves
  (``tick_batch``); b3py's scalar tick agent by agent (one Blackboard each, leaves with
  ``tick``); behavior3js 0.2.2 on Node.js agent by agent (bench/b3js_agents.js).
  The batch runs twice: first with ``heap_pad=0`` (the C allocator untouched), then as a
  BatchTree of that size does by default (a pad at the top of the C heap, b3py.batch.heap).
- npc-policy: Priority(Sequence(SeesEnemy, a frozen LearningAction over fight, flee and hide
  from the agent's hit points and enemy flag), Wander) for N agents sharing the action's
  trained table (``learning="shared"``), against the one tree ticked agent by agent.
- sequence-1101: a Sequence of 100 Sequences of 10 leaves of the user's own class, every node
  visited, 10,000 agents: agent ticks/s and the cost of one node for one agent.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

import b3py
import b3py.batch
import b3py.batch.heap

HERE = Path(__file__).resolve().parent
ROUNDS = 4
S, F, R = int(b3py.SUCCESS), int(b3py.FAILURE), int(b3py.RUNNING)


class World:
    """One flag per agent: the NPC tree's conditions read them."""

    def __init__(self, n: int, seed: int = 1) -> None:
        rng = np.random.default_rng(seed)
        self.enemy = rng.random(n) < 0.3
        self.hungry = rng.random(n) < 0.3


class IsEnemyVisible(b3py.Condition):
    def tick(self, tick):
        return S if tick.target.enemy[tick.target.agent] else F

    def tick_batch(self, tick):
        return b3py.batch.status(tick.target.enemy[tick.agents])


class IsHungry(b3py.Condition):
    def tick(self, tick):
        return S if tick.target.hungry[tick.target.agent] else F

    def tick_batch(self, tick):
        return b3py.batch.status(tick.target.hungry[tick.agents])


def _constant(name: str, value: int) -> type:
    def tick(self, tick):
        return value

    def tick_batch(self, tick):
        return np.full(len(tick.agents), value, np.int8)

    return type(name, (b3py.Action,), {"tick": tick, "tick_batch": tick_batch})


Attack = _constant("Attack", S)
Eat = _constant("Eat", R)
Wander = _constant("Wander", R)
Ok = _constant("Ok", S)


def npc_tree() -> b3py.BehaviorTree:
    return b3py.BehaviorTree(b3py.Priority([b3py.Sequence([IsEnemyVisible(), Attack()]),
                                            b3py.Sequence([IsHungry(), Eat()]), Wander()]))


def seq_tree() -> b3py.BehaviorTree:
    return b3py.BehaviorTree(b3py.Sequence([b3py.Sequence([Ok() for _ in range(10)])
                                            for _ in range(100)]))


class SeesEnemy(b3py.Condition):
    """npc-policy's condition: the scalar agent holds its own flag, the batch world all."""

    def tick(self, tick):
        return S if tick.target.enemy else F

    def tick_batch(self, tick):
        return b3py.batch.status(tick.target.enemy[tick.agents])


def policy_tree() -> b3py.BehaviorTree:
    """npc-policy: Priority(Sequence(SeesEnemy, a frozen LearningAction choosing fight, flee
    or hide from (hp, enemy)), Wander), its table trained (made up: 8 states, no ties)."""
    data = {"title": "npc-policy", "root": "p", "nodes": {
        "p": {"id": "p", "name": "Priority", "children": ["s", "w"]},
        "s": {"id": "s", "name": "Sequence", "children": ["e", "la"]},
        "e": {"id": "e", "name": "SeesEnemy"},
        "la": {"id": "la", "name": "LearningAction", "properties": {
            "actions": "fight,flee,hide", "state": "target.hp,target.enemy",
            "reward": "target.reward", "perform": "target.act", "frozen": True}},
        "w": {"id": "w", "name": "Wander"}}}
    tree = b3py.load(data, {"SeesEnemy": SeesEnemy, "Wander": Wander}, seed=0)
    la = tree.find("la")
    rng = np.random.default_rng(7)
    for hp in range(4):
        for enemy in (False, True):
            key = b3py.learning.state_key([hp, enemy])
            la.q[key], la.n[key] = rng.random(3).tolist(), [1, 1, 1]
    return tree


class PolicyWorld:
    """The npc-policy row's world: hit points 0-3 and an enemy flag per agent."""

    def __init__(self, n: int, seed: int = 1) -> None:
        rng = np.random.default_rng(seed)
        self.enemy = rng.random(n) < 0.3
        self.hp = rng.integers(0, 4, n)
        self.reward = np.zeros(n)

    def act(self, agents, names):
        return np.full(len(agents), S, np.int8)


class PolicyAgent:
    """One agent of PolicyWorld, as the scalar tree reads it."""

    __slots__ = ("enemy", "hp", "reward")

    def act(self, name):
        return S


def policy_batch_rate(n: int, world: PolicyWorld, seconds: float) -> float:
    bt = b3py.batch.BatchTree(policy_tree(), n, learning="shared")
    return best_rate(lambda: bt.tick(world), n, seconds)


def policy_scalar_rate(n: int, world: PolicyWorld, seconds: float) -> float:
    tree = policy_tree()
    boards = [b3py.Blackboard() for _ in range(n)]
    targets = []
    for a in range(n):
        t = PolicyAgent()
        t.enemy, t.hp, t.reward = bool(world.enemy[a]), int(world.hp[a]), 0.0
        targets.append(t)
    return one_by_one(tree, targets, boards, seconds)


def one_by_one(tree, targets: list, boards: list, seconds: float) -> float:
    """Best agent ticks/s of ``tree`` ticked for each agent in turn (its target and board)."""
    tick = tree.tick

    def step():
        for t, bb in zip(targets, boards):
            tick(t, bb)
    return best_rate(step, len(targets), seconds)


def best_rate(step, per_step: int, seconds: float) -> float:
    """Best agent ticks/s over ROUNDS rounds of ``seconds / ROUNDS`` each."""
    best = 0.0
    for _ in range(ROUNDS):
        done = 0
        t0 = time.perf_counter()
        while True:
            step()
            done += per_step
            dt = time.perf_counter() - t0
            if dt >= seconds / ROUNDS:
                break
        best = max(best, done / dt)
    return best


def batch_rate(make, n: int, world, seconds: float, heap_pad: int | None = None) -> float:
    bt = b3py.batch.BatchTree(make(), n, heap_pad=heap_pad)
    return best_rate(lambda: bt.tick(world), n, seconds)


def scalar_rate(make, n: int, world, seconds: float) -> float:
    tree = make()
    boards = [b3py.Blackboard() for _ in range(n)]

    class Agent:  # the scalar leaves read their agent's flags
        __slots__ = ("enemy", "hungry", "agent")

    targets = []
    for a in range(n):
        t = Agent()
        t.enemy, t.hungry, t.agent = world.enemy, world.hungry, a
        targets.append(t)
    return one_by_one(tree, targets, boards, seconds)


def js_rate(shape: str, n: int, seconds: float) -> float | None:
    script = HERE / "b3js_agents.js"
    if not shutil.which("node") or not (HERE.parent / "tests" / "oracle" / "node_modules" /
                                        "behavior3js").is_dir():
        return None
    out = subprocess.run(["node", str(script), shape, str(n), str(seconds), str(ROUNDS)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)["agent_ticks_per_s"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--agents", type=int, default=100_000)
    ap.add_argument("--skip-js", action="store_true")
    args = ap.parse_args()
    print(f"b3py {b3py.__version__} · Python {platform.python_version()} · numpy "
          f"{np.__version__} · {os.cpu_count()} cores · {args.seconds:g} s per row")
    n = args.agents
    world = World(n)
    js = None if args.skip_js else js_rate("npc-7", n, args.seconds)
    # first with the C allocator as the process found it (the pad, once set, stays set)
    untouched = batch_rate(npc_tree, n, world, args.seconds, heap_pad=0)
    batch = batch_rate(npc_tree, n, world, args.seconds)
    scalar = scalar_rate(npc_tree, min(n, 20_000), world, args.seconds)
    print(f"\nnpc-7, {n:,} agents (agent ticks/s)")
    print(f"  b3py.batch, heap_pad=0           {untouched / 1e6:8.2f} M   (the C heap as "
          "glibc leaves it)")
    print(f"  b3py.batch (tick_batch leaves)   {batch / 1e6:8.2f} M   (heap pad "
          f"{b3py.batch.heap.pad() / 2 ** 20:.0f} MiB, b3py.batch.heap)")
    print(f"  b3py scalar, agent by agent      {scalar / 1e6:8.2f} M   batch / scalar "
          f"{batch / scalar:6.1f}×")
    if js:
        print(f"  behavior3js 0.2.2, agent by agent {js / 1e6:7.2f} M   batch / behavior3js "
              f"{batch / js:6.1f}× (heap_pad=0: {untouched / js:.1f}×)")
    pw = PolicyWorld(n)
    pb = policy_batch_rate(n, pw, args.seconds)
    ps = policy_scalar_rate(min(n, 20_000), pw, args.seconds)
    print(f"\nnpc-policy (a frozen learning action: a trained policy), {n:,} agents sharing "
          "its table (agent ticks/s)")
    print(f"  b3py.batch, learning='shared'    {pb / 1e6:8.2f} M")
    print(f"  b3py scalar, agent by agent      {ps / 1e6:8.2f} M   batch / scalar "
          f"{pb / ps:6.1f}×")
    m = 10_000
    js2 = None if args.skip_js else js_rate("sequence-1101", m, args.seconds)
    b2 = batch_rate(seq_tree, m, None, args.seconds)
    s2 = scalar_rate(seq_tree, 2_000, world, args.seconds)
    print(f"\nsequence-1101 (own leaves), {m:,} agents (agent ticks/s; ns per node per agent)")
    print(f"  b3py.batch                       {b2:10,.0f}   {1e9 / (b2 * 1101):6.2f} ns")
    print(f"  b3py scalar, agent by agent      {s2:10,.0f}   {1e9 / (s2 * 1101):6.2f} ns   "
          f"batch / scalar {b2 / s2:5.1f}×")
    if js2:
        print(f"  behavior3js 0.2.2, agent by agent {js2:9,.0f}   {1e9 / (js2 * 1101):6.2f} ns"
              f"   batch / behavior3js {b2 / js2:5.1f}×")


if __name__ == "__main__":
    main()
