"""The live debugger (issue 23): its engine and protocol driven as a script would drive them,
over real HTTP on 127.0.0.1, with the tree ticking in a thread of its own; the page in Debian's
chromium (test_debugger_page.py). A run changed interactively must equal the same run made
offline with the same changes injected through the Python API."""

from __future__ import annotations

import http.client
import io
import json
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

import b3py
import b3py.debug
from b3py.runs import scenarios
from b3py.traces.trace import Tracer, TraceWriter

ROOT = Path(__file__).resolve().parent.parent
TREE = ROOT / "trees" / "fire-scenario-2.json"
TICKS = 40


def fire(seed: int = 3):
    """A fire-2 run's parts, made anew each call: (tree, world)."""
    scn = scenarios.make("fire-2")
    reg = b3py.Registry()
    reg.add_from(scn.nodes())
    return b3py.load(str(TREE), reg, seed=seed), scn.reset(seed)


def step_of(world):
    def step(i):
        world.begin_tick()
        return world
    return step


def rerun(changes, ticks=TICKS, seed=3):
    tree, world = fire(seed)
    return b3py.debug.replay(tree, b3py.Blackboard(), changes, ticks, step=step_of(world))


def by_title(tree, title):
    return next(n for n in tree.nodes() if n.title == title)


class Client:
    """The protocol, as a script speaks it."""

    def __init__(self, port: int):
        self.base = f"http://127.0.0.1:{port}"
        self.version = -1

    def get(self, path):
        with urllib.request.urlopen(self.base + path, timeout=120) as r:
            return json.loads(r.read())

    def post(self, **msg):
        req = urllib.request.Request(self.base + "/api/command", data=json.dumps(msg).encode(),
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=600) as r:
                return json.loads(r.read())
        except urllib.error.HTTPError as e:
            return json.loads(e.read())

    def until(self, pred, agent=None, timeout=300):  # (a hang guard)
        """The state once ``pred(state)`` holds (long polls, as the page does)."""
        end = time.monotonic() + timeout
        q = f"&agent={urllib.request.quote(agent)}" if agent else ""
        while time.monotonic() < end:
            st = self.get(f"/api/state?since={self.version}{q}")
            self.version = st["version"]
            if pred(st):
                return st
        raise AssertionError(f"the debugger never reached the state asked for: last {st}")


def live(tree, world, ticks=TICKS, **kw):
    """Attach, serve on a free port, tick in a thread; (session, client, thread)."""
    s = b3py.debug.attach(tree, b3py.Blackboard(), port=0,
                          rerun=lambda ch: rerun(ch, ticks=ticks), **kw)
    step = step_of(world)

    def loop():
        for i in range(1, ticks + 1):
            s.tick(step(i))
        s.finish()
    th = threading.Thread(target=loop, daemon=True)
    th.start()
    return s, Client(s.debugger.server.server_address[1]), th


def paused(st):
    return st["paused"] is not None


def at_end(st):
    return st["paused"] is not None and st["paused"]["when"] == "end"


class Debugged:
    """``b3py ARGS --debug 0`` as a real process: ``with Debugged(...) as (p, client):``, and
    ``end()`` continues past the run's end and returns (stdout, stderr) once it exits."""

    def __init__(self, *args: str):
        import re
        import subprocess
        import sys
        self.p = subprocess.Popen([str(Path(sys.executable).parent / "b3py"), *args, "--debug",
                                   "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, cwd=ROOT)
        self.port = int(re.search(r"127\.0\.0\.1:(\d+)/", self.p.stderr.readline()).group(1))

    def __enter__(self):
        return self.p, Client(self.port)

    def end(self, c, timeout=600):
        c.until(at_end)
        c.post(cmd="continue")
        return self.p.communicate(timeout=timeout)

    def __exit__(self, *exc):
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()


def finish(s, c, th):
    """Let the run go to its end (no breakpoint left, continuing each pause), then close the
    debugger."""
    c.post(cmd="clear")
    while th.is_alive():
        c.post(cmd="continue")
        th.join(0.2)
    s.debugger.close()


def test_a_debugged_run_without_changes_is_the_plain_traced_run():
    tree, world = fire()
    tr = Tracer()
    tree.trace(tr)
    bb, buf = b3py.Blackboard(), io.StringIO()
    w = TraceWriter(buf, tree, bb, None)
    for i in range(1, TICKS + 1):
        world.begin_tick()
        w.write(i, tree.tick(world, bb), tr)
    plain = buf.getvalue().splitlines()
    assert rerun([])[1:] == plain[1:]


def test_detaching_gives_the_tree_its_own_drivers_back():
    tree, world = fire()
    before = {n.id: n._execute for n in tree.nodes()}
    s = b3py.debug.Session(tree, b3py.Blackboard())
    assert tree.tracer is not None and all("tick" in vars(n) for n in tree.nodes())
    s.debugger.detach(s)
    assert tree.tracer is None
    assert not any("tick" in vars(n) or "decide" in vars(n) for n in tree.nodes())
    # the untraced drivers again: the compiled ones of the tree as loaded (made lazily or not)
    assert all(type(n._execute) is type(before[n.id]) for n in tree.nodes())


def test_breakpoint_force_edit_continue_equals_the_offline_run_with_those_changes():
    tree, world = fire()
    use = by_title(tree, "Use extinguisher")
    s, c, th = live(tree, world, breakpoints=[{"node": "Use extinguisher", "status": "SUCCESS"}])
    try:
        st = c.until(paused)
        assert st["paused"]["node"] == use.id and st["paused"]["when"] == "after"
        assert st["paused"]["status"] == "SUCCESS"
        assert st["path"][-1] == use.id  # the running-now list ends at the paused node
        k = st["tick"]
        r = c.post(cmd="force", node=use.id, status="FAILURE", always=True)
        assert r["change"]["tick"] == k
        r = c.post(cmd="set", scope="global", key="note", value={"why": "<b>test</b>"})
        assert "error" not in r
        assert c.post(cmd="clear")["breakpoints"] == []
        assert c.post(cmd="continue") == {"ok": True}
        st = c.until(at_end)
        assert [x["kind"] for x in st["changes"]] == ["force", "set"]
        recorded = list(s.lines)
    finally:
        finish(s, c, th)
    # the forced result replaced what the node returned from then on
    ticks = [json.loads(x) for x in recorded[1:]]
    assert ticks[k - 1]["forced"][0] == {"node": use.id, "status": "FAILURE", "when": "after"}
    assert all(e[2] == "FAILURE" for t in ticks[k:] for e in t["events"]
               if e[0] == "tick" and e[1] == use.id)
    assert rerun(s.changes)[1:] == recorded[1:]  # the same run, made offline
    assert rerun([])[1:] != recorded[1:]  # (and the changes mattered)


def test_what_if_equals_a_fresh_run_with_that_change():
    tree, world = fire()
    save = by_title(tree, "Save victim")
    s, c, th = live(tree, world, ticks=30, paused=True)
    try:
        c.until(paused)  # paused before the first node: no breakpoint given
        assert c.post(cmd="continue") == {"ok": True}
        c.until(at_end)
        change = {"kind": "force", "node": save.id, "status": "FAILURE", "always": True,
                  "tick": 5}
        w = c.post(cmd="whatif", changes=[change])
        assert w["reproduces"] is True
        fresh = rerun([dict(change, at=1)], ticks=30)
        base = rerun([], ticks=30)
        first = next(i for i in range(1, 31) if fresh[i] != base[i])
        assert w["first_difference"] == first >= 5
        assert w["statuses"] == [[json.loads(a)["status"], json.loads(b)["status"]]
                                 for a, b in zip(base[1:], fresh[1:])]
        assert s.whatifs[0]["new"] == fresh
        page = urllib.request.urlopen(f"{c.base}/agent/{urllib.request.quote(s.name)}"
                                      "/whatif/0/new").read().decode()
        assert "b3py" in page and "__TRACE__" not in page
    finally:
        finish(s, c, th)


def test_step_walks_the_points_one_by_one_and_tick_steps_to_the_next_tick():
    tree, world = fire()
    s, c, th = live(tree, world, ticks=5, paused=True)
    try:
        st = c.until(paused)
        assert st["paused"]["tick"] == 1 and st["paused"]["point"] == 1
        assert st["paused"]["node"] == tree.root.id and st["paused"]["when"] == "before"
        seen = [(1, 1)]
        for _ in range(3):  # (the learning composite's decision is point 2: no step stops there)
            c.post(cmd="step")
            st = c.until(lambda x: paused(x) and (x["paused"]["tick"], x["paused"]["point"])
                         != seen[-1])
            seen.append((st["paused"]["tick"], st["paused"]["point"]))
        assert seen == [(1, 1), (1, 3), (1, 4), (1, 5)]
        assert st["decisions"][0]["node"] == tree.root.id
        c.post(cmd="tick")
        st = c.until(lambda x: paused(x) and x["paused"]["tick"] == 2)
        assert st["paused"]["point"] == 1 and st["ticks"] == 1
    finally:
        finish(s, c, th)


def test_explore_breakpoint_and_choosing_another_choice_replays_exactly():
    tree, world = fire(seed=5)
    lc = by_title(tree, "Choose a behaviour")
    lc.epsilon = 0.5  # (explores often)
    s, c, th = live(tree, world, breakpoints=[{"node": lc.id, "explore": True}])
    try:
        st = c.until(paused)
        p = st["paused"]
        assert p["when"] == "decision" and p["decision"]["explored"] is True
        chosen = p["decision"]["choice"]
        other = next(x for x in lc.choices if x != chosen)
        q = c.post(cmd="q", node=lc.id)
        assert q["choices"] == list(lc.choices) and len(q["q"]) == 3
        assert c.post(cmd="choose", node=lc.id, choice=other)["change"]["kind"] == "choose"
        c.post(cmd="clear")
        c.post(cmd="continue")
        c.until(at_end)
        recorded = list(s.lines)
    finally:
        finish(s, c, th)
    line = json.loads(recorded[p["tick"]])
    dec = [d for d in line["decisions"] if d["node"] == lc.id][0]
    assert dec["choice"] == other and dec["forced"] is True
    assert any(e[1] == other for e in line["events"])  # the other child ran

    def run(changes):
        t, w = fire(seed=5)
        by_title(t, "Choose a behaviour").epsilon = 0.5
        return b3py.debug.replay(t, b3py.Blackboard(), changes, TICKS, step=step_of(w))
    assert run(s.changes)[1:] == recorded[1:]


def test_a_blackboard_condition_pauses_where_it_becomes_true():
    tree, world = fire()
    s, c, th = live(tree, world, ticks=6, paused=True)
    try:
        c.until(paused)
        c.post(cmd="break", breakpoint={"blackboard": {"key": "alarm", "op": ">=", "value": 2}})
        c.post(cmd="set", key="alarm", value=1)  # it does not hold
        c.post(cmd="step")
        st = c.until(lambda x: paused(x) and x["paused"]["point"] > 1)
        assert st["paused"]["reason"] == "a step"
        at = (st["paused"]["tick"], st["paused"]["point"])
        c.post(cmd="set", key="alarm", value=3)  # now it does: the next point pauses
        c.post(cmd="continue")
        st = c.until(lambda x: paused(x) and (x["paused"]["tick"], x["paused"]["point"]) > at)
        assert st["paused"]["when"] == "before"
        assert "alarm >= 2 (it is 3)" in st["paused"]["reason"]
        c.post(cmd="continue")  # it still holds: no pause again (it became true once)
        st = c.until(at_end)
        assert st["tick"] == 6
    finally:
        finish(s, c, th)


def test_ten_agents_on_one_port_one_picked_by_name():
    tree, _ = fire()
    scn = scenarios.make("fire-2")
    worlds = [scn.reset(i) for i in range(10)]
    d = b3py.debug.Debugger()
    agents = [d.attach(tree, b3py.Blackboard(), name=f"npc-{i}") for i in range(10)]
    from b3py.debug.breakpoints import check_breakpoint
    d.breakpoints = [b3py.debug.Breakpoint(check_breakpoint(
        {"node": "Use extinguisher", "agent": "npc-7"}, agents[0].nodes))]
    from b3py.debug.server import serve
    c = Client(serve(d, 0))

    def loop():
        for _ in range(20):
            for a, w in zip(agents, worlds):
                w.begin_tick()
                a.tick(w)
    th = threading.Thread(target=loop, daemon=True)
    th.start()
    try:
        assert {a["name"] for a in c.get("/api/agents")} == {f"npc-{i}" for i in range(10)}
        st = c.until(lambda x: any(a["paused"] for a in x["agents"]), agent="npc-7")
        assert st["agent"] == "npc-7" and st["paused"]["reason"].startswith("before Use")
        assert [a["name"] for a in st["agents"] if a["paused"]] == ["npc-7"]
        other = c.get("/api/state?agent=npc-3")
        assert other["paused"] is None and other["tick"] == st["tick"]
        assert "error" in c.post(cmd="continue", agent="npc-3")  # not paused
        assert "npc-99" in c.post(cmd="continue", agent="npc-99")["error"]
        c.post(cmd="clear")
        c.post(cmd="continue", agent="npc-7")
        th.join(300)  # (a hang guard)
        assert not th.is_alive()
        assert all(len(a.lines) == 21 for a in agents)
    finally:
        d.close()


def test_a_breakpoint_pauses_a_1101_node_tree():
    """The pause at a breakpoint deep in a big tree, with the tick so far in the state. How
    long it takes is measured in bench/bench_debug.py; here only a hang is guarded against."""
    from b3py.core.actions import Succeeder
    from b3py.core.composites import Sequence
    root = Sequence(children=[Sequence(children=[Succeeder(title=f"leaf {i}.{j}")
                                                 for j in range(10)]) for i in range(100)])
    tree = b3py.BehaviorTree(root)
    assert len(tree) == 1101
    last = list(tree.nodes())[-1]
    s = b3py.debug.attach(tree, port=0, breakpoints=[{"node": last.id}])
    c = Client(s.debugger.server.server_address[1])
    c.until(lambda x: True)
    th = threading.Thread(target=s.tick, daemon=True)
    th.start()
    try:
        st = c.until(paused, timeout=300)  # (a hang guard, not a timing)
        assert st["paused"]["node"] == last.id
        assert len(st["path"]) == 3 and len(st["events"]) > 1000
    finally:
        c.post(cmd="continue")
        th.join(10)
        s.debugger.close()


def test_bad_commands_and_bad_requests_are_refused_with_the_reason():
    tree, world = fire()
    s = b3py.debug.attach(tree, b3py.Blackboard(), port=0)
    port = s.debugger.server.server_address[1]
    c = Client(port)
    try:
        assert "not paused" in c.post(cmd="continue")["error"]
        world.begin_tick()
        s.mode = "node"  # (paused at once by the tick below)
        th = threading.Thread(target=s.tick, args=(world,), daemon=True)
        th.start()
        c.until(paused)
        assert "no such node" in c.post(cmd="force", node="nope", status="FAILURE")["error"]
        use = by_title(tree, "Use extinguisher")
        assert "expected one of SUCCESS, FAILURE, RUNNING, ERROR" in c.post(
            cmd="force", node=use.id, status="MAYBE")["error"]
        assert "expected one of" in c.post(cmd="choose", node=tree.root.id, choice="x")["error"]
        assert "not a learning node" not in c.post(cmd="q", node=tree.root.id).get("error", "")
        assert "expected a learning node" in c.post(cmd="q", node=use.id + "x")["error"]
        err = c.post(cmd="break", breakpoint={"node": "Use extinguisher", "when": "soon"})
        assert "/breakpoint/when" in err["error"]
        err = c.post(cmd="break", breakpoint={"node": "Use extingisher"})
        assert "did you mean 'Use extinguisher'" in err["error"]

        def raw(method, path, body=b"", headers=None):
            h = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
            h.request(method, path, body=body, headers=headers or {})
            r = h.getresponse()
            return r.status, r.read().decode()
        assert raw("GET", "/api/agents", headers={"Host": "evil.example:80"})[0] == 403
        assert raw("POST", "/api/command", b'{"cmd":"pause"}',
                   {"Content-Type": "text/plain"})[0] == 415  # (a form post cannot)
        assert raw("POST", "/api/command", b'{"cmd":"pause"}',
                   {"Content-Type": "application/json",
                    "Origin": "http://evil.example"})[0] == 403
        assert raw("POST", "/api/command", b"{nope", {"Content-Type": "application/json"}
                   )[0] == 400
        code, body = raw("GET", "/")
        assert code == 302
        c.post(cmd="continue")
        th.join(10)
    finally:
        s.debugger.close()


def test_breakpoint_files_report_every_problem_with_its_place(tmp_path):
    from b3py.cli.main import cli
    from click.testing import CliRunner
    f = tmp_path / "bp.yaml"
    f.write_text("breakpoints:\n  - node: Use extinguisher\n    status: SUCCESS\n"
                 "  - node: Nope\n  - node: Save victim\n    when: before\n    status: FAILURE\n"
                 "  - explore: true\n    node: Save victim\n  - when: after\n")
    r = CliRunner().invoke(cli, ["tick", "--scenario", "fire-2", "--debug", "0",
                                 "--breakpoints", str(f)])
    assert r.exit_code == 2, r.output
    out = r.output
    assert f"{f}:/breakpoints/1/node: no node with the id or title 'Nope'" in out
    assert f"{f}:/breakpoints/2/status" in out
    assert f"{f}:/breakpoints/3/node: 'Save victim' is not a learning node" in out
    assert f"{f}:/breakpoints/4" in out
    r = CliRunner().invoke(cli, ["tick", "--scenario", "fire-2", "--breakpoints", str(f)])
    assert r.exit_code == 2 and "give --debug too" in r.output


def test_the_command_line_run_under_the_debugger(tmp_path):
    """``b3py tick --scenario fire-2 --debug 0``: a real process, driven over the protocol;
    its --trace is the offline run with the changes it recorded."""
    trace = tmp_path / "run.jsonl"
    run = Debugged("tick", "--scenario", "fire-2", "--ticks", "25", "--seed", "3", "--trace",
                   str(trace))
    with run as (p, c):
        st = c.until(paused)
        assert st["paused"]["tick"] == 1
        tree, _ = fire()
        use = by_title(tree, "Use extinguisher")
        c.post(cmd="force", node=use.id, status="RUNNING", always=False)
        # (paused before the first node: the change lands at tick 1's first point)
        c.post(cmd="break", breakpoint={"tick": 10})
        c.post(cmd="continue")
        st = c.until(lambda x: paused(x) and x["paused"]["tick"] == 10)
        c.post(cmd="set", key="hint", value=[1, 2])
        c.post(cmd="continue")
        changes = c.until(at_end)["changes"]
        out, err = run.end(c)
    assert p.returncode == 0, err
    assert out.count("tick ") == 25
    recorded = trace.read_text().splitlines()
    assert [x["kind"] for x in changes] == ["force", "set"]
    assert rerun(changes, ticks=25)[1:] == recorded[1:]


def test_a_v2_tree_under_the_debugger():
    from b3py import v2
    sample = ROOT / "tests" / "data" / "behavior3-v2-samples"
    f = next(iter(sorted(sample.rglob("*.json"))), None)
    if f is None:
        pytest.fail("no v2 sample tree in tests/data")
    tree = None
    for cand in sorted(sample.rglob("*.json")):
        try:
            tree = v2.load(str(cand), declared=True)
            f = cand
            break
        except Exception:  # noqa: BLE001 (a sample that is not a tree: the next one)
            continue
    assert tree is not None

    def run(changes, ticks=6):
        t = v2.load(str(f), declared=True)
        return b3py.debug.replay(t, None, changes, ticks)
    base = run([])
    nodes = tree.nodes()
    leaf = next(n for n in nodes if not n.children_nodes)
    changed = run([{"kind": "force", "node": leaf.id, "status": "FAILURE", "always": True,
                    "tick": 1, "at": 1}])
    assert base[0] == changed[0]
    ticks = [json.loads(x) for x in changed[1:]]
    hit = [t for t in ticks if any(e[1] == leaf.id for e in t["events"])]
    assert hit, "the forced leaf never ran"
    assert all(e[2] == "FAILURE" for t in hit for e in t["events"] if e[1] == leaf.id)
    # and live: pause before the leaf, the running-now list is the v2 stack
    s = b3py.debug.attach(tree, port=0, breakpoints=[{"node": leaf.id}])
    c = Client(s.debugger.server.server_address[1])
    th = threading.Thread(target=s.tick, daemon=True)
    th.start()
    try:
        st = c.until(paused)
        assert st["kind"] == "v2" and st["path"][-1] == leaf.id
    finally:
        c.post(cmd="clear")
        c.post(cmd="continue")
        th.join(10)
        s.debugger.close()


def test_a_trial_under_the_debugger_is_the_reports_trial(tmp_path):
    """``b3py trials --debug``: learning trial N of the experiment, decision for decision;
    continuing without a change gives the trial's own accuracy."""
    from b3py.runs import trials as tr
    bp = tmp_path / "bp.json"
    bp.write_text(json.dumps({"breakpoints": [{"node": "Use extinguisher", "tick": 20}]}))
    run = Debugged("trials", "--scenario", "fire-2", "--iterations", "80", "--trials", "3",
                   "--seed", "2", "--trace-trial", "1", "--breakpoints", str(bp))
    with run as (p, c):
        st = c.until(paused)
        assert st["paused"]["tick"] >= 20 and "Use extinguisher" in st["paused"]["reason"]
        c.post(cmd="clear")
        c.post(cmd="continue")
        out, err = run.end(c)
    assert p.returncode == 0, err
    settings = tr.Settings(tree=str(TREE), scenario="fire-2", trials=3, iterations=80, seed=2)
    data, _ = tr.prepare(settings)
    want = tr.run_trial(*tr._args(settings, data, 1, "learning"))["accuracy"]
    assert f"accuracy {', '.join(f'{k} {v:.3f}' for k, v in want.items())}" in out


def test_a_bad_breakpoint_leaves_the_tree_as_it_was():
    tree, world = fire()
    with pytest.raises(b3py.debug.DebugError, match="/breakpoints/0/when"):
        b3py.debug.attach(tree, b3py.Blackboard(), port=0,
                          breakpoints=[{"node": "Save victim", "when": "later"}])
    assert tree.tracer is None and not any("tick" in vars(n) for n in tree.nodes())
    bb = b3py.Blackboard()
    world.begin_tick()
    assert tree.tick(world, bb) in (b3py.SUCCESS, b3py.FAILURE, b3py.RUNNING)


def test_a_port_in_use_is_a_clear_error(tmp_path):
    import socket

    from b3py.cli.main import cli
    from click.testing import CliRunner
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen(1)
        port = sock.getsockname()[1]
        r = CliRunner().invoke(cli, ["tick", "--scenario", "fire-2", "--debug", str(port)])
    assert r.exit_code == 2, r.output
    assert f"--debug {port}: cannot listen on 127.0.0.1:{port}" in r.output
    assert "Traceback" not in r.output


def test_a_gym_run_under_the_debugger_is_made_again_exactly_across_episodes(tmp_path):
    """``tick --scenario gym:FrozenLake-v1 --debug``: episodes end (the tree is closed, a closed
    line in the trace) and the environment resets; a what-if makes the same episodes again."""
    trace = tmp_path / "run.jsonl"
    run = Debugged("tick", "--scenario", "gym:FrozenLake-v1", "--ticks", "40", "--seed", "4",
                   "--trace", str(trace))
    with run as (p, c):
        c.until(paused)
        c.post(cmd="continue")
        c.until(at_end)
        w = c.post(cmd="whatif", changes=[{"kind": "set", "scope": "global", "key": "x",
                                           "value": 1, "tick": 1}])
        out, err = run.end(c)
    assert p.returncode == 0, err
    lines = [json.loads(x) for x in trace.read_text().splitlines()[1:]]
    closed = [x for x in lines if x.get("closed")]
    assert closed and out.count("episode ") == len(closed) >= 2
    assert w["reproduces"] is True


def test_a_gym_trial_under_the_debugger_is_the_reports_trial():
    """``b3py trials --scenario gym:... --debug``: the trial's learning episodes, paused at a
    tick; continued without a change, its greedy return is the trial's own."""
    from b3py.classic.loader import read_document
    from b3py.runs.gym.scenario import shipped_tree
    from b3py.runs.gym.training import GymSettings, run_trial
    run = Debugged("trials", "--scenario", "gym:FrozenLake-v1", "--episodes", "60",
                   "--eval-every", "30", "--seed", "5", "--trace-trial", "1")
    with run as (p, c):
        st = c.until(paused)
        assert st["paused"]["tick"] == 1
        c.post(cmd="break", breakpoint={"tick": 30})
        c.post(cmd="continue")
        st = c.until(lambda x: paused(x) and x["paused"]["tick"] == 30)
        agent = urllib.request.quote(st["agent"], safe="")
        with urllib.request.urlopen(f"{c.base}/agent/{agent}/lines?from=1") as r:
            lines = [json.loads(x) for x in r.read().decode().splitlines()]
        ends = [x for x in lines if x.get("closed")]  # each episode's end: the tree closed
        assert ends and len(lines) == 29 + len(ends)
        c.post(cmd="clear")
        c.post(cmd="continue")
        out, err = run.end(c)
    assert p.returncode == 0, err
    tree = str(shipped_tree("FrozenLake-v1"))
    settings = GymSettings(env="FrozenLake-v1", tree=tree, episodes=60, trials=2, seed=5,
                           eval_every=30)
    want = run_trial(settings, 1, read_document(tree).data)
    assert f"greedy return {want['tree']['final']:.4f}" in out, out


def test_polling_a_running_agent_is_safe():
    """The page polls while the agent ticks in another thread: every answer is whole (the
    blackboard, which a tick is changing, is read only between ticks or while paused)."""
    tree, world = fire()
    s = b3py.debug.attach(tree, b3py.Blackboard(), port=0)
    c = Client(s.debugger.server.server_address[1])
    step = step_of(world)

    def loop():
        for i in range(1, 3001):
            s.tick(step(i))
    th = threading.Thread(target=loop, daemon=True)
    th.start()
    seen = []
    try:
        while th.is_alive():
            st = c.get("/api/state?since=-1")
            seen.append(st["blackboard"] is None or isinstance(st["blackboard"], list))
        assert seen and all(seen)
        assert isinstance(c.get("/api/state?since=-1")["blackboard"], list)  # (between ticks)
    finally:
        th.join(30)
        s.debugger.close()


def test_a_closing_server_answers_the_request_in_flight_before_the_process_ends():
    # the debugger's handlers are daemon threads: a process that ends right after a command
    # (continue at a run's end) cut the command's answer short (IncompleteRead in a client).
    # Closing drains the requests in flight first.
    import subprocess
    import sys
    import urllib.request
    script = (
        "import os, threading, time\n"
        "from b3py.traces.http import Handler, make_server\n"
        "busy = threading.Event()\n"
        "class H(Handler):\n"
        "    def do_GET(self):\n"
        "        self.send_response(200)\n"
        "        self.send_header('Content-Length', '12')\n"
        "        self.end_headers()\n"
        "        busy.set()\n"
        "        time.sleep(2)  # (the headers are out, the body is not)\n"
        "        self.wfile.write(b'twelve bytes')\n"
        "srv = make_server(0, H)\n"
        "threading.Thread(target=srv.serve_forever, daemon=True).start()\n"
        "print(srv.server_address[1], flush=True)\n"
        "busy.wait(60)\n"
        "srv.shutdown()\n"
        "srv.drain()\n"
        "srv.server_close()\n"
        "os._exit(0)\n")  # (the process ends at once: what is not sent by now is lost)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                         cwd=ROOT)
    try:
        port = int(p.stdout.readline())
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=60) as r:
            assert r.read() == b"twelve bytes"
        assert p.wait(timeout=60) == 0
    finally:
        if p.poll() is None:
            p.kill()


def test_a_masked_learning_action_under_the_debugger_decides_as_without_it():
    """The debugger's wrapper of a learning node's decision passes an action mask on (it
    took the state alone, and a masked node under the debugger raised a TypeError)."""
    def make():
        la = b3py.LearningAction(actions="a,b,c", perform="blackboard.act",
                                 state="blackboard.s", reward="blackboard.r",
                                 allowed="blackboard.ok", epsilon=0.3, episodic=False, id="la")
        t = b3py.BehaviorTree(root=la)
        b3py.learning.seed_tree(t, 5)
        return t
    d = b3py.debug.Debugger()
    try:
        debugged, plain = make(), make()
        s = d.attach(debugged, b3py.Blackboard(), name="a")
        bb = b3py.Blackboard()
        masks = [["a"], ["b", "c"], ["a", "b", "c"], []]
        for i in range(40):
            for board in (s.blackboard, bb):
                board.set("s", i % 3)
                board.set("ok", masks[i % 4])
                board.set("r", float(i % 2))
            s.tick(None)
            want = plain.tick(None, bb)
            assert s.blackboard.get("act") == bb.get("act"), i
            assert (want == b3py.FAILURE) == (masks[i % 4] == [])
        assert debugged.root.q == plain.root.q and debugged.root.decisions == 30
    finally:
        d.close()
