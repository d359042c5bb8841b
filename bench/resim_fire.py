"""The paper's scenario 2 experiment (30 trials × 400 iterations) re-simulated in plain Python
with numpy: no tree, no files, no b3py. It is the floor `bench/bench_trials.py` compares b3py
against (the same work: the world of docs/spec/fire-scenarios.md, a learning composite over the
three behaviours and a learning action over the extinguishers nested in it, SMDP Q-learning
with ε-greedy choices from seeded generators).

  .venv/bin/python bench/resim_fire.py        # prints the mean accuracies and the CPU time
"""

from __future__ import annotations

import os
import time

import numpy as np

ALPHA, GAMMA, EPS = 0.3, 0.9, 0.005
SAVE, EXT, CHANGE = 0, 1, 2
RUNNING, SUCCESS, FAILURE = 3, 1, 2


def trial(seed: int, index: int, iterations: int = 400) -> list[float]:
    ss = np.random.SeedSequence(seed, spawn_key=(0, index))
    world_ss, tree_ss = ss.spawn(2)
    wr = np.random.default_rng(world_ss)
    rc, ra = np.random.default_rng(tree_ss.spawn(1)[0]), np.random.default_rng(tree_ss.spawn(1)[0])
    right = {t + 1: int(p) for t, p in enumerate(wr.permutation(3))}
    room = {}

    def new_room() -> None:
        room["victim"] = bool(wr.random() < 0.5)
        room["fire"] = bool(wr.random() < 0.5)
        room["type"] = int(wr.integers(1, 4)) if room["fire"] else 0
        room["heat"] = int(wr.integers(1, 4)) if room["fire"] else 0
        room["lost"] = False
        room["saving"] = 0

    new_room()
    qc: dict[tuple, list[float]] = {}
    qa: dict[int, list[float]] = {}

    def choose(q: list[float], rng: np.random.Generator) -> int:
        if rng.random() < EPS:
            return int(rng.integers(len(q)))
        best = max(q)
        ties = [i for i, v in enumerate(q) if v == best]
        return ties[0] if len(ties) == 1 else ties[int(rng.integers(len(ties)))]

    comp = None  # [state, choice, return, ticks] of the running composite choice
    act = None  # [state, choice] of the running extinguisher choice
    r_comp = r_ext = 0.0
    expected_n = [0, 0, 0]
    correct = [0, 0, 0]
    for _ in range(iterations):
        lost, victim, fire = room["lost"], room["victim"], room["fire"]
        expected = CHANGE if lost else SAVE if victim else EXT if fire else CHANGE
        first = None
        if comp is None:
            r_comp = 0.0  # rule 4: the channel is read and dropped when a choice starts
            s = (victim and not lost, fire and not lost)
            comp = [s, choose(qc.setdefault(s, [0.0, 0.0, 0.0]), rc), 0.0, 0]
        o = comp[1]
        if o == SAVE:
            first = SAVE
            if not (room["victim"] and not room["lost"]):
                r_comp -= 10
                status = FAILURE
            else:
                room["saving"] += 1
                if room["saving"] < max(1, room["heat"] if room["fire"] else 0):
                    r_comp -= 1
                    status = RUNNING
                else:
                    room["victim"], room["saving"] = False, 0
                    r_comp += 10
                    status = SUCCESS
        elif o == EXT:
            first = EXT
            ok = room["fire"] and not room["lost"] and not room["victim"]
            if not ok:
                r_comp -= 10
                status = FAILURE
            else:
                if act is None:
                    r_ext = 0.0
                    t = room["type"]
                    act = [t, choose(qa.setdefault(t, [0.0, 0.0, 0.0]), ra)]
                if act[1] != right[room["type"]]:
                    room["lost"] = True
                    r_ext -= 10
                    status = FAILURE
                else:
                    r_ext += 10 / room["heat"]
                    room["heat"] -= 1
                    if room["heat"] > 0:
                        r_comp -= 1
                        status = RUNNING
                    else:
                        room["fire"], room["type"] = False, 0
                        r_comp += 10
                        status = SUCCESS
                if status != RUNNING:  # episodic: no bootstrap
                    q = qa[act[0]]
                    q[act[1]] += ALPHA * (r_ext - q[act[1]])
                    r_ext = 0.0
                    act = None
        else:
            first = CHANGE
            r_comp += 10 if (room["lost"] or (not room["victim"] and not room["fire"])) else -10
            new_room()
            status = SUCCESS
        comp[2] += GAMMA ** comp[3] * r_comp
        r_comp = 0.0
        comp[3] += 1
        if status != RUNNING:
            lost, victim, fire = room["lost"], room["victim"], room["fire"]
            s2 = (victim and not lost, fire and not lost)
            q = qc[comp[0]]
            target = comp[2] + GAMMA ** comp[3] * max(qc.setdefault(s2, [0.0, 0.0, 0.0]))
            q[comp[1]] += ALPHA * (target - q[comp[1]])
            comp = None
        expected_n[expected] += 1
        correct[expected] += first == expected
    return [c / n if n else float("nan") for c, n in zip(correct, expected_n)]


def main() -> None:
    t0 = os.times()
    w0 = time.perf_counter()
    acc = np.nanmean(np.array([trial(0, i) for i in range(30)]), axis=0)
    t1 = os.times()
    cpu = (t1.user - t0.user) + (t1.system - t0.system)
    print(f"re-simulation, 30 trials × 400 iterations: save victim {acc[0]:.3f}, use extinguisher "
          f"{acc[1]:.3f}, change room {acc[2]:.3f}; {cpu:.3f} s CPU "
          f"({time.perf_counter() - w0:.3f} s wall)")


if __name__ == "__main__":
    main()
