"""b3py sweep: real Optuna studies in SQLite, real worker processes, a real Dask cluster.

Nothing is mocked: the sweeps run the fire-2 scenario's trials; the cluster is a Dask
``LocalCluster`` of two worker processes started and stopped here; the kills are SIGKILLs.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml

from b3py import sweep as sw

B3PY = [sys.executable, "-c", "import sys; sys.argv[0] = 'b3py'; from b3py._entry import main; "
        "main()"]

SMALL = """\
scenario: fire-2
tree: fire-scenario-2.json
iterations: 80
trials_per_point: 4
seed: 3
sampler: tpe
startup_points: 4
batch: 3
budget: {points: 9}
train_seeds: [0]
holdout_seeds: [5, 6]
holdout_trials: 3
prune: {every: 2, startup_points: 3}
space:
  Choose a behaviour:
    alpha: {low: 0.05, high: 0.9, log: true}
    epsilon: {low: 0.001, high: 0.3, log: true}
  Use extinguisher:
    epsilon: [0.005, 0.05]
"""


def b3py(*args: str, cwd: Path, timeout: float = 300, check: bool = True
         ) -> subprocess.CompletedProcess:
    p = subprocess.run([*B3PY, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if check:
        assert p.returncode == 0, f"b3py {' '.join(args)} exited {p.returncode}:\n{p.stderr}"
    return p


def sweep_file(tmp: Path, text: str = SMALL, name: str = "s.yaml", **changes: object) -> Path:
    cfg = yaml.safe_load(text)
    cfg.update(changes)
    for k in [k for k, v in changes.items() if v is None]:  # None: leave the setting out
        del cfg[k]
    p = tmp / name
    p.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return p


def states(db: Path) -> dict[int, tuple[str, str | None]]:
    """Each point's state and completion time, read straight from the study's SQLite file."""
    if not db.exists():
        return {}
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            rows = con.execute("SELECT number, state, datetime_complete FROM trials").fetchall()
        finally:
            con.close()
    except sqlite3.OperationalError:  # the schema is being created
        return {}
    return {n: (s, d) for n, s, d in rows}


@pytest.fixture(scope="module")
def cluster():
    import distributed  # the sweep extra is part of the test set-up: missing, the tests fail
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=None)
    try:
        yield c
    finally:
        c.close()


def test_same_result_on_one_process_two_and_a_cluster(tmp_path, cluster):
    f = sweep_file(tmp_path)
    outs = {}
    for label, extra in (("j1", ["--jobs", "1"]), ("j2", ["--jobs", "2"]),
                         ("dask", ["--cluster", cluster.scheduler_address])):
        out = tmp_path / label
        p = b3py("sweep", str(f), "--out", str(out), "--no-plot", "-q", *extra, cwd=tmp_path)
        assert "best point" in p.stdout, p.stdout
        outs[label] = (out / "sweep.json").read_text()
    assert outs["j1"] == outs["j2"] == outs["dask"]
    res = json.loads(outs["j1"])
    assert res["complete"] and res["points_done"] == 9
    assert [p["number"] for p in res["points"]] == list(range(9))
    assert all(p["state"] in ("complete", "pruned") for p in res["points"])
    assert any(p["state"] == "pruned" for p in res["points"]), "the pruner never ran"
    # the best point is the best complete point, and its held-out rows are of the stated seeds
    best = max((p for p in res["points"] if p["state"] == "complete"),
               key=lambda p: (p["value"], -p["number"]))
    assert res["best"]["number"] == best["number"]
    assert len(res["holdout"]["best"]["per_seed"]) == 2
    assert res["holdout"]["tree"]["settings"]["Choose a behaviour/alpha"] == 0.3


def test_pruning_and_values_follow_the_trials(tmp_path):
    """A point's objective is the mean of the report's accuracies over its trials: the same
    number `b3py trials` computes for the same settings and seeds."""
    from b3py import trials as tr
    f = sweep_file(tmp_path, prune=None, **{"budget": {"points": 3}})
    b3py("sweep", str(f), "--out", str(tmp_path / "o"), "--no-plot", "-q", cwd=tmp_path)
    res = json.loads((tmp_path / "o" / "sweep.json").read_text())
    p = res["points"][1]
    settings = tr.Settings(tree=res["sweep"]["tree"], scenario="fire-2", trials=4, iterations=80,
                           seed=0, overrides=sw.overrides_of(p["params"]))
    run = tr.run(settings)
    table = tr.mean_table(run["results"], "learning", ("save victim", "use extinguisher",
                                                      "change room"))
    assert p["value"] == pytest.approx(sum(table.values()) / 3, abs=1e-12)


def test_sigkill_mid_sweep_then_resume_equals_an_uninterrupted_run(tmp_path):
    f = sweep_file(tmp_path, iterations=300, budget={"points": 12}, trials_per_point=6,
                   prune={"every": 3, "startup_points": 3})
    ref = tmp_path / "ref"
    b3py("sweep", str(f), "--out", str(ref), "--no-plot", "-q", cwd=tmp_path)
    out = tmp_path / "killed"
    db = out / sw.DB
    proc = subprocess.Popen([*B3PY, "sweep", str(f), "--out", str(out), "--no-plot", "-q"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        done = [n for n, (s, _) in states(db).items() if s in ("COMPLETE", "PRUNED")]
        if len(done) >= 4:
            break
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = states(db)
    finished = {n: d for n, (s, d) in before.items() if s in ("COMPLETE", "PRUNED")}
    assert 4 <= len(finished) < 12, before
    assert not (out / "sweep.json").exists()
    p = b3py("sweep", str(f), "--out", str(out), "--no-plot", cwd=tmp_path)
    assert f"({len(finished)} done)" in p.stderr
    after = states(db)
    assert sorted(after) == list(range(12))  # every point once
    for n in finished:  # the finished points were not run again (same state, same time)
        assert after[n] == before[n]
    for n in finished:
        assert f"point {n}:" not in p.stderr
    assert (out / "sweep.json").read_text() == (ref / "sweep.json").read_text()


def test_worker_killed_mid_point_on_the_cluster(tmp_path, cluster):
    from distributed import Client
    f = sweep_file(tmp_path, iterations=300, budget={"points": 6}, trials_per_point=6,
                   prune=None)
    ref = tmp_path / "ref"
    b3py("sweep", str(f), "--out", str(ref), "--no-plot", "-q", cwd=tmp_path)
    out = tmp_path / "c"
    client = Client(cluster.scheduler_address)
    try:
        pids = client.run(os.getpid)
        proc = subprocess.Popen([*B3PY, "sweep", str(f), "--out", str(out), "--no-plot", "-q",
                                 "--cluster", cluster.scheduler_address], cwd=tmp_path,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not any(
                s == "COMPLETE" for s, _ in states(out / sw.DB).values()):
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before a worker could be killed"
        victim = sorted(pids.values())[0]
        os.kill(victim, signal.SIGKILL)
        assert proc.wait(timeout=300) == 0, proc.stderr.read().decode()
        client.wait_for_workers(2, timeout=60)
        assert victim not in client.run(os.getpid).values()  # the nanny started a new one
    finally:
        client.close()
    assert (out / "sweep.json").read_text() == (ref / "sweep.json").read_text()


def test_trials_on_the_cluster_equal_local_trials(tmp_path, cluster):
    rows = {}
    for label, extra in (("local", []), ("dask", ["--cluster", cluster.scheduler_address])):
        b3py("trials", "--scenario", "fire-2", "--trials", "4", "--iterations", "60",
             "--no-plot", "-q", "--out", str(tmp_path / label), *extra, cwd=tmp_path)
        rep = json.loads((tmp_path / label / "report.json").read_text())
        rows[label] = (rep["mean"], rep["curves"])
        qt = sorted(p.name for p in (tmp_path / label / "qtables").iterdir())
        assert qt == [f"trial-{i:03d}.json" for i in range(4)]
    assert rows["local"] == rows["dask"]


def test_rerun_of_a_finished_sweep_runs_nothing_and_more_points_continue(tmp_path):
    f = sweep_file(tmp_path, budget={"points": 4}, prune=None)
    out = tmp_path / "o"
    b3py("sweep", str(f), "--out", str(out), "--no-plot", cwd=tmp_path)
    first = states(out / sw.DB)
    p = b3py("sweep", str(f), "--out", str(out), "--no-plot", cwd=tmp_path)
    assert "point " not in p.stderr.replace("best point", "")
    assert states(out / sw.DB) == first
    sweep_file(tmp_path, budget={"points": 6}, prune=None)  # the same sweep, a larger budget
    p = b3py("sweep", str(f), "--out", str(out), "--no-plot", cwd=tmp_path)
    now = states(out / sw.DB)
    assert sorted(now) == list(range(6)) and all(now[n] == first[n] for n in first)
    # --report rewrites the files from the study alone; --resume continues from the folder
    (out / "sweep.md").unlink()
    b3py("sweep", "--report", str(out), cwd=tmp_path)
    assert "## Held-out evaluation" in (out / "sweep.md").read_text()
    b3py("sweep", "--resume", str(out), "--no-plot", cwd=tmp_path)
    assert states(out / sw.DB) == now


def test_another_sweep_in_the_same_folder_is_refused(tmp_path):
    f = sweep_file(tmp_path, budget={"points": 2})
    out = tmp_path / "o"
    b3py("sweep", str(f), "--out", str(out), "--no-plot", "-q", cwd=tmp_path)
    g = sweep_file(tmp_path, name="g.yaml", seed=4, budget={"points": 2})
    p = b3py("sweep", str(g), "--out", str(out), "--no-plot", "-q", cwd=tmp_path, check=False)
    assert p.returncode == 2
    assert "this study was started by another sweep (differs in: seed)" in p.stderr
    assert "Traceback" not in p.stderr


def test_best_yaml_runs_as_an_experiment_with_the_best_settings(tmp_path):
    f = sweep_file(tmp_path, budget={"points": 3})
    out = tmp_path / "o"
    b3py("sweep", str(f), "--out", str(out), "-q", cwd=tmp_path)
    res = json.loads((out / "sweep.json").read_text())
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert best["overrides"] == res["best"]["overrides"]
    assert best["seed"] == 5 and best["trials"] == 3
    p = b3py("trials", str(out / "best.yaml"), "--no-plot", "-q", "--trials", "2",
             "--iterations", "40", cwd=tmp_path)
    assert "wrote" in p.stdout
    v = b3py("validate", str(out / "sweep.json"), str(f), cwd=tmp_path)
    assert "ok (b3py sweep result)" in v.stdout and "ok (sweep file)" in v.stdout
    md = (out / "sweep.md").read_text()
    assert "the tree's own" in md and "objective.png" in md
    assert (out / "objective.png").stat().st_size > 1000


def test_every_problem_of_a_sweep_file_in_one_pass(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(textwrap.dedent("""\
        scenario: fire-2
        objective: meen
        train_seeds: [0, 1]
        holdout_seeds: {from: 1, to: 5}
        space:
          Use extinguisher:
            alpah: {low: 0.1, high: 0.5}
            epsilon: {low: 0.5, high: 0.1, log: true}
            gamma: {low: 0, high: 2}
            episodic: {low: 0, high: 1}
          Use extinguishr:
            alpha: [0.1, 0.2]
        """))
    for cmd in (["sweep", str(bad)], ["validate", str(bad)]):
        p = b3py(*cmd, cwd=tmp_path, check=False)
        assert p.returncode == 2 if cmd[0] == "sweep" else 1, p
        err = p.stderr + p.stdout
        for line in (
                "bad.yaml:/space/Use extinguisher/alpah: LearningAction 'Use extinguisher' has no "
                "property 'alpah'; did you mean 'alpha'",
                "bad.yaml:/space/Use extinguishr: no node has the title or id 'Use extinguishr'; "
                "did you mean 'Use extinguisher'?",
                "bad.yaml:/space/Use extinguisher/epsilon: low 0.5 is above high 0.1",
                "bad.yaml:/space/Use extinguisher/gamma/high: LearningAction.gamma: must be ≤ 1",
                "bad.yaml:/space/Use extinguisher/episodic: LearningAction.episodic takes true or "
                "false",
                "bad.yaml:/holdout_seeds: the held-out seeds must not be training seeds: 1 in both",
                "bad.yaml:/objective: 'meen' is not an objective of fire-2; did you mean 'mean'?"):
            assert line in err, err
        assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing was written


def test_without_the_extra_the_command_says_what_to_install(tmp_path):
    f = sweep_file(tmp_path)
    code = ("import sys; sys.modules['optuna'] = None; sys.modules['distributed'] = None; "
            "sys.argv = ['b3py'] + sys.argv[1:]; from b3py._entry import main; main()")
    for args in (["sweep", str(f)], ["trials", "--scenario", "fire-2", "--trials", "1",
                                     "--cluster", "tcp://127.0.0.1:1", "--out", "out"]):
        p = subprocess.run([sys.executable, "-c", code, *args], cwd=tmp_path,
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2, p.stderr
        assert "pip install 'b3py[sweep]'" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "out").exists()


def test_an_unreachable_cluster_is_a_clear_error(tmp_path):
    f = sweep_file(tmp_path)
    p = b3py("sweep", str(f), "--cluster", "tcp://127.0.0.1:9", "--out", "o", cwd=tmp_path,
             check=False, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "--cluster tcp://127.0.0.1:9: cannot reach a Dask scheduler there" in p.stderr
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "o").exists()  # refused before the folder or the study was made


def test_ctrl_c_stops_cleanly_and_the_same_command_continues(tmp_path):
    f = sweep_file(tmp_path, iterations=300, budget={"points": 15}, trials_per_point=6,
                   prune={"every": 3, "startup_points": 3})
    ref = tmp_path / "ref"
    b3py("sweep", str(f), "--out", str(ref), "--no-plot", "-q", "--jobs", "2", cwd=tmp_path)
    out = tmp_path / "o"
    proc = subprocess.Popen([*B3PY, "sweep", str(f), "--out", str(out), "--no-plot", "--jobs",
                             "2"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and sum(
            s in ("COMPLETE", "PRUNED") for s, _ in states(out / sw.DB).values()) < 2:
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "interrupted:" in stderr and "run the same command again to continue" in stderr
    assert "Traceback" not in stderr
    part = json.loads((out / "sweep.json").read_text())
    assert not part["complete"] and part["holdout"] is None
    assert not (out / ".b3py-lock").exists()
    b3py("sweep", str(f), "--out", str(out), "--no-plot", "-q", "--jobs", "2", cwd=tmp_path)
    assert (out / "sweep.json").read_text() == (ref / "sweep.json").read_text()


def test_a_shared_study_has_one_sweep_at_a_time(tmp_path):
    """--storage URL: the study lives in a database (here an SQLite URL, the same RDB code path
    as postgresql://); a second sweep on it while the first runs is refused; once the first
    stops, another folder (another machine) continues the same study."""
    f = sweep_file(tmp_path, iterations=300, budget={"points": 30}, trials_per_point=6,
                   prune=None)
    db = tmp_path / "shared.db"
    url = f"sqlite:///{db}"
    proc = subprocess.Popen([*B3PY, "sweep", str(f), "--out", str(tmp_path / "a"), "--storage",
                             url, "--no-plot", "-q"], cwd=tmp_path, stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not states(db):
        time.sleep(0.02)
    p = b3py("sweep", str(f), "--out", str(tmp_path / "b"), "--storage", url, "-q", cwd=tmp_path,
             check=False)
    assert proc.poll() is None, "the first sweep ended before the second started"
    assert p.returncode == 2, p.stderr
    assert f"another b3py sweep (process {proc.pid} on" in p.stderr
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130, proc.stderr.read()
    assert not (tmp_path / "a" / sw.DB).exists()  # the study is in the database
    before = {n: v for n, v in states(db).items() if v[0] == "COMPLETE"}
    assert 0 < len(before) < 30
    b3py("sweep", str(f), "--out", str(tmp_path / "b"), "--storage", url, "--no-plot", "-q",
         cwd=tmp_path)
    after = states(db)
    assert sorted(after) == list(range(30)) and all(after[n] == before[n] for n in before)
    assert json.loads((tmp_path / "b" / "sweep.json").read_text())["complete"]


def _free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_documented_scheduler_and_worker_commands(tmp_path):
    """docs/sweeps.md's recipe, on 127.0.0.1: `dask scheduler`, `dask worker ... --nworkers
    --nthreads 1` as separate processes, then `b3py sweep --cluster`: the same sweep.json as
    one local process."""
    dask = str(Path(sys.executable).parent / "dask")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    f = sweep_file(tmp_path, budget={"points": 6})
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen([dask, "worker", addr, "--nworkers", "2", "--nthreads",
                                       "1", "--no-dashboard"], cwd=tmp_path,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(addr, timeout="60s") as c:
            c.wait_for_workers(2, timeout=60)
        p = b3py("sweep", str(f), "--out", str(tmp_path / "c"), "--no-plot", "--cluster", addr,
                 cwd=tmp_path)
        assert f"on the Dask cluster at {addr} (2 workers)" in p.stderr
    finally:
        for pr in reversed(procs):
            pr.terminate()
        for pr in procs:
            pr.wait(timeout=30)
    b3py("sweep", str(f), "--out", str(tmp_path / "l"), "--no-plot", "-q", cwd=tmp_path)
    assert (tmp_path / "c" / "sweep.json").read_text() == (tmp_path / "l" / "sweep.json").read_text()


def test_storage_passwords_are_masked():
    assert sw._shown("postgresql://ann:s3cret@db:5432/b3py") == "postgresql://ann:***@db:5432/b3py"
    assert sw._shown("sqlite:////tmp/x.db") == "sqlite:////tmp/x.db"


def test_the_shipped_example_gives_what_the_readme_quotes(tmp_path):
    import re
    root = Path(__file__).resolve().parent.parent
    p = b3py("sweep", str(root / "trees" / "fire-2-sweep.yaml"), "--out", str(tmp_path / "o"),
             "--jobs", "2", "-q", "--no-plot", cwd=tmp_path)
    line = next(x for x in p.stdout.splitlines() if x.startswith("held-out seeds:"))
    readme = (root / "README.md").read_text()
    assert line in readme, (line, re.findall(r"held-out seeds:.*", readme))
    best = next(x for x in p.stdout.splitlines() if x.startswith("best point"))
    assert best in readme, best


def _run_api(tmp: Path, f: Path) -> dict:
    """A sweep through the Python API, in this process."""
    from b3py.pool import Pool
    spec, data, _ = sw.read_spec(f)
    out = tmp / "api"
    out.mkdir()
    s = sw.Sweep(spec, data, sw.sqlite_url(out))
    with Pool.open(1) as pool:
        s.search(pool)
        h = s.holdout(pool)
    s.release()
    return s.result(h)


def test_grid_sampler_visits_every_grid_point_once(tmp_path):
    f = sweep_file(tmp_path, sampler="grid", budget={"points": 100}, prune=None, space={
        "Choose a behaviour": {"epsilon": {"low": 0.01, "high": 0.03, "step": 0.01}},
        "Use extinguisher": {"epsilon": [0.005, 0.05]}})
    res = _run_api(tmp_path, f)
    assert res["sweep"]["points"] == 6  # capped at the grid's size
    seen = sorted((p["params"]["Choose a behaviour/epsilon"], p["params"]["Use extinguisher/epsilon"])
                  for p in res["points"])
    assert seen == sorted((a, b) for a in (0.01, 0.02, 0.03) for b in (0.005, 0.05))


def test_random_sampler_one_behaviour_objective_and_a_time_budget(tmp_path):
    from b3py import trials as tr
    f = sweep_file(tmp_path, sampler="random", objective="save victim", prune=None,
                   budget={"points": 50, "minutes": 1e-6})
    res = _run_api(tmp_path, f)
    # the time budget is spent at once: one batch (3 points) runs, then the best is evaluated
    assert res["points_done"] == 3 and not res["complete"]
    assert res["holdout"]["point"] == res["best"]["number"]
    p = res["points"][0]
    run = tr.run(tr.Settings(tree=res["sweep"]["tree"], scenario="fire-2", trials=4,
                             iterations=80, seed=0, overrides=sw.overrides_of(p["params"])))
    col = tr.mean_table(run["results"], "learning", ("save victim",))["save victim"]
    assert p["value"] == pytest.approx(col, abs=1e-12)


def test_a_shipped_sweep_file_is_found_by_name(tmp_path):
    p = b3py("sweep", "fire-2-sweep.yaml", "--trials-per-point", "1", cwd=tmp_path, check=False)
    assert p.returncode == 2  # its pruning step is a whole point of 1 trial: refused, by name
    assert "fire-2-sweep.yaml:/prune/every: 5 trials is a whole point (1 trials)" in p.stderr
    assert "trees" in p.stderr and not (tmp_path / "out").exists()


def test_a_scenario_of_your_own_from_the_command_line(tmp_path):
    (tmp_path / "myscn.py").write_text(
        "from b3py.scenarios.fire import FireScenario\n\n"
        "class Fire2(FireScenario):\n    def __init__(self):\n        super().__init__(2)\n")
    cfg = yaml.safe_load(SMALL)
    del cfg["scenario"]
    cfg["budget"] = {"points": 3}
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(cfg))
    p = b3py("sweep", str(f), "--out", "o", "-q", "--no-plot", cwd=tmp_path, check=False)
    assert p.returncode == 2 and "s.yaml:/scenario: no scenario" in p.stderr, p.stderr
    b3py("sweep", str(f), "--scenario", "myscn:Fire2", "--out", "o", "-q", "--no-plot",
         "--jobs", "2", cwd=tmp_path)
    res = json.loads((tmp_path / "o" / "sweep.json").read_text())
    assert res["sweep"]["scenario"] == "myscn:Fire2" and res["points_done"] == 3
    cfg["scenario"] = "myscn:Fire2"  # a file may not name code to run
    f.write_text(yaml.safe_dump(cfg))
    p = b3py("sweep", str(f), "--out", "o2", cwd=tmp_path, check=False)
    assert p.returncode == 2 and "give module:Class on the command line" in p.stderr


def test_a_point_whose_ask_was_cut_short_gets_the_parameters_it_was_drawing(tmp_path):
    """An ask writes one parameter at a time; a kill between two leaves a point half asked.
    The next run completes it with exactly what the interrupted ask was drawing: the result
    equals an uninterrupted sweep's."""
    from b3py.pool import Pool
    f = sweep_file(tmp_path, budget={"points": 6}, prune=None)
    spec, data, _ = sw.read_spec(f)

    def run(folder: str, cut: bool) -> dict:
        out = tmp_path / folder
        out.mkdir()
        s = sw.Sweep(spec, data, sw.sqlite_url(out))
        if cut:  # points 0 and 1 asked whole, point 2 killed after its first parameter
            s._ask_batch(0, 2)
            s.study.sampler = s._sampler(2)
            t = s.study.ask()
            name, dist = next(iter(s.dists.items()))
            t._suggest(name, dist)
            assert len(s.study.get_trials()[2].params) == 1
        with Pool.open(1) as pool:
            s.search(pool)
            h = s.holdout(pool)
        s.release()
        return s.result(h)

    whole, cut = run("whole", False), run("cut", True)
    assert cut["points"] == whole["points"] and cut["best"] == whole["best"]
    assert cut["holdout"] == whole["holdout"]


def test_ctrl_c_inside_a_storage_call_waits_for_the_call(tmp_path):
    """A KeyboardInterrupt raised inside an SQLAlchemy commit can leave a write transaction open
    (the next write then waits on this process's own lock): the study's storage holds Ctrl-C
    until the call has returned, then raises it; the storage still works afterwards."""
    optuna = pytest.importorskip("optuna")
    storage = optuna.storages.RDBStorage(f"sqlite:///{tmp_path / 's.db'}")
    study = optuna.create_study(storage=storage, study_name="s")
    inner = study._storage
    wrote = []

    class Interrupted:  # a storage whose write is hit by Ctrl-C half-way through
        def set_study_user_attr(self, study_id, key, value):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the signal has arrived: the write goes on regardless
            inner.set_study_user_attr(study_id, key, value)
            wrote.append(key)

        def __getattr__(self, name):
            return getattr(inner, name)

    study._storage = sw._Shielded(Interrupted())
    with pytest.raises(KeyboardInterrupt):
        study.set_user_attr("lease", {"pid": 1})
    assert wrote == ["lease"]
    study._storage = sw._Shielded(inner)
    study.set_user_attr("lease", None)  # no lock left behind: this returns at once
    assert optuna.load_study(study_name="s", storage=storage).user_attrs["lease"] is None
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
