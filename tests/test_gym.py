"""b3py.gym: trees in Gymnasium's environments, scored exactly, beside flat Q-learning."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from helpers import ROOT, run_cli

import b3py
from b3py.base import schemas
from b3py.core.blackboard import Blackboard
from b3py.runs.gym.envs import EnvSpec, Layout
from b3py.runs.gym.exact import as_table, greedy_policy
from b3py.runs.gym.training import GymSettings, exact_return, run, run_episode
from b3py.runs.gym.world import GymWorld

TREES = ROOT / "trees"


def layout_of(env_id: str, **kw):
    spec = EnvSpec(env_id, kw)
    env = spec.make()
    return env, Layout(spec, env)


def test_the_optimum_comes_from_the_environments_own_table():
    env, lay = layout_of("Taxi-v4")
    t = as_table(env)
    assert t.deterministic and len(t.starts()) == 300
    # 7.930 is the mean optimal return over Taxi-v4's 300 start states (the issue's figure,
    # computed there independently); the stationary optimum's greedy policy reaches it
    assert t.optimum(lay.max_steps) == pytest.approx(7.93, abs=1e-9)
    assert t.evaluate(greedy_policy(t.stationary_optimum()), lay.max_steps) == \
        pytest.approx(7.93, abs=1e-9)
    env, lay = layout_of("CliffWalking-v1")
    assert as_table(env).optimum(lay.max_steps) == -13
    # FrozenLake 8×8 within its 200 steps: the best non-stationary policy beats every
    # stationary one (0.913 against about 0.894)
    env, lay = layout_of("FrozenLake8x8-v1")
    t = as_table(env)
    best, stat = t.optimum(200), t.evaluate(greedy_policy(t.stationary_optimum()), 200)
    assert 0.90 < best < 0.92 and 0.88 < stat < best


def test_the_best_stationary_policy_search_beats_the_undiscounted_greedy_one():
    # within FrozenLake 8×8's 200 steps the greedy policy of Q* without a horizon (0.8857) is
    # not the best stationary one: a policy that hurries does better (the 0.894)
    env, lay = layout_of("FrozenLake8x8-v1")
    t = as_table(env)
    old = t.evaluate(t.stationary_optimum().argmax(axis=1), lay.max_steps)
    value, pi = t.best_stationary(lay.max_steps)
    assert value == pytest.approx(t.evaluate(pi, lay.max_steps), abs=1e-12)
    assert 0.893 < value < t.optimum(lay.max_steps) and value > old + 0.005
    # where the search stops, no single state's switch raises the exact return
    states = np.arange(t.n_states)
    assert not any(t.evaluate(np.where(states == s, a, pi), lay.max_steps) > value + 1e-12
                   for s in states for a in range(t.n_actions))
    # the local search itself climbs: from a random policy to a local optimum far above it
    rng = np.random.default_rng(3)
    start = rng.integers(t.n_actions, size=t.n_states)
    t.stationary_optimum = t.discounted_optimum = lambda *a, **k: np.eye(t.n_actions)[start]
    v0 = t.evaluate(start, lay.max_steps)
    climbed, pi2 = t.best_stationary(lay.max_steps, most_rounds=2000)
    assert v0 < 0.05 and climbed > 0.85
    assert not any(t.evaluate(np.where(states == s, a, pi2), lay.max_steps) > climbed + 1e-12
                   for s in states for a in range(t.n_actions))
    # where no time limit binds (Taxi) it is the optimum itself
    env, lay = layout_of("Taxi-v4")
    t = as_table(env)
    assert t.best_stationary(lay.max_steps)[0] == pytest.approx(t.optimum(lay.max_steps),
                                                               abs=1e-9)


def test_observations_and_actions_have_names():
    env, lay = layout_of("Taxi-v4")
    assert lay.actions == ("south", "north", "east", "west", "pickup", "dropoff")
    w = GymWorld(lay, env)
    obs = w.reset(5)
    assert (w.taxi_row, w.taxi_col, w.passenger, w.destination) == env.unwrapped.decode(obs)
    env, lay = layout_of("FrozenLake-v1", map_name="8x8")
    w = GymWorld(lay, env)
    w.show(19)
    assert (w.row, w.col) == (2, 3)
    with pytest.raises(b3py.ScenarioError, match=r"no action 'pikup'; did you mean 'pickup'"):
        layout_of("Taxi-v4")[1].action("pikup")


def test_the_allowed_actions_are_the_environments_action_mask():
    env, lay = layout_of("Taxi-v4")
    w = GymWorld(lay, env)
    for seed in range(30):
        obs = w.reset(seed)
        mask = env.unwrapped.action_mask(obs)
        assert w.allowed_actions == {a for a, m in zip(lay.actions, mask) if m}
    w.show(int(env.unwrapped.encode(4, 1, 0, 1)))  # row 4, column 1: a wall to the west
    assert w.allowed_actions == {"north", "east"}
    env, lay = layout_of("FrozenLake-v1")
    w = GymWorld(lay, env)
    w.reset(0)
    with pytest.raises(b3py.TreeError, match=r"gym:FrozenLake-v1 has no action mask"):
        _ = w.allowed_actions


def test_reward_channels_are_apart_and_one_tick_is_one_step():
    env, lay = layout_of("CliffWalking-v1")
    w = GymWorld(lay, env)
    w.reset(0)
    w.begin_tick()
    w.step("up")
    assert w.channel("a")() == -1 and w.reward_a() == 0
    w.begin_tick()
    w.step("right")
    # each channel holds what came since its last read (since the world began at its first)
    assert w.channel("b")() == -2 and w.reward_a() == -1 and w.reward() == -2 and \
        w.reward() == 0
    with pytest.raises(b3py.TreeError, match="reward_<identifier>"):
        w.channel("a-b")
    with pytest.raises(b3py.TreeError, match="second environment step in one tick"):
        w.step("up")


def test_the_taxi_tree_learns_the_optimum_without_an_illegal_move():
    r = run(GymSettings(env="Taxi-v4", tree=str(TREES / "taxi-maxq.json"), episodes=1500,
                        trials=1, seed=100, eval_every=100, baseline="flat-q"))
    res = r["results"][0]
    tree, flat = res["tree"], res["flat"]
    assert tree["final"] == pytest.approx(7.93, abs=1e-9), tree["curve"]
    assert tree["illegal"] == 0 and tree["markov"]
    # optimal at some checkpoint, proved so (every way its ties break)
    assert tree["first_optimal"] is not None and tree["checkpoint_draws"] == 0
    assert flat["illegal"] > 0 and flat["final"] < 7.93 - 1e-6  # the same episodes, flat


def test_a_stochastic_environments_exact_score_matches_sampled_episodes():
    """The exact score (the policy read state by state, evaluated on P) against 4,000
    episodes of the frozen tree in the real environment."""
    env, lay = layout_of("FrozenLake-v1")
    tree = b3py.gym.load(TREES / "frozenlake.json", seed=3)
    w = GymWorld(lay, env)
    bb = Blackboard()
    for s in range(1500):
        run_episode(tree, w, s, bb)
    exact = exact_return(tree, env, lay, as_table(env))
    assert exact["markov"]
    for n in b3py.learning.learning_nodes(tree):
        n.frozen = True
    wins = [run_episode(tree, w, 10_000 + s) for s in range(4000)]
    sd = np.sqrt(exact["return"] * (1 - exact["return"]) / len(wins))
    assert abs(np.mean(wins) - exact["return"]) < 4 * sd + 1e-9


STUCK_TREE = """
import sys
import b3py
from b3py.runs.gym.envs import EnvSpec, Layout
from b3py.runs.gym.exact import as_table
from b3py.runs.gym.training import exact_return
env = EnvSpec("FrozenLake-v1", {}).make()
lay = Layout(EnvSpec("FrozenLake-v1", {}), env)
# in column 1 the tree takes no action at all: a frozen greedy tree stays there for ever
tree = b3py.gym.load(sys.argv[1], seed=0)
learn = b3py.learning.learning_nodes(tree)[0]
for r in range(4):  # greedy "right" everywhere: the same action in an episode and when read
    for c in range(4):  # state by state, so the episodes that check that reach column 1
        learn.q[(r, c)] = [0.0, 0.0, 1.0, 0.0]
print(exact_return(tree, env, lay, as_table(env)))
"""


def test_a_tree_that_takes_no_action_somewhere_is_scored_not_hung(tmp_path):
    """Scoring a frozen tree in a stochastic environment runs a few episodes to see whether
    its actions are the policy read state by state; a state where it never acts ends such an
    episode (as it ends a training episode's scoring) instead of ticking it for ever."""
    import subprocess
    import sys

    from b3py.runs.gym.nodes import ObsIs
    learn = b3py.LearningAction(actions="left,down,right,up", perform="target.step",
                                state="target.row,target.col", reward="target.reward",
                                episodic=False)
    tree = b3py.BehaviorTree(b3py.Sequence([b3py.Inverter(ObsIs(part="col", value=1)), learn]))
    f = tmp_path / "stuck.json"
    b3py.save(tree, f)
    p = subprocess.run([sys.executable, "-c", STUCK_TREE, str(f)], capture_output=True,
                       text=True, timeout=600)  # (a hang guard: the run takes a second)
    assert p.returncode == 0, p.stderr
    out = eval(p.stdout)  # noqa: S307 (our own subprocess prints a dict of numbers)
    assert out["stuck"] == 4  # the four cells of column 1, where it never acts
    assert out["return"] == 0.0 and out["markov"]  # (it never gets past column 1)


@pytest.mark.parametrize("threads", [False, True])
def test_agent_in_the_users_loop_learns_as_the_trials_do(threads):
    """The tree held at its step in a greenlet (the default) or on a helper thread (without
    greenlet): the returns and Q-tables of 40 episodes equal the trial loop's."""
    seeds = list(range(40))
    env = gym.make("Taxi-v4")
    lay = Layout(EnvSpec("Taxi-v4"), env)
    t1 = b3py.gym.load(TREES / "taxi-maxq.json", seed=7)
    w, bb = GymWorld(lay, env), Blackboard()
    want = [run_episode(t1, w, s, bb) for s in seeds]
    env2 = gym.make("Taxi-v4")
    t2 = b3py.gym.load(TREES / "taxi-maxq.json")
    agent = b3py.gym.Agent(t2, env2, seed=7)
    assert agent._threads is False  # (greenlet is installed with the gym extra)
    agent._threads = threads
    got = []
    for s in seeds:
        obs, _ = env2.reset(seed=s)
        agent.reset(obs)
        total = 0.0
        while True:
            obs, r, term, trunc, _ = env2.step(agent.act(obs))
            agent.observe(r, term, trunc, obs)
            total += r
            if term or trunc:
                break
        got.append(total)
    assert got == want
    from b3py.learning.qtable import to_document
    assert to_document(t1)["nodes"] == to_document(t2)["nodes"]
    frozen = b3py.gym.Agent(b3py.gym.load(TREES / "taxi-maxq.json"), "Taxi-v4", frozen=True)
    frozen._threads = threads
    obs, _ = env2.reset(seed=1)
    frozen.reset(obs)
    assert 0 <= frozen.act(obs) < 6
    frozen.close()
    # an error in the tree reaches the loop's call, and the agent can start again
    broken = b3py.gym.load(TREES / "cliffwalking.json")
    broken.root.perform = "target.nothing"
    broken.root.check(False)
    bad = b3py.gym.Agent(broken, "CliffWalking-v1")
    bad._threads = threads
    with pytest.raises(b3py.TreeError, match="target.nothing is not a method"):
        bad.act(36)
    with pytest.raises(b3py.TreeError, match="target.nothing is not a method"):
        bad.act(36)


def test_trials_command_writes_the_report(tmp_path):
    out = tmp_path / "out"
    p = run_cli("trials", "--scenario", "gym:CliffWalking-v1", "--episodes", "60", "--trials",
                "2", "--eval-every", "20", "--baseline", "flat-q", "--out", str(out), "-q")
    assert p.returncode == 0, p.stderr
    assert "Optimum" in p.stdout and "-13.0000" in p.stdout and "flat Q-learning" in p.stdout
    rep = json.loads((out / "report.json").read_text())
    assert list(schemas.check(rep, "gym-report.schema.json", "report.json")) == []
    assert rep["optimum"] == -13 and len(rep["arms"]["tree"]["trials"]) == 2
    csv = (out / "curves.csv").read_text().splitlines()
    assert csv[0] == "arm,trial,episode,exact_return" and len(csv) == 1 + 2 * 2 * 3
    again = tmp_path / "again"  # the same seed, the same report (but the CPU seconds)
    assert run_cli("trials", "--scenario", "gym:CliffWalking-v1", "--episodes", "60",
                   "--trials", "2", "--eval-every", "20", "--baseline", "flat-q", "--out",
                   str(again), "-q").returncode == 0
    rep2 = json.loads((again / "report.json").read_text())
    for r in (rep, rep2):
        for a in r["arms"].values():
            a.pop("cpu_seconds")
    assert rep == rep2


@pytest.mark.parametrize("args, message", [
    (["--scenario", "gym:Taxi-v9"], "did you mean 'Taxi-v"),
    (["--scenario", "gym:Taxi-v4,is_rainy"], "'is_rainy' is not key=value"),
    (["--scenario", "gym:CartPole-v1"], "b3py ships no tree for CartPole-v1"),
    (["--scenario", "gym:Pendulum-v1"], "its action space is Box"),
    (["--scenario", "gym:Taxi-v4", "--eval-episodes", "5"],
     "--eval-episodes: gym:Taxi-v4 is scored exactly"),
    (["--scenario", "gym:Taxi-v4", "--iterations", "5"], "--iterations: not available with a"),
    (["--scenario", "fire-2", "--episodes", "5"],
     "--episodes, --eval-every, --eval-episodes and --flat-episodes"),
    # a keyword argument of the wrong type is refused, not handed on (Taxi took "maybe" as rainy)
    (["--scenario", "gym:Taxi-v4,is_rainy=maybe"],
     'is_rainy expects true or false (its default: false), got "maybe"'),
    (["--scenario", "gym:Taxi-v4,is_raony=true"], "takes no argument 'is_raony' (did you mean "
     "'is_rainy'?)"),
])
def test_bad_gym_arguments_are_one_clear_line(args, message, tmp_path):
    p = run_cli("trials", *args, "--out", str(tmp_path / "o"))
    assert p.returncode == 2, p.stdout + p.stderr
    assert message in p.stderr and "Traceback" not in p.stderr


def test_keyword_arguments_are_checked_against_the_environment_s_defaults():
    # every problem in one message, each against its default's type (constructor, the id's
    # registered kwargs, gym.make's own time limit)
    with pytest.raises(b3py.ScenarioError) as e:
        EnvSpec.parse("FrozenLake-v1,is_slippery=1,map_name=8,success_rate=high,"
                      "max_episode_steps=2.5").make()
    msg = str(e.value)
    for part in ('is_slippery expects true or false (its default: true), got 1',
                 'map_name expects a string (its default: "4x4"), got 8',
                 'success_rate expects a number', 'got "high"',
                 'max_episode_steps expects a whole number (its default: 100), got 2.5'):
        assert part in msg, msg
    ok = EnvSpec.parse("FrozenLake-v1,is_slippery=false,map_name=8x8,success_rate=1,"
                       "max_episode_steps=50")
    assert ok.checked_kwargs(gym) == {"is_slippery": False, "map_name": "8x8",
                                      "success_rate": 1, "max_episode_steps": 50}
    env = ok.make()
    assert env.spec.max_episode_steps == 50 and env.unwrapped.desc.shape == (8, 8)


def test_a_continuous_action_space_is_refused():
    with pytest.raises(b3py.ScenarioError, match="discrete actions"):
        EnvSpec.parse("Pendulum-v1").make()


def test_tick_shows_each_step_and_the_episodes_end():
    p = run_cli("tick", "--scenario", "gym:CliffWalking-v1", "--ticks", "40", "--seed", "2")
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "tick 1: SUCCESS" and " → " in lines[1] and "return so far -" in lines[1]
    steps = [ln for ln in lines if " → " in ln]
    assert len(steps) == 40  # one step a tick
    # each step with the observation's named parts, as a tree reads them (cell 36 is row 3,
    # column 0: CliffWalking's start)
    import re
    for ln in steps:
        m = re.search(r"→ (\d+) \(row (\d+), col (\d+)\)", ln)
        assert m and divmod(int(m[1]), 12) == (int(m[2]), int(m[3])), ln


def test_the_shipped_trees_are_what_tools_gym_trees_writes():
    import importlib.util
    spec = importlib.util.spec_from_file_location("gym_trees", ROOT / "tools" / "gym_trees.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    made = mod.trees()
    assert sorted(made) == sorted(p.name for p in TREES.glob("*.json")
                                  if json.loads(p.read_text()).get("properties", {}).get("env"))
    for name, tree in made.items():  # (each file exactly as the tool writes it)
        assert json.loads((TREES / name).read_text()) == tree.dump(), name
    # every gym tree's learning actions bootstrap: an episode is many steps
    for name in made:
        shipped = json.loads((TREES / name).read_text())
        assert shipped["properties"]["env"]
        for n in shipped["nodes"].values():
            if n["name"] == "LearningAction":
                assert n["properties"]["episodic"] is False, (name, n["title"])
    for name in ("taxi-maxq.json", "blackjack.json", "frozenlake.json", "frozenlake8x8.json",
                 "cliffwalking.json", "taxi-maxq-rainy.json"):
        errors, _warnings, _fmt = b3py.validate(TREES / name, b3py.gym.training.registry())
        assert errors == [], (name, errors)


def test_blackjack_is_scored_exactly_from_its_rules():
    """Blackjack has no transition table: its rules as probabilities give the optimum (about
    -0.043 with Blackjack-v1's sab rules) and a policy's return, checked against 60,000 hands
    of the real environment."""
    from b3py.runs.gym import blackjack as bj
    assert bj.optimum() == pytest.approx(-0.0431, abs=5e-4)
    assert bj.optimum() > bj.evaluate(lambda o: 0 if o[0] >= 17 else 1)

    def rule(o):
        return 0 if o[0] >= 17 else 1

    env = gym.make("Blackjack-v1")
    n, total = 60_000, 0.0
    for e in range(n):
        o, _ = env.reset(seed=e)
        while True:
            o, r, term, trunc, _ = env.step(rule(o))
            total += r
            if term or trunc:
                break
    assert abs(total / n - bj.evaluate(rule)) < 4 * 0.95 / np.sqrt(n)
    r = run(GymSettings(env="Blackjack-v1", tree=str(TREES / "blackjack.json"), episodes=3000,
                        trials=1, seed=0, eval_every=1000, baseline="flat-q"))
    res = r["results"][0]
    assert r["optimum"] == pytest.approx(bj.optimum())
    assert res["tree"]["markov"] and len(res["tree"]["curve"]) == 3
    assert -1 < res["tree"]["final"] < r["optimum"] and -1 < res["flat"]["final"] < r["optimum"]


SWEEP = """scenario: gym:CliffWalking-v1
episodes: 40
trials_per_point: 2
sampler: grid
batch: 2
objective: return
train_seeds: [0]
holdout_seeds: [1]
holdout_trials: 2
space:
  Move:
    alpha: [0.1, 1.0]
    epsilon: [0.05, 0.2]
"""


def test_a_sweep_tunes_a_gym_tree_and_its_best_point_runs_as_an_experiment(tmp_path):
    (tmp_path / "cliff.yaml").write_text(SWEEP)
    p = run_cli("sweep", str(tmp_path / "cliff.yaml"), "--out", str(tmp_path / "out"), "-q")
    assert p.returncode == 0, p.stderr
    result = json.loads((tmp_path / "out" / "sweep.json").read_text())
    values = {tuple(sorted(pt["params"].items())): pt["value"] for pt in result["points"]}
    # α 1 finds the 13-step path in 40 episodes; α 0.1 does not (its greedy walk never ends)
    assert values[(("Move/alpha", 1.0), ("Move/epsilon", 0.05))] == -13
    assert values[(("Move/alpha", 0.1), ("Move/epsilon", 0.05))] < -13
    assert "40 episodes" in (tmp_path / "out" / "sweep.md").read_text()
    best = (tmp_path / "out" / "best.yaml").read_text()
    assert "episodes: 40" in best and "baseline: flat-q" in best and "alpha: 1.0" in best
    p = run_cli("trials", str(tmp_path / "out" / "best.yaml"), "-q")
    assert p.returncode == 0, p.stderr
    rep = json.loads((tmp_path / "out" / "best-trials" / "report.json").read_text())
    assert rep["arms"]["tree"]["final_mean"] == -13 and rep["settings"]["overrides"]


def test_a_tree_file_names_no_code_for_gymnasium_to_import(tmp_path):
    tree = b3py.gym.load(TREES / "cliffwalking.json")
    tree.properties["env"] = "os:System-v0"
    with pytest.raises(b3py.ConfigError, match="names no code to import"):
        b3py.gym.Agent(tree)
    del tree.properties["env"]
    with pytest.raises(b3py.ConfigError, match="Agent needs the environment"):
        b3py.gym.Agent(tree)
    with pytest.raises(b3py.ScenarioError, match="a data file may name only registered"):
        b3py.scenarios.make("gym:os:System-v0", allow_import=False)
    (tmp_path / "e.yaml").write_text("scenario: gym:os:System-v0\nepisodes: 3\n")
    p = run_cli("trials", str(tmp_path / "e.yaml"), "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "a data file may name only registered" in p.stderr


def test_the_flat_baseline_takes_the_trees_step_size_schedule():
    """With alphaSchedule "visits" a learning node's α is max(alphaMin, 1/visits): the flat
    baseline's too (its Q-value of a pair is then the mean of the targets it saw)."""
    from b3py.runs.gym.flatq import FlatQ
    agent = FlatQ(2, 2, 0.5, 0.9, 0.0, 0, alpha_schedule="visits", alpha_min=0.0)
    for r in (1.0, 2.0, 6.0):
        agent.update(0, 1, r, 0, True)
    assert agent.q[0, 1] == pytest.approx(3.0)
    floor = FlatQ(2, 2, 0.5, 0.9, 0.0, 0, alpha_schedule="visits", alpha_min=0.4)
    for r in (1.0, 2.0, 6.0):
        floor.update(0, 1, r, 0, True)
    assert floor.q[0, 1] == pytest.approx((1.0 * 0.5 + 2.0 * 0.5) * 0.6 + 6.0 * 0.4)
    plain = FlatQ(2, 2, 0.5, 0.9, 0.0, 0)
    for r in (1.0, 2.0, 6.0):
        plain.update(0, 1, r, 0, True)
    assert plain.q[0, 1] == pytest.approx((0.5 * 0.5 + 1.0) * 0.5 + 3.0)
    # alphaPower: a step size of 1/visits**power, the learning node's and the baseline's
    root = FlatQ(2, 2, 0.5, 0.9, 0.0, 0, alpha_schedule="visits", alpha_min=0.0,
                 alpha_power=0.5)
    want = 0.0
    for n, r in enumerate((1.0, 2.0, 6.0), 1):
        root.update(0, 1, r, 0, True)
        want += n ** -0.5 * (r - want)
    assert root.q[0, 1] == pytest.approx(want) and want != pytest.approx(3.0)
    node = b3py.LearningAction(actions="a,b", alphaSchedule="visits", alphaMin=0.0,
                               alphaPower=0.5)
    assert node._configure(False) == []
    assert [node._alpha(("s",), 1) for _ in range(3)] == [1.0, 2 ** -0.5, 3 ** -0.5]
    node = b3py.LearningAction(actions="a,b", alphaSchedule="visits", alphaMin=0.6,
                               alphaPower=0.5)
    node._configure(False)
    assert [node._alpha(("s",), 1) for _ in range(3)] == [1.0, 2 ** -0.5, 0.6]
    bad = b3py.LearningAction(actions="a,b", alphaPower=1.5)
    assert [k for k, _m in bad._configure(False)] == ["alphaPower"]


def test_gym_trials_give_one_report_here_in_two_workers_and_on_a_cluster(tmp_path):
    # a trial's draws come from its seed and index: where it runs changes nothing of the report
    import distributed  # (the sweep extra is part of the test set-up)
    reports = {}
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=None)
    try:
        for label, extra in (("j1", []), ("j2", ["--jobs", "2"]),
                             ("dask", ["--cluster", c.scheduler_address])):
            out = tmp_path / label
            p = run_cli("trials", "--scenario", "gym:FrozenLake-v1", "--episodes", "60",
                        "--trials", "3", "--eval-every", "30", "--baseline", "flat-q",
                        "--no-plot", "-q", "--out", str(out), *extra)
            assert p.returncode == 0, p.stderr
            rep = json.loads((out / "report.json").read_text())
            for a in rep["arms"].values():
                a.pop("cpu_seconds")
            reports[label] = rep
    finally:
        c.close()
    assert reports["j1"] == reports["j2"] == reports["dask"]
    assert len(reports["j1"]["arms"]["tree"]["trials"]) == 3


def test_gym_debugging_is_one_trial_here():
    p = run_cli("trials", "--scenario", "gym:FrozenLake-v1", "--jobs", "2", "--debug", "0")
    assert p.returncode == 2 and "not with --jobs or --cluster" in p.stderr, p.stderr


def test_a_trial_s_learned_tables_are_written_and_reload_to_its_greedy_return(tmp_path):
    # qtables/trial-NNN.json: what each trial learned; the tree loaded with one of them, frozen,
    # scores exactly that trial's final greedy return, whatever its generators (every tie it
    # meets is broken every way: the score does not depend on the draws)
    out = tmp_path / "o"
    p = run_cli("trials", "--scenario", "gym:FrozenLake-v1", "--episodes", "400", "--trials",
                "2", "--eval-every", "200", "--no-plot", "-q", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert sorted(x.name for x in (out / "qtables").iterdir()) == ["trial-000.json",
                                                                 "trial-001.json"]
    rep = json.loads((out / "report.json").read_text())
    trials = rep["arms"]["tree"]["trials"]
    assert [t["tie_draws"] for t in trials] == [0, 0]
    env, lay = layout_of("FrozenLake-v1")
    table = as_table(env)
    from b3py.runs.gym.scenario import shipped_tree
    for i, t in enumerate(trials):
        for seed in (1, 2):
            tree = b3py.gym.load(shipped_tree("FrozenLake-v1"), seed=seed,
                                 qtables=out / "qtables" / f"trial-{i:03d}.json")
            got = exact_return(tree, env, lay, table)
            assert got["return"] == pytest.approx(t["final"], abs=1e-12), (i, seed)
            assert got["sampled"] == 0
    assert trials[0]["final"] != trials[1]["final"]  # (two trials, two tables)
    fresh = b3py.gym.load(shipped_tree("FrozenLake-v1"))
    assert exact_return(fresh, env, lay, table)["return"] < min(t["final"] for t in trials)


def test_exact_scoring_breaks_a_frozen_tree_s_ties_every_way():
    # a partly trained Taxi tree meets ties on its way from a start state: run with its ties
    # drawn, the return depends on the draws; broken every way (every_tie_break), the start's
    # return is the mean over the ways weighted by their chances, whatever the generators
    from b3py.learning.nodes import learning_nodes
    from b3py.runs.gym.scenario import shipped_tree
    from b3py.runs.gym.training import _ModelEnv, every_tie_break, frozen
    env, lay = layout_of("Taxi-v4")
    table = as_table(env)
    tree = b3py.gym.load(shipped_tree("Taxi-v4"), seed=3)
    world = GymWorld(lay, env)
    bb = Blackboard()
    for e in range(10):  # (early: some ties on the way change the return)
        run_episode(tree, world, e, bb)
    nodes = learning_nodes(tree)
    model = _ModelEnv(env, lay.max_steps)
    mw = GymWorld(lay, model)
    found = None
    with frozen(tree):
        for s in table.starts():
            def one(s=s):
                model.start(s)
                return run_episode(tree, mw, None, stuck=[])
            leaves = every_tie_break(nodes, one, 64)
            if leaves is not None and len({v for _p, v in leaves}) > 1:
                found = (s, one, leaves)
                break
        assert found, "no start state with ties that matter (the test needs one)"
        s, one, leaves = found
        assert sum(p for p, _v in leaves) == pytest.approx(1.0, abs=1e-12)
        mean = sum(p * v for p, v in leaves)
        drawn = set()
        for k in range(40):  # with the generators: one of the ways each time
            for n in nodes:
                n.rng = np.random.default_rng(k)
            drawn.add(one())
        assert drawn <= {v for _p, v in leaves} and len(drawn) > 1
        for k in (7, 8):  # broken every way: the same whatever the generators
            for n in nodes:
                n.rng = np.random.default_rng(100 + k)
            again = every_tie_break(nodes, one, 64)
            assert sum(p * v for p, v in again) == pytest.approx(mean, abs=1e-12)
        # tick by tick, the ways that meet again merged: the same expectation
        from b3py.runs.gym.training import merged_episode
        assert merged_episode(tree, mw, model, nodes, int(s)) == pytest.approx(mean, abs=1e-9)
        assert merged_episode(tree, mw, model, nodes, int(s), budget=2) is None  # (too many)


def test_a_checkpoint_whose_drawn_ties_reach_the_optimum_is_scored_exactly():
    # an untrained tree on non-slippery FrozenLake breaks every tie at random: a rare draw walks
    # to the goal (return 1, the optimum), while its exact score is the chance of that walk. The
    # checkpoint's score is the exact one then, so it does not count as optimal; a draw short of
    # the optimum is kept as it is (every way scores at most the optimum)
    from b3py.learning.nodes import learning_nodes
    from b3py.runs.gym.scenario import shipped_tree
    from b3py.runs.gym.training import _first_optimal, checkpoint_score
    env, lay = layout_of("FrozenLake-v1", is_slippery=False)
    table = as_table(env)
    assert table.deterministic
    optimum = table.optimum(lay.max_steps)
    assert optimum == pytest.approx(1.0)
    tree = b3py.gym.load(shipped_tree("FrozenLake-v1"))
    exact = exact_return(tree, env, lay, table)
    assert 0 < exact["return"] < 0.1 and exact["sampled"] == 0

    def reseed(k):
        for n in learning_nodes(tree):
            n.rng = np.random.default_rng(k)
    drawn = {}
    for k in range(2000):
        reseed(k)
        drawn[k] = exact_return(tree, env, lay, table, enumerate_episodes=False)["return"]
        if drawn[k] == 1.0:
            break
    lucky = [k for k, v in drawn.items() if v == 1.0]
    unlucky = [k for k, v in drawn.items() if v == 0.0]
    assert lucky and unlucky, drawn
    reseed(lucky[0])
    score, ok, reads = checkpoint_score(tree, env, lay, table, optimum)
    assert score == pytest.approx(exact["return"], abs=1e-12) and not ok and not reads
    assert _first_optimal([(10, score)], optimum) is None
    reseed(unlucky[0])
    assert checkpoint_score(tree, env, lay, table, optimum) == (0.0, False, False)


def test_a_tree_that_steps_optimally_every_way_is_proved_optimal():
    # proves_optimal follows every way the frozen tree's ties break, step by step, and stops at
    # the first step that loses against the optimum: a CliffWalking tree trained for 60
    # episodes is optimal (every way), an untrained one is not; the proof's verdict agrees
    # with the full exact score
    from b3py.runs.gym.scenario import shipped_tree
    from b3py.runs.gym.training import checkpoint_score, proves_optimal
    env, lay = layout_of("CliffWalking-v1")
    table = as_table(env)
    optimum = table.optimum(lay.max_steps)
    assert optimum == -13
    fresh = b3py.gym.load(shipped_tree("CliffWalking-v1"), seed=4)
    assert proves_optimal(fresh, env, lay, table) is False
    tree = b3py.gym.load(shipped_tree("CliffWalking-v1"), seed=4)
    world = GymWorld(lay, env)
    bb = Blackboard()
    for e in range(60):
        run_episode(tree, world, e, bb)
    assert proves_optimal(tree, env, lay, table) is True
    exact = exact_return(tree, env, lay, table)
    assert exact["sampled"] == 0 and exact["return"] == pytest.approx(-13, abs=1e-9)
    assert checkpoint_score(tree, env, lay, table, optimum) == (-13, True, False)
    assert proves_optimal(tree, env, lay, table, budget=3) is None  # (too many states)
    from b3py.runs.gym import training
    old, training.PROOF_CELLS = training.PROOF_CELLS, 100  # (Q* by steps left too big to keep)
    try:
        assert proves_optimal(tree, env, lay, table) is None
        assert checkpoint_score(tree, env, lay, table, optimum) == (-13, True, False)
    finally:
        training.PROOF_CELLS = old


def test_a_checkpoint_with_the_greedy_choices_of_one_proved_optimal_is_not_scored_again(
        monkeypatch):
    # a frozen tree's behaviour depends only on each learning node's greedy (tied-best)
    # choices by state; once a checkpoint is proved optimal, the next ones with the same
    # choices are optimal too: the curve is the same as when every checkpoint is scored anew
    from b3py.runs.gym import training
    st = GymSettings(env="CliffWalking-v1", tree=str(TREES / "cliffwalking.json"), episodes=80,
                     trials=1, seed=1000, eval_every=10)
    data, _warnings = training.prepare(st)
    calls = []
    real = training.checkpoint_score

    def counted(*a):
        calls.append(1)
        return real(*a)
    monkeypatch.setattr(training, "checkpoint_score", counted)
    cached = training.run_trial(st, 0, data)["tree"]
    n_cached = len(calls)
    monkeypatch.setattr(training, "policy_key", lambda nodes: object())  # (never the same)
    calls.clear()
    fresh = training.run_trial(st, 0, data)["tree"]
    assert len(calls) == 7 and n_cached < 7
    for k in ("curve", "first_optimal", "final", "checkpoint_draws"):
        assert cached[k] == fresh[k], k
    assert cached["first_optimal"] is not None


def test_a_masked_nodes_policy_key_holds_the_order_of_its_values():
    # with an action mask, the best allowed choice depends on the whole order of a state's
    # values: two tables with the same best choice but another order are two policies
    from b3py.runs.gym.training import policy_key
    plain = b3py.LearningAction(id="p", actions="a,b,c")
    masked = b3py.LearningAction(id="m", actions="a,b,c", allowed="target.allowed")
    b3py.BehaviorTree(b3py.Sequence([plain, masked]))  # (the nodes' properties are set)
    for node, apart in ((plain, False), (masked, True)):
        node.q[(0,)] = [0.0, -1.0, -2.0]
        one = policy_key([node])
        node.q[(0,)] = [0.0, -2.0, -1.0]
        assert (policy_key([node]) != one) is apart, node
        node.q[(0,)] = [5.0, -3.0, -4.0]  # (the same order as the first: the same key)
        assert policy_key([node]) == one


def test_a_merged_search_goes_deeper_than_the_interpreters_recursion():
    # scoring an undertrained tree searched episodes thousands of ticks deep (the tree idles
    # between steps) and raised RecursionError, a traceback from `b3py trials`, once an
    # episode passed some 1,700 ticks: the search keeps its own stack now. Here every step
    # follows 50 idle ticks, 100 steps an episode: 5,100 ticks deep, under a recursion limit
    # the old search could not have gone 300 ticks under
    import sys

    from b3py.classic.registry import Registry
    from b3py.core.node import Action
    from b3py.core.status import RUNNING, SUCCESS
    from b3py.runs.gym.nodes import NODES
    from b3py.runs.gym.ties import merged_episode
    from b3py.runs.gym.training import _ModelEnv

    class Idle(Action):
        """RUNNING for 50 ticks, then SUCCESS."""

        def tick(self, tick):
            mem = tick.memory(self)
            mem["n"] = n = mem.get("n", 0) + 1
            if n <= 50:
                return RUNNING
            mem["n"] = 0
            return SUCCESS

    doc = {"title": "idler", "root": "s", "nodes": {
        "s": {"id": "s", "name": "MemSequence", "children": ["i", "r"]},
        "i": {"id": "i", "name": "Idle"},
        "r": {"id": "r", "name": "Step", "properties": {"action": "right"}}}}
    tree = b3py.load(doc, Registry([*NODES, Idle]))
    env, lay = layout_of("FrozenLake-v1", is_slippery=False)
    assert lay.max_steps == 100
    model = _ModelEnv(env, lay.max_steps)
    world = GymWorld(lay, model)
    old = sys.getrecursionlimit()
    depth = len(__import__("inspect").stack(0))
    sys.setrecursionlimit(depth + 900)
    try:
        # right along the top row, then into the wall until the time limit: no reward
        assert merged_episode(tree, world, model, [], 0, budget=10_000) == 0.0
    finally:
        sys.setrecursionlimit(old)
    assert world.steps == 100 and world.truncated


def _trained_taxi():
    """A Taxi tree trained 100 episodes (seed 1), and a table of its first 20 starts."""
    from b3py.runs.gym.scenario import shipped_tree
    env, lay = layout_of("Taxi-v4")
    table = as_table(env)
    starts = table.starts()[:20]
    table.starts = lambda: starts
    tree = b3py.gym.load(shipped_tree("Taxi-v4"), seed=1)
    world = GymWorld(lay, env)
    bb = Blackboard()
    for e in range(100):
        run_episode(tree, world, e, bb)
    return tree, env, lay, table


def test_one_exact_score_searches_a_bounded_number_of_states(monkeypatch):
    # a tree that has learnt little wanders, and each start of Taxi could search TIE_STATES
    # states tick by tick: an undertrained tree's score took minutes. All the starts of one
    # score share SCORE_STATES; past it a start is one draw of its ties, counted in `sampled`
    from b3py.learning.nodes import learning_nodes
    from b3py.runs.gym import training
    tree, env, lay, table = _trained_taxi()  # (its ties meet: five starts searched tick by tick)
    assert learning_nodes(tree)
    searched = []
    real = training.merged_episode

    def counted(*a, **k):  # (what each search visits, added to its caller's count too)
        args = list(a)
        theirs = args.pop(7) if len(args) > 7 else k.pop("spent", None)
        spent = [0]
        out = real(*args, spent=spent, **k)
        searched.append(spent[0])
        if theirs is not None:
            theirs[0] += spent[0]
        return out
    monkeypatch.setattr(training, "merged_episode", counted)
    monkeypatch.setattr(training, "SCORE_STATES", 10**9)
    full = exact_return(tree, env, lay, table)
    assert len(searched) >= 3 and sum(searched) > 60 and full["sampled"] == 0, \
        "the test needs starts that are searched tick by tick"
    searched.clear()
    monkeypatch.setattr(training, "SCORE_STATES", 60)
    capped = exact_return(tree, env, lay, table)
    assert 0 < sum(searched) <= 60
    assert capped["sampled"] > 0


def _searched_taxi(monkeypatch):
    """``_trained_taxi``, and whether each tick-by-tick search found its start's value."""
    from b3py.runs.gym import training
    tree, env, lay, table = _trained_taxi()
    searched = []
    real = training.merged_episode

    def counted(*a, **k):
        out = real(*a, **k)
        searched.append(out is not None)
        return out
    monkeypatch.setattr(training, "merged_episode", counted)
    return tree, env, lay, table, searched


def test_a_start_that_needs_a_larger_search_gets_it_in_a_later_pass(monkeypatch):
    # each start is first searched with a small share, and the starts that needed more again
    # with four times as much: the score is the one a single large search gives, exactly
    from b3py.runs.gym import training
    tree, env, lay, table, searched = _searched_taxi(monkeypatch)
    whole = exact_return(tree, env, lay, table)
    assert whole["sampled"] == 0 and any(searched)
    once = len(searched)
    searched.clear()
    monkeypatch.setattr(training, "FIRST_SEARCH", 8)  # (1/4 of what any start needs, at most)
    monkeypatch.setattr(training, "HOPELESS", (10**9, 1))
    staged = exact_return(tree, env, lay, table)
    assert staged == whole
    assert len(searched) > once and not all(searched)  # (first searches failed, later found)


def test_the_search_stops_when_its_first_tries_mostly_fail(monkeypatch):
    # a tree that has learnt little wanders: its searches fail and each failure costs its whole
    # share; after HOPELESS[0] tries finding fewer than 1 in HOPELESS[1], the rest are drawn
    from b3py.runs.gym import training
    tree, env, lay, table, searched = _searched_taxi(monkeypatch)
    monkeypatch.setattr(training, "TIE_STATES", 2)  # (every search fails)
    monkeypatch.setattr(training, "FIRST_SEARCH", 2)
    monkeypatch.setattr(training, "HOPELESS", (3, 4))
    r = exact_return(tree, env, lay, table, prove=False)
    assert searched == [False] * 3
    assert r["sampled"] >= 3


def test_an_agents_memory_is_copied_as_deepcopy_copies_it():
    # the tie search copies an agent's memory at every state it visits; its own copier (five
    # times deepcopy's speed on plain values) gives what deepcopy gives: shared lists stay one,
    # the tree's nodes are shared, anything else is deepcopy's
    import copy

    from b3py.runs.gym.ties import _copied
    node = object()
    shared = [1, 2]
    v = {"a": shared, "b": shared, "t": (1, "x"), "u": (shared, 3), "n": node,
         "arr": np.arange(3), "d": {"k": [None, 2.5]}}
    got = _copied(v, {id(node): node})
    assert got == {**v, "arr": got["arr"]} and (got["arr"] == v["arr"]).all()
    assert got["a"] is got["b"] and got["a"] is not shared and got["u"][0] is got["a"]
    assert got["t"] is v["t"] and got["n"] is node and got["arr"] is not v["arr"]
    assert got["d"] is not v["d"] and got["d"]["k"] is not v["d"]["k"]
    want = copy.deepcopy(v, {id(node): node})
    assert repr(got) == repr(want)
    got["a"].append(3)
    assert shared == [1, 2]


def test_breaking_ties_every_way_gives_up_after_one_run_when_its_ties_alone_are_too_many():
    # a run that meets ties of 2, 3 and 4 choices has at least 1 + 1 + 2 + 3 = 7 ways (each
    # other choice at each tie starts another): past a limit of 6 that is known at the third
    # tie of the first run, which stops there (an undertrained tree's first episode was run to
    # its end first); within it every way runs, and the answer is the same as running them all
    from types import SimpleNamespace

    from b3py.runs.gym.ties import every_tie_break
    node = SimpleNamespace(_ties=None)
    runs = []
    picks = []

    def run():
        got = []
        for k in (2, 3, 4):
            got.append(node._ties.pick(node, k))
            picks.append(k)
        runs.append(tuple(got))
        return sum(got)
    assert every_tie_break([node], run, 6) is None and runs == [] and picks == [2, 3]
    assert node._ties is None
    runs.clear()
    ways = every_tie_break([node], run, 24)
    assert len(runs) == 24 == len(set(runs)) and len(ways) == 24
    assert sum(p for p, _ in ways) == pytest.approx(1.0)
    runs.clear()
    # at a limit of 23, once 21 ways have run, the choices not yet taken at the ties of the
    # 21st make 3 more at least: 24 > 23 is known there, without running the 22nd and 23rd
    assert every_tie_break([node], run, 23) is None and len(runs) == 21
    assert node._ties is None


def test_a_gym_trials_load_warning_is_one_line_of_its_own(tmp_path):
    # a property the node's class does not have is a warning: `b3py trials --scenario gym:`
    # printed it as Python's warnings do (the loader's file and source line), once per
    # process; it is the one grouped line every other command prints now
    doc = json.loads((TREES / "frozenlake.json").read_text())
    nid = next(k for k, n in doc["nodes"].items() if n["name"] == "LearningAction")
    doc["nodes"][nid]["properties"]["alpah"] = 0.5
    f = tmp_path / "typo.json"
    f.write_text(json.dumps(doc))
    for jobs in ("1", "2"):
        p = run_cli("trials", str(f), "--scenario", "gym:FrozenLake-v1", "--episodes", "2",
                    "--trials", "2", "--jobs", jobs, "-q", "--no-plot", "--out",
                    str(tmp_path / f"out{jobs}"))
        assert p.returncode == 0, p.stderr
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        assert lines == [f"{f}:/nodes/{nid}/properties/alpah: warning: LearningAction has no "
                         f"property 'alpah': nothing reads it" + lines[0].split(
                             "nothing reads it", 1)[1]], p.stderr
        assert "LoadWarning" not in p.stderr and "loader.py" not in p.stderr


def test_validate_registers_a_scenarios_own_nodes():
    # the shipped gym trees use the gym scenarios' leaves (Step, TaxiAt, ObsIs): `b3py validate`
    # alone does not know them and says how to register them; --scenario registers them
    taxi = str(TREES / "taxi-maxq.json")
    p = run_cli("validate", taxi)
    assert p.returncode == 2 and "unknown node name 'TaxiAt'" in p.stdout
    assert "--scenario NAME" in p.stdout
    p = run_cli("validate", taxi, "--scenario", "gym:Taxi-v4")
    assert p.returncode == 0 and p.stdout.strip() == f"{taxi}: ok (editor-0.3 tree)", p.stdout
    fire = str(TREES / "fire-scenario-2.json")
    assert run_cli("validate", fire, "--scenario", "fire-2").returncode == 0
    p = run_cli("validate", fire, "--scenario", "fire-9")
    assert p.returncode == 2 and "unknown scenario 'fire-9'" in p.stderr


def _one_state_tree(tmp_path, actions: str = "0,1"):
    """A learning action over ``actions`` with no state: its greedy policy is one action."""
    data = json.loads((TREES / "frozenlake.json").read_text())
    props = data["nodes"][data["root"]]["properties"]
    props.update(actions=actions, state="", epsilon=0.3)
    data["properties"] = {}
    path = tmp_path / "one.json"
    path.write_text(json.dumps(data))
    return path


def test_an_array_observation_is_named_part_by_part():
    env, lay = layout_of("CartPole-v1")
    assert lay.parts == ("obs0", "obs1", "obs2", "obs3")
    world = GymWorld(lay, env)
    obs = world.reset(3)
    assert (world.obs0, world.obs3) == (float(obs[0]), float(obs[3]))
    assert isinstance(world.obs2, float)
    p = run_cli("tick", str(TREES / "frozenlake.json"), "--scenario", "gym:CartPole-v1")
    assert p.returncode == 1 and "has no 'row' (read as target.row)" in p.stderr, p.stderr


def test_an_environment_without_a_table_is_scored_by_sampled_episodes(tmp_path):
    """CartPole has no transition table: the report says its scores are sampled, and the final
    one is the mean return of the frozen greedy tree over the trial's evaluation seeds."""
    tree = _one_state_tree(tmp_path)
    out = tmp_path / "out"
    args = ("trials", str(tree), "--scenario", "gym:CartPole-v1", "--episodes", "30",
            "--trials", "2", "--eval-every", "10", "--eval-episodes", "7", "-q", "--no-plot")
    p = run_cli(*args, "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "no transition table" in p.stdout and "sampled" in p.stdout, p.stdout
    rep = json.loads((out / "report.json").read_text())
    assert list(schemas.check(rep, "gym-report.schema.json", "report.json")) == []
    assert rep["scoring"] == "sampled" and rep["optimum"] is None
    assert (out / "curves.csv").read_text().splitlines()[0] == "arm,trial,episode,sampled_return"
    for i, t in enumerate(rep["arms"]["tree"]["trials"]):
        assert [e for e, _ in t["curve"]] == [10, 20, 30]
        q = json.loads((out / "qtables" / f"trial-{i:03d}.json").read_text())
        (entry,) = q["nodes"].values()
        (state,) = entry["states"]
        best = int(entry["actions"][int(np.argmax(state["q"]))])
        assert len(set(state["q"])) == 2  # (no tie: the greedy policy is that one action)
        # the trial's evaluation episodes: its seed sequence's fourth stream (docs/gym.md)
        ss = np.random.SeedSequence(0, spawn_key=(i,))
        ss.spawn(3)
        seeds = [int(x) for x in ss.spawn(1)[0].generate_state(7, np.uint32)]
        env = gym.make("CartPole-v1")
        rets = []
        for seed in seeds:
            env.reset(seed=seed)
            ret, done = 0.0, False
            while not done:
                _, r, term, trunc, _ = env.step(best)
                ret, done = ret + r, term or trunc
            rets.append(ret)
        assert t["final"] == pytest.approx(np.mean(rets), abs=1e-12), (t, rets)
        assert t["final_se"] == pytest.approx(np.std(rets, ddof=1) / 7 ** 0.5, abs=1e-12)
    again = tmp_path / "again"  # one report, whatever runs it
    assert run_cli(*args, "--out", str(again), "--jobs", "2").returncode == 0
    rep2 = json.loads((again / "report.json").read_text())
    for r in (rep, rep2):
        for a in r["arms"].values():
            a.pop("cpu_seconds")
    assert rep == rep2


def test_an_unknown_environment_is_named_before_any_tree_is_looked_for():
    for args in (["tick", "--scenario", "gym:Taxy-v4"], ["trials", "--scenario", "gym:Taxy-v4"]):
        p = run_cli(*args)
        assert p.returncode == 2, p.stdout
        assert "Environment `Taxy` doesn't exist" in p.stderr, p.stderr
        assert "ships no tree" not in p.stderr and p.stderr.lower().count("did you mean") == 1, \
            p.stderr


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_keeps_the_finished_gym_trials(tmp_path, jobs):
    """`trials --help` says Ctrl-C keeps the finished trials; a gym run lost them all."""
    import os
    import signal
    import subprocess
    import sys
    out = tmp_path / "o"
    code = ("import sys; from b3py.cli.main import main; sys.argv = ['b3py', 'trials', "
            "'--scenario', 'gym:CliffWalking-v1', '--episodes', '40', '--trials', '100000', "
            f"'--jobs', '{jobs}', '--no-plot', '--out', {str(out)!r}]; main()")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env={**os.environ}, cwd=tmp_path,
                         start_new_session=True)
    for line in p.stderr:  # some trials have finished
        if line.startswith("trials: 2/"):
            break
    os.killpg(p.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr and "the report holds the finished trials only" in stderr
    rep = json.loads((out / "report.json").read_text())
    assert list(schemas.check(rep, "gym-report.schema.json", "report.json")) == []
    n = len(rep["arms"]["tree"]["trials"])
    assert rep["interrupted"] is True and 2 <= n < 100000
    assert f"(interrupted: {n} of 100000 trials finished)" in stdout
    assert len(list((out / "qtables").glob("*.json"))) == n


def test_trace_trial_writes_the_reports_trial_of_a_gym_scenario(tmp_path):
    """--trace-trial N was "not available with a gym scenario": it now writes trial N's
    learning episodes (each episode's end a closed line), the report's very trial."""
    args = ("trials", "--scenario", "gym:CliffWalking-v1", "--episodes", "20", "--trials", "2",
            "--eval-every", "10", "-q", "--no-plot")
    p = run_cli(*args, "--trace-trial", "1", "--out", str(tmp_path / "t"))
    assert p.returncode == 0, p.stderr
    assert "trace-trial-001.jsonl" in p.stdout
    lines = [json.loads(x) for x in (tmp_path / "t" / "trace-trial-001.jsonl").read_text()
             .splitlines()]
    assert lines[0]["format"] == "b3py-trace"
    assert sum(1 for x in lines[1:] if x.get("closed")) == 20  # (one closed line an episode)
    q = json.loads((tmp_path / "t" / "qtables" / "trial-001.json").read_text())
    (node,) = q["nodes"].values()
    decisions = sum(len(x.get("decisions", [])) for x in lines[1:])
    assert decisions == node["decisions"] > 0  # (the scores' ticks are not in it)
    rep = json.loads((tmp_path / "t" / "report.json").read_text())
    steps = rep["arms"]["tree"]["trials"][1]["steps"]
    assert len([x for x in lines[1:] if not x.get("closed")]) == steps
    assert run_cli(*args, "--out", str(tmp_path / "u")).returncode == 0
    plain = json.loads((tmp_path / "u" / "report.json").read_text())
    for r in (rep, plain):
        for a in r["arms"].values():
            a.pop("cpu_seconds")
    assert rep == plain  # (tracing changed nothing)
    p = run_cli(*args, "--trace-trial", "2", "--out", str(tmp_path / "v"))
    assert p.returncode == 2 and "2 is not a trial of this run (0 to 1)" in p.stderr


def test_an_agent_refuses_a_second_act_and_warns_of_another_environment():
    import warnings

    from b3py.runs.gym.scenario import shipped_tree
    env = gym.make("Taxi-v4")
    tree = b3py.gym.load(shipped_tree("Taxi-v4"))
    agent = b3py.gym.Agent(tree, env, seed=0)
    obs, _ = env.reset(seed=1)
    agent.reset(obs)
    obs, r, term, trunc, _ = env.step(agent.act(obs))
    with pytest.raises(b3py.TreeError, match=r"act\(\) again before observe\(\)"):
        agent.act(obs)
    agent.observe(r, term, trunc, obs)
    agent.act(obs)  # (after its observe: fine)
    agent.close()
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        b3py.gym.Agent(tree, gym.make("Taxi-v4", is_rainy=True))  # (a variant: no warning)
        assert got == []
        b3py.gym.Agent(tree, gym.make("CliffWalking-v1"))
    assert [w.category for w in got] == [b3py.LoadWarning]
    assert "is for Taxi-v4 (its env property), the environment given is CliffWalking-v1" in \
        str(got[0].message)


def test_a_sweep_of_an_environment_without_a_table_writes_a_best_yaml_that_runs(tmp_path):
    """best.yaml always said `baseline: flat-q`, which CartPole's array observation refuses:
    the sweep's own experiment did not run."""
    tree = _one_state_tree(tmp_path)
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"scenario: gym:CartPole-v1\ntree: {tree.name}\nepisodes: 4\n"
                     "trials_per_point: 1\nseed: 0\nbudget: {points: 2}\nobjective: return\n"
                     "train_seeds: [0]\nholdout_seeds: {from: 1, to: 1}\nholdout_trials: 1\n"
                     "space:\n  Move:\n    alpha: {low: 0.1, high: 1.0}\n")
    p = run_cli("sweep", str(sweep), "--out", str(tmp_path / "sw"), "--no-plot")
    assert p.returncode == 0, p.stderr
    best = (tmp_path / "sw" / "best.yaml").read_text()
    assert "baseline" not in best, best
    p = run_cli("trials", str(tmp_path / "sw" / "best.yaml"), "-q", "--no-plot")
    assert p.returncode == 0 and "no transition table" in p.stdout, p.stderr


def test_a_keyword_argument_may_be_a_json_list():
    """`gym:FrozenLake-v1,desc=["SF","FG"]` (a map of one's own) was split at the list's
    comma: "'"FG"]' is not key=value"."""
    spec = EnvSpec.parse('FrozenLake-v1,desc=["SF", "FG"],is_slippery=false')
    assert spec.kwargs == {"desc": ["SF", "FG"], "is_slippery": False}
    assert EnvSpec.parse(str(spec)).kwargs == spec.kwargs
    assert EnvSpec.parse('Taxi-v4,name="a,b"').kwargs == {"name": "a,b"}
    env = spec.make()
    assert env.unwrapped.desc.shape == (2, 2)
    p = run_cli("tick", "--scenario", 'gym:FrozenLake-v1,desc=["SF","FG"],is_slippery=false',
                "--ticks", "3")
    assert p.returncode == 0 and "(row 1, col 1)" in p.stdout, p.stdout + p.stderr
