"""Writes trees/fire-scenario-{1,2}.json (editor 0.3.0) from the spec's tree sketches.

Run: python tools/make_fire_trees.py. The trees are data; this script only keeps them
reproducible (stable ids from uuid5, editor-grid layout from b3py's writer).
"""

from __future__ import annotations

import uuid
from pathlib import Path

from b3py.scenarios.fire import ChangeRoom, HasFire, HasVictim, SaveVictim

import b3py
from b3py.learning import LearningAction, LearningComposite

NS = uuid.UUID("6f1c2a57-0b5e-4c1e-9a43-3c1e2b8f9d10")
OUT = Path(__file__).resolve().parent.parent / "trees"
HYPER = dict(alpha=0.3, alphaSchedule="constant", gamma=0.9, epsilon=0.005,
             epsilonSchedule="constant")


def nid(name: str) -> str:
    return str(uuid.uuid5(NS, name))


def extinguisher(tag: str) -> LearningAction:
    return LearningAction(id=nid(tag + "/use-extinguisher"), title="Use extinguisher",
                          description="learns which extinguisher fits each fire type",
                          state="target.fire_type", actions="A,B,C",
                          perform="target.use_extinguisher", ready="target.extinguisher_ready",
                          reward="target.reward_extinguisher", episodic=True, **HYPER)


def scenario_1() -> b3py.BehaviorTree:
    root = b3py.Priority([
        b3py.Sequence([HasVictim(id=nid("1/has-victim")), SaveVictim(id=nid("1/save-victim"))],
                      id=nid("1/victim-seq"), title="Victim first"),
        b3py.Sequence([HasFire(id=nid("1/has-fire")), extinguisher("1")],
                      id=nid("1/fire-seq"), title="Then fire"),
        ChangeRoom(id=nid("1/change-room")),
    ], id=nid("1/root"), title="Expert order")
    return b3py.BehaviorTree(root, title="Fire control, scenario 1", id=nid("tree-1"),
                             description="Pereira & Engel, scenario 1: only the extinguisher "
                             "choice is learned")


def scenario_2() -> b3py.BehaviorTree:
    root = LearningComposite([
        SaveVictim(id=nid("2/save-victim")),
        extinguisher("2"),
        ChangeRoom(id=nid("2/change-room")),
    ], id=nid("2/root"), title="Choose a behaviour",
        description="learns which behaviour fits (has_victim, has_fire)",
        state="target.has_victim,target.has_fire", reward="target.reward_composite",
        episodic=False, **HYPER)
    return b3py.BehaviorTree(root, title="Fire control, scenario 2", id=nid("tree-2"),
                             description="Pereira & Engel, scenario 2: a learning composite over "
                             "the behaviours, with the learning extinguisher nested in it")


if __name__ == "__main__":
    for i, make in ((1, scenario_1), (2, scenario_2)):
        tree = make()
        d = tree.dump()
        d["display"] = {"camera_x": 640, "camera_y": 360, "camera_z": 1, "x": 0, "y": 0}
        for n in d["nodes"].values():
            n["properties"] = {k: (",".join(v) if isinstance(v, tuple) else v)
                               for k, v in n["properties"].items()}
        b3py.atomic.write_json(OUT / f"fire-scenario-{i}.json", d)
        print("wrote", OUT / f"fire-scenario-{i}.json")
