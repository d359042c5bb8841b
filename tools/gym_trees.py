"""Writes the shipped Gymnasium trees (trees/taxi-maxq.json, taxi-maxq-rainy.json,
frozenlake*.json, cliffwalking.json, blackjack.json) as editor 0.3.0 files, node ids fixed
(uuid5 of their place in the tree).

Run from the repository's root: ``python tools/gym_trees.py``. The trees' learning settings are
the ones chosen on the training seeds (docs/benchmarks.md); edit them here, not in the files.
"""

from __future__ import annotations

import json
import uuid
from pathlib import Path

import b3py
from b3py.runs.gym.nodes import ObsIs, Step, TaxiAt

ROOT = Path(__file__).resolve().parent.parent
NS = uuid.UUID("6f1c1a52-9d0e-4c56-a3f1-3b0f0c2d7e11")


def nid(*path: str) -> str:
    return str(uuid.uuid5(NS, "/".join(path)))


MOVES = "south,north,east,west"


#: rainy Taxi's settings, from ``b3py sweep trees/taxi-rainy-sweep.yaml`` (point 28 of 30 on
#: training seed 0): the composite's α, γ, ε, and each Navigate's α and ε
RAINY = {"lc": (0.0547, 0.99, 0.0555),
         "nav": {"R": (0.1795, 0.1316), "G": (0.1363, 0.0871), "Y": (0.166, 0.0339),
                 "B": (0.3889, 0.2448)}}
#: ... and the step size every learning node of it takes instead of those constant α: 1/√visits
#: (training seed 0, 10 trials × 3,000 episodes: mean 3.70, 9 of 10 at ≥ 3.68, against 1.32 and
#: 3 of 10 for the sweep's constant step sizes; seed 1: 3.91, 10 of 10, against 1.23, 5 of 10)
RAINY_STEPS = {"alphaSchedule": "visits", "alphaPower": 0.5, "alphaMin": 0.0}


def rainy_taxi_tree() -> b3py.BehaviorTree:
    """The MAXQ tree with the settings chosen for rainy Taxi (moves that slip)."""
    a, g, e = RAINY["lc"]
    return taxi_tree(a, g, e, nav=RAINY["nav"], rainy=True, steps=RAINY_STEPS)


def taxi_tree(lc_alpha: float = 0.1, lc_gamma: float = 0.99, lc_epsilon: float = 0.1,
              nav_alpha: float = 1.0, nav_epsilon: float = 0.1,
              nav: dict[str, tuple[float, float]] | None = None,
              rainy: bool = False, steps: dict | None = None) -> b3py.BehaviorTree:
    """The MAXQ hierarchy as a designer draws it: a learning composite choosing which landmark
    to drive to next (its state: where the passenger is, 4 = in the taxi, and where they go),
    each option a Navigate (a learning action over the four moves, ending at its landmark)
    followed by the pickup or the dropoff, each guarded: the tree never makes an illegal one;
    each Navigate chooses only among the moves Taxi's action mask allows (none into a wall).
    ``nav``: each Navigate's own α and ε, by landmark; ``steps``: the step-size schedule of
    every learning node (default: the constant α)."""
    steps = steps or {}
    alpha0, epsilon0 = nav_alpha, nav_epsilon
    def navigate(place: str) -> b3py.BaseNode:
        nav_alpha, nav_epsilon = (nav or {}).get(place, (alpha0, epsilon0))
        learn = b3py.LearningAction(
            id=nid(place, "moves"), title=f"Drive to {place}", actions=MOVES,
            perform="target.step", state="target.taxi_row,target.taxi_col",
            reward=f"target.reward_{place}", alpha=nav_alpha, gamma=1.0, epsilon=nav_epsilon,
            episodic=False, allowed="target.allowed_actions", **steps)
        return b3py.Priority([TaxiAt(id=nid(place, "there"), place=place),
                              b3py.Sequence([learn, b3py.Runner(id=nid(place, "on"))],
                                            id=nid(place, "drive"))],
                             id=nid(place, "navigate"), title=f"Navigate to {place}")

    def option(place: str) -> b3py.BaseNode:
        serve = b3py.Priority([
            b3py.Sequence([TaxiAt(id=nid(place, "at passenger"), place="passenger"),
                           Step(id=nid(place, "pickup"), action="pickup")],
                          id=nid(place, "get"), title="Get"),
            b3py.Sequence([ObsIs(id=nid(place, "carrying"), title="Passenger in the taxi?",
                                 part="passenger", value=4),
                           TaxiAt(id=nid(place, "at destination"), place="destination"),
                           Step(id=nid(place, "dropoff"), action="dropoff")],
                          id=nid(place, "put"), title="Put")], id=nid(place, "serve"),
            title="Pick up or drop off here")
        return b3py.Sequence([navigate(place), serve], id=nid(place, "option"),
                             title=f"Go to {place}")

    root = b3py.LearningComposite(
        [option(p) for p in "RGYB"], id=nid("choose"), title="Where next?",
        state="target.passenger,target.destination", reward="target.reward_where",
        alpha=lc_alpha, gamma=lc_gamma, epsilon=lc_epsilon, episodic=False, **steps)
    about = ("Get the passenger, then put them down: a learning composite chooses the landmark "
             "to drive to next, each Navigate is a learning action over the four moves ending "
             "at its landmark, shared by both phases; pickup and dropoff only where they are "
             "legal. Each Navigate chooses only among the moves Taxi's action mask allows "
             "(allowed: target.allowed_actions, none into a wall).")
    if rainy:
        return b3py.BehaviorTree(
            root, title="Taxi (rainy): MAXQ as a behaviour tree",
            description=about + " Settings for rainy Taxi (is_rainy=true: a move goes to "
            "either side 10 % of the time each), chosen on training seeds: every learning "
            "node's step size 1/√visits (the dry tree's Navigate actions use α 1), the "
            "exploration rates from b3py sweep trees/taxi-rainy-sweep.yaml.",
            properties={"env": "Taxi-v4,is_rainy=true"},
            id=nid("rainy tree"))
    return b3py.BehaviorTree(root, title="Taxi: MAXQ as a behaviour tree", description=about,
                             properties={"env": "Taxi-v4"}, id=nid("tree"))


def grid_tree(env: str, title: str, alpha: float, gamma: float, epsilon: float,
              name: str, **more: object) -> b3py.BehaviorTree:
    learn = b3py.LearningAction(
        id=nid(name, "moves"), title="Move", actions=ACTIONS[env.split("-")[0]],
        perform="target.step", state="target.row,target.col", reward="target.reward",
        alpha=alpha, gamma=gamma, epsilon=epsilon, episodic=False, **more)
    return b3py.BehaviorTree(learn, title=title, description="One learning action over the "
                             "moves, its state the cell (row, column); episodic false: an "
                             "episode is many steps, each bootstrapped from the next cell.",
                             properties={"env": env}, id=nid(name, "tree"))


#: Blackjack's settings, from ``b3py sweep trees/blackjack-sweep.yaml`` (point 11 of 12 on
#: training seed 0): a step size of 1/visits down to a floor, and wide exploration
BLACKJACK = {"alpha": 0.0282, "alphaSchedule": "visits", "alphaMin": 0.00072, "epsilon": 0.2376}


def blackjack_tree(alpha: float = BLACKJACK["alpha"], epsilon: float = BLACKJACK["epsilon"],
                   alphaSchedule: str = BLACKJACK["alphaSchedule"],  # noqa: N803
                   alphaMin: float = BLACKJACK["alphaMin"], **more: object  # noqa: N803
                   ) -> b3py.BehaviorTree:
    more = {"alphaSchedule": alphaSchedule, "alphaMin": alphaMin, **more}
    learn = b3py.LearningAction(
        id=nid("blackjack", "play"), title="Stick or hit", actions="stick,hit",
        perform="target.step", state="target.player_sum,target.dealer_card,target.usable_ace",
        reward="target.reward", alpha=alpha, gamma=1.0, epsilon=epsilon, episodic=False,
        **more)
    return b3py.BehaviorTree(learn, title="Blackjack", description="One learning action: "
                             "stick or hit, its state what the player sees (sum, the dealer's "
                             "card, a usable ace).", properties={"env": "Blackjack-v1"},
                             id=nid("blackjack", "tree"))


ACTIONS = {"FrozenLake": "left,down,right,up", "FrozenLake8x8": "left,down,right,up",
           "CliffWalking": "up,right,down,left"}


def trees() -> dict[str, b3py.BehaviorTree]:
    """Every gym tree b3py ships, by file name under trees/."""
    return {
        "taxi-maxq.json": taxi_tree(),
        "taxi-maxq-rainy.json": rainy_taxi_tree(),
        # (b3py sweep trees/frozenlake-discounted-sweep.yaml, point 8 of 16 on training seed 0)
        "frozenlake.json": grid_tree("FrozenLake-v1", "FrozenLake 4×4 (slippery)", 0.2808, 0.999,
                                     0.4793, "frozenlake", alphaSchedule="visits",
                                     alphaMin=0.0256),
        # (a step size of 1/sqrt(visits) and ε 0.5: chosen on training seeds 0-19 and 20-39
        # with a plain-Python stand-in of the same Q-learning (20 of 20 trials at ≥ 0.88 on
        # each; 1/visits down to 0.03, shipped before, 18 of 20), then b3py trials on training
        # seed 0: docs/benchmarks.md)
        "frozenlake8x8.json": grid_tree("FrozenLake8x8-v1", "FrozenLake 8×8 (slippery)", 0.05,
                                        0.999, 0.5, "frozenlake8x8", alphaSchedule="visits",
                                        alphaMin=0.0, alphaPower=0.5),
        "blackjack.json": blackjack_tree(),
        "cliffwalking.json": grid_tree("CliffWalking-v1", "CliffWalking", 1.0, 1.0, 0.1,
                                       "cliffwalking"),
    }


def main() -> None:
    for name, tree in trees().items():
        path = ROOT / "trees" / name
        path.write_text(json.dumps(tree.dump(), indent=2, ensure_ascii=False) + "\n",
                        encoding="utf-8")
        print("wrote", path.relative_to(ROOT))


if __name__ == "__main__":
    main()
