"""The trace viewer in a real headless browser: Debian's chromium, driven by Playwright for
Python with ``executable_path`` set (nothing is downloaded). The page must show, tick by tick,
what the trace says; make no network request; log no error."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from b3py.cli.main import cli
from click.testing import CliRunner
from helpers import masked_trace

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def page_of():
    """Open a viewer page; yields (page, requests, console errors)."""
    assert Path(CHROMIUM).exists(), "Debian's chromium is needed: apt-get install chromium"
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)

        def open_(html: Path | str, bypass_csp: bool = True):
            # bypass_csp: Playwright evaluates its own expressions in the page (the page itself
            # makes no request either way: the requests are counted); the CSP tests open the
            # page under its own policy
            page = browser.new_page(viewport={"width": 1400, "height": 820},
                                    bypass_csp=bypass_csp)
            requests, errors = [], []
            page.on("request", lambda r: requests.append(r.url))
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(html if isinstance(html, str) else html.as_uri())
            page.wait_for_function("window.b3pyViewer !== undefined")
            return page, requests, errors

        yield open_
        browser.close()


def trace_of_trial(tmp_path: Path) -> tuple[Path, list[dict]]:
    out = tmp_path / "o"
    r = CliRunner().invoke(cli, ["trials", "--scenario", "fire-2", "--trials", "2", "--iterations",
                                 "150", "--seed", "2", "--trace-trial", "0", "--no-plot", "-q",
                                 "--out", str(out)])
    assert r.exit_code == 0, r.output
    trace = out / "trace-trial-000.jsonl"
    return trace, [json.loads(x) for x in trace.read_text().splitlines()]


def statuses(rec: dict) -> dict:
    """Each visited node's status in a tick: its tick event."""
    return {e[1]: e[2] for e in rec["events"] if e[0] == "tick"}


def blackboard_at(lines: list[dict], t: int) -> dict:
    bb = {}
    for rec in lines[1:t + 1]:
        for c in rec.get("blackboard", []):
            bb[(c["scope"], c.get("node", ""), c["key"])] = c["value"]
    return bb


def test_the_page_shows_what_the_trace_says(tmp_path, page_of):
    trace, lines = trace_of_trial(tmp_path)
    html = tmp_path / "view.html"
    r = CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)])
    assert r.exit_code == 0, r.output
    page, requests, errors = page_of(html)
    head = lines[0]
    ids = [n["id"] for n in head["tree"]["nodes"]]
    assert page.locator("g.node").count() == len(ids)
    page.locator("body").press("ArrowRight")  # keys step
    assert page.evaluate("b3pyViewer.tick") == 2
    for t in (2, 17, 60, 149):
        page.evaluate(f"b3pyViewer.show({t})")
        want = statuses(lines[t])
        for nid in ids:  # every node's colour is the trace's status for that tick
            got = page.locator(f'g.node[data-id="{nid}"]').get_attribute("data-status")
            assert got == want.get(nid, "none"), (t, nid)
        opened = page.locator("#open li").evaluate_all("els => els.map(e => e.dataset.id)")
        assert opened == lines[t]["open"]
        bb = blackboard_at(lines, t)  # the blackboard panel holds the reconstructed values
        rows = page.locator("#blackboard tr[data-key]").evaluate_all(
            "els => els.map(e => [e.dataset.scope, e.dataset.node, e.dataset.key,"
            " e.querySelector('.value').textContent])")
        assert {(s, n, k): json.loads(v) for s, n, k, v in rows} == bb
    page.locator("body").press("Home")
    assert page.evaluate("b3pyViewer.tick") == 1
    page.locator("body").press("End")
    assert page.evaluate("b3pyViewer.tick") == len(lines) - 1
    assert not errors, errors
    assert [u for u in requests if not u.startswith("file://")] == []  # no network at all
    if os.environ.get("B3PY_SCREENSHOT"):  # the README's picture is made here
        page.evaluate("b3pyViewer.show(40)")
        page.locator(f'g.node[data-id="{ids[2]}"]').click()
        page.screenshot(path=os.environ["B3PY_SCREENSHOT"])


def test_breakpoints_stop_at_the_right_tick(tmp_path, page_of):
    trace, lines = trace_of_trial(tmp_path)
    html = tmp_path / "v.html"
    CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)])
    page, _, errors = page_of(html)
    page.evaluate("b3pyViewer.show(1)")
    page.select_option("#bpkind", "explore")
    page.click("#runbp")
    want = next(t for t in range(2, len(lines)) if any(d["explored"] for d in
                                                         lines[t].get("decisions", [])))
    assert page.evaluate("b3pyViewer.tick") == want
    # until a chosen node returns a status
    node = next(n for n in lines[0]["tree"]["nodes"] if n["name"] == "ChangeRoom")["id"]
    page.evaluate("b3pyViewer.show(1)")
    page.evaluate(f"b3pyViewer.select({json.dumps(node)})")
    page.select_option("#bpkind", "node")
    page.select_option("#bpstatus", "SUCCESS")
    page.click("#runbp")
    want = next(t for t in range(2, len(lines)) if statuses(lines[t]).get(node) == "SUCCESS")
    assert page.evaluate("b3pyViewer.tick") == want
    # until the root status changes
    page.evaluate("b3pyViewer.show(1)")
    page.select_option("#bpkind", "root")
    page.click("#runbp")
    want = next(t for t in range(2, len(lines)) if lines[t]["status"] != lines[1]["status"])
    assert page.evaluate("b3pyViewer.tick") == want
    assert not errors, errors


def test_view_refuses_what_is_not_a_trace(tmp_path):
    (tmp_path / "x.jsonl").write_text('{"tick": 1}\n')
    r = CliRunner().invoke(cli, ["view", str(tmp_path / "x.jsonl")])
    assert r.exit_code == 2 and "not a b3py trace" in r.output


def test_serve_follows_a_trace_being_written(tmp_path, page_of):
    import subprocess
    import sys
    import time
    full, lines = trace_of_trial(tmp_path)
    text = full.read_text().splitlines(keepends=True)
    live = tmp_path / "live.jsonl"
    live.write_text("".join(text[:21]))  # the header and 20 ticks so far
    b3py_cli = str(Path(sys.executable).parent / "b3py")
    proc = subprocess.Popen([b3py_cli, "view", "--serve", "--port", "0", str(live)],
                            stderr=subprocess.PIPE, text=True)
    try:
        first = proc.stderr.readline()
        assert first.startswith("serving http://127.0.0.1:"), first
        url = first.split()[1]
        page, requests, errors = page_of(url)
        page.wait_for_function("window.b3pyViewer && b3pyViewer.ticks === 20")
        assert page.evaluate("b3pyViewer.tick") == 20  # a live view starts at the newest
        with live.open("a") as fh:  # the writer goes on; half a line waits for its end
            fh.write("".join(text[21:60]) + text[60][:10])
            fh.flush()
            page.wait_for_function("b3pyViewer.ticks === 59", timeout=120000)
            time.sleep(1.2)  # two more polls: the half line is not taken
            assert page.evaluate("b3pyViewer.ticks") == 59
            fh.write(text[60][10:])
        page.wait_for_function("b3pyViewer.ticks === 60", timeout=120000)
        assert page.evaluate("b3pyViewer.tick") == 60  # it follows the newest tick
        want = statuses(lines[60])
        for nid, st in want.items():
            assert page.locator(f'g.node[data-id="{nid}"]').get_attribute("data-status") == st
        assert not errors, errors
        assert all(u.startswith(url) for u in requests), requests  # 127.0.0.1 only
    finally:
        proc.terminate()
        proc.wait(timeout=120)


def test_hostile_titles_stay_text(tmp_path, page_of):
    import b3py
    evil = '</script><img src=x onerror="window.pwned=1"><!--'
    tree = b3py.BehaviorTree(b3py.Sequence([b3py.Succeeder(title=evil)], title=evil),
                             title=evil)
    trace = tmp_path / "evil.jsonl"
    with b3py.record(tree, str(trace)) as rec:
        rec.tick()
    html = tmp_path / "evil.html"
    assert CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)]).exit_code == 0
    page, requests, errors = page_of(html)
    assert not errors, errors
    assert page.evaluate("window.pwned === undefined")  # nothing in the data ran
    assert [u for u in requests if not u.startswith("file://")] == []
    assert page.locator("#title").text_content() == evil
    page.evaluate(f"b3pyViewer.select({json.dumps(tree.root.children[0].id)})")
    assert evil in page.locator("#selected").text_content()


# ---- the viewer is a security boundary (issue 20) --------------------------------------------
EVIL = '<img src=x onerror="window.pwned=1">'


def _evil_trace(tmp_path: Path) -> Path:
    """A crafted trace: every string a field may hold is markup that runs if parsed as HTML."""
    head = {"format": "b3py-trace", "version": 2, "b3py": "0.1.0", "file": None,
            "tree": {"id": "t", "title": EVIL, "root": "a", "nodes": [
                {"id": "a", "name": EVIL, "title": EVIL, "category": "composite",
                 "children": ["b"], "properties": {EVIL: EVIL}, "learning": True,
                 "choices": ["b"]},
                {"id": "b", "name": "Succeeder", "title": EVIL, "category": "action",
                 "children": [], "properties": {}}]}}
    ticks = [{"tick": t, "status": "SUCCESS", "events": [["tick", "b", "SUCCESS"],
                                                          ["tick", "a", "SUCCESS"]],
              "open": ["a"], "blackboard": [{"scope": "node", "node": "a", "key": EVIL,
                                             "value": EVIL}],
              "decisions": [{"node": "a", "state": [EVIL], "choice": "b", "q": [0.5],
                             "explored": True}],
              "updates": [{"node": "a", "state": [EVIL], "choice": "b", "target": 1.0,
                           "old": 0.0, "new": 0.5}],
              "logs": [{"level": EVIL, "line": EVIL}], "error": EVIL} for t in (1, 2)]
    f = tmp_path / "evil.jsonl"
    f.write_text("".join(json.dumps(x) + "\n" for x in [head, *ticks]))
    return f


@pytest.mark.parametrize("own_csp", [True, False])
def test_nothing_in_a_crafted_trace_runs(tmp_path, page_of, own_csp):
    html = tmp_path / "evil.html"
    r = CliRunner().invoke(cli, ["view", str(_evil_trace(tmp_path)), "-o", str(html)])
    assert r.exit_code == 0, r.output
    # (without its CSP too: the page builds its DOM from text, the CSP is a second wall)
    page, requests, errors = page_of(html, bypass_csp=not own_csp)
    page.evaluate("b3pyViewer.select('a')")
    page.evaluate("b3pyViewer.show(2)")
    page.wait_for_timeout(200)
    assert page.evaluate("window.pwned === undefined")
    assert page.locator("img").count() == 0  # no element was made from the data
    for panel in ("#learning", "#blackboard", "#events", "#selected", "#status"):
        assert EVIL in page.locator(panel).text_content(), panel
    assert not errors, errors
    assert [u for u in requests if not u.startswith("file://")] == []


def test_the_page_runs_under_a_strict_csp(tmp_path, page_of):
    trace, lines = trace_of_trial(tmp_path)
    html = tmp_path / "v.html"
    assert CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)]).exit_code == 0
    text = html.read_text()
    csp = text.split('http-equiv="Content-Security-Policy" content="', 1)[1].split('"', 1)[0]
    parts = dict(p.strip().split(" ", 1) for p in csp.split(";"))
    assert parts["default-src"] == "'none'" and parts["connect-src"] == "'none'"
    assert parts["form-action"] == "'none'" and parts["base-uri"] == "'none'"
    assert parts["script-src"].startswith("'sha256-") and " " not in parts["script-src"]
    assert "unsafe" not in csp and " on" not in text.split("<script>")[0].lower().replace(
        " one", "")  # no inline handlers in the markup
    page, requests, errors = page_of(html, bypass_csp=False)  # its own script runs by hash
    page.locator("body").press("ArrowRight")
    assert page.evaluate("b3pyViewer.tick") == 2
    assert not errors, errors
    # an injected inline script is refused by that policy
    page.evaluate("() => { const s = document.createElement('script'); "
                  "s.textContent = 'window.injected = 1'; document.body.append(s); }")
    assert page.evaluate("window.injected === undefined")


def _lines(tmp_path: Path) -> list[str]:
    trace, _ = trace_of_trial(tmp_path)
    return trace.read_text().splitlines()


@pytest.mark.parametrize("where, change, message", [
    (3, lambda r: r["decisions"].insert(0, {"node": "x", "state": [], "choice": "c", "q": [1],
                                         "explored": EVIL}) or r,
     "line 3:/decisions/0/explored:"),
    (5, lambda r: {**r, "status": EVIL}, "line 5:/status:"),
    (4, lambda r: {**r, "events": [["tick", "a", EVIL]]}, "line 4:/events/0/2:"),
    (6, lambda r: "{not json", "line 6: not JSON"),
])
def test_view_checks_every_line_and_names_the_first_bad_one(tmp_path, where, change, message):
    lines = _lines(tmp_path)
    rec = json.loads(lines[where - 1])
    rec.setdefault("decisions", [])
    new = change(rec)
    lines[where - 1] = new if isinstance(new, str) else json.dumps(new)
    if where != 6:
        lines[where] = lines[where][:-3]  # a later bad line is not the one reported
    f = tmp_path / "bad.jsonl"
    f.write_text("\n".join(lines) + "\n")
    r = CliRunner().invoke(cli, ["view", str(f), "-o", str(tmp_path / "bad.html")])
    assert r.exit_code == 2, r.output
    assert f"{f} {message}" in r.output
    assert not (tmp_path / "bad.html").exists()


def test_a_cut_off_last_line_is_a_warning_and_the_page_opens(tmp_path, page_of):
    lines = _lines(tmp_path)
    f = tmp_path / "killed.jsonl"
    f.write_text("\n".join(lines[:41]) + "\n" + lines[41][:25])  # killed while writing
    html = tmp_path / "killed.html"
    r = CliRunner().invoke(cli, ["view", str(f), "-o", str(html)])
    assert r.exit_code == 0, r.output
    assert f"warning: {f} line 42: the last line is cut short" in r.output
    assert "showing the 40 complete ticks before it" in r.output
    page, _, errors = page_of(html)
    assert page.evaluate("b3pyViewer.ticks") == 40
    page.locator("body").press("End")
    assert page.evaluate("b3pyViewer.tick") == 40
    assert not errors, errors


def test_serve_answers_only_its_own_host_and_bad_queries_get_400(tmp_path):
    import http.client
    import threading

    from b3py import viewer
    trace, _ = trace_of_trial(tmp_path)
    ports: list[int] = []
    ready = threading.Event()
    t = threading.Thread(target=viewer.serve, args=(trace, 0, lambda p: (ports.append(p),
                                                                          ready.set())),
                         daemon=True)
    t.start()
    assert ready.wait(30)
    port = ports[0]

    def get(path: str, host: str) -> tuple[int, bytes, dict]:
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        c.putrequest("GET", path, skip_host=True)
        c.putheader("Host", host)
        c.endheaders()
        res = c.getresponse()
        out = res.status, res.read(), dict(res.getheaders())
        c.close()
        return out

    for host in (f"127.0.0.1:{port}", f"localhost:{port}"):
        code, body, headers = get("/", host)
        assert code == 200 and b"b3py" in body and "connect-src 'self'" in body.decode()
    for host in (f"evil.example:{port}", "127.0.0.1", f"127.0.0.1:{port + 1}", ""):
        code, body, _ = get("/", host)  # a rebound name, or no Host: refused
        assert code == 403 and b"answers only requests for" in body
        assert get("/lines?from=0", host)[0] == 403
    code, body, _ = get("/lines?from=abc", f"127.0.0.1:{port}")
    assert code == 400 and b"from='abc': expected a line number" in body
    code, body, _ = get("/lines?from=1", f"127.0.0.1:{port}")
    assert code == 200 and body.decode().splitlines() == trace.read_text().splitlines()[1:]
    assert get("/nothing", f"127.0.0.1:{port}")[0] == 404
    assert viewer.MAX_CONNECTIONS == 8 and viewer.CONNECTION_TIMEOUT == 10
    # an idle connection is dropped after the timeout, not kept forever
    import socket
    import time
    s = socket.create_connection(("127.0.0.1", port))
    t0 = time.monotonic()
    s.settimeout(60)
    assert s.recv(10) == b""  # the server closed it
    assert time.monotonic() - t0 >= viewer.CONNECTION_TIMEOUT - 1
    s.close()


# ---- v2 traces ---------------------------------------------------------------------------
V2_SAMPLE = ROOT / "tests" / "data" / "behavior3-v2-samples" / "zhongfq-behavior3-ts@f905669" / \
    "example" / "test-parallel.json"


def test_a_v2_tree_is_traced_and_replayed(tmp_path, page_of):
    trace = tmp_path / "v2.jsonl"
    r = CliRunner().invoke(cli, ["tick", str(V2_SAMPLE), "--ticks", "6", "--trace", str(trace)])
    assert r.exit_code == 0, r.output
    lines = [json.loads(x) for x in trace.read_text().splitlines()]
    head = lines[0]
    assert head["semantics"] == "v2" and len(lines) == 7
    assert head["tree"]["root"] == "1"
    assert [x["status"] for x in lines[1:]] == ["RUNNING"] * 4 + ["SUCCESS", "RUNNING"]
    assert lines[1]["open"] == ["1", "3"] and lines[5]["open"] == []  # the stack
    assert {"scope": "tree", "key": "wait1", "value": True} in lines[3]["blackboard"]
    assert any("run parallel!!!" in g["line"] for g in lines[1]["logs"])
    assert CliRunner().invoke(cli, ["validate", str(trace)]).exit_code == 0
    html = tmp_path / "v2.html"
    assert CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)]).exit_code == 0
    page, requests, errors = page_of(html, bypass_csp=False)
    assert page.locator("g.node").count() == len(head["tree"]["nodes"])
    page.evaluate("b3pyViewer.show(3)")
    want = statuses(lines[3])
    for nid, st in want.items():
        assert page.locator(f'g.node[data-id="{nid}"]').get_attribute("data-status") == st
    assert "wait 1s" in page.locator("#events").text_content()
    assert not errors, errors


def test_record_traces_a_v2_tree_with_its_learning_decisions(tmp_path):
    import b3py
    from b3py import v2
    f = tmp_path / "learn.json"
    f.write_text(json.dumps({"name": "learn", "root": {"id": 1, "name": "LearningComposite",
                                                       "input": ["r"], "args": {"epsilon": 0.5},
                                                       "children": [
        {"id": 2, "name": "Log", "args": {"message": "left"}},
        {"id": 3, "name": "Log", "args": {"message": "right"}}]}}))
    tree = v2.load(f, seed=3)
    trace = tmp_path / "learn.jsonl"
    with b3py.record(tree, str(trace)) as rec:
        for _ in range(5):
            rec.tick()
            tree.context.update(1)
    lines = [json.loads(x) for x in trace.read_text().splitlines()]
    assert len(lines) == 6 and lines[0]["tree"]["nodes"][0]["learning"] is True
    decisions = [d for x in lines[1:] for d in x.get("decisions", [])]
    assert len(decisions) == 5 and {d["choice"] for d in decisions} <= {"2", "3"}
    assert all(len(d["q"]) == 2 for d in decisions)
    updates = [u for x in lines[1:] for u in x.get("updates", [])]
    assert len(updates) == 5
    assert tree.tracer is None  # detached after the block


def test_a_masked_decision_shows_which_actions_were_not_allowed(tmp_path, page_of):
    trace = tmp_path / "t.jsonl"
    masked_trace(trace, 2)
    html = tmp_path / "view.html"
    r = CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)])
    assert r.exit_code == 0, r.output
    page, _requests, errors = page_of(html)
    rows = {1: ["a", "b (not allowed)", "c"], 2: ["a (not allowed)", "b", "c (not allowed)"]}
    for t, want in rows.items():
        page.evaluate(f"b3pyViewer.show({t})")
        got = page.locator("#learning .decision > div").evaluate_all(
            r"els => els.map(e => e.textContent.replace(/ -?[0-9.]+/, '')"
            r".replace(/\s+/g, ' ').trim())")
        assert got == want, (t, got)
    assert not errors, errors


def test_a_big_tree_is_drawn_readable_and_follows_the_tick(tmp_path, page_of):
    """The 57-node Taxi tree was shrunk to fit the window: boxes some 16 px high, titles
    unreadable. It is drawn at a readable zoom, the deepest node each tick reaches kept in
    sight; "fit" (f) shows the whole tree and back."""
    trace = tmp_path / "taxi.jsonl"
    r = CliRunner().invoke(cli, ["tick", "--scenario", "gym:Taxi-v4", "--ticks", "30",
                                 "--trace", str(trace)])
    assert r.exit_code == 0, r.output
    lines = [json.loads(x) for x in trace.read_text().splitlines()]
    html = tmp_path / "taxi.html"
    assert CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)]).exit_code == 0
    page, _requests, errors = page_of(html)
    svg = page.locator("#svg").bounding_box()
    parent = {c: n["id"] for n in lines[0]["tree"]["nodes"] for c in n["children"]}

    def depth(nid):
        return 0 if nid not in parent else 1 + depth(parent[nid])

    def inside(nid):
        b = page.locator(f'g.node[data-id="{nid}"] rect').first.bounding_box()
        return (b["height"] >= 27 and svg["y"] <= b["y"] and b["y"] + b["height"] <= svg["y"] + svg["height"]
                and svg["x"] <= b["x"] and b["x"] + b["width"] <= svg["x"] + svg["width"])
    for t in (1, 12, 30):
        page.evaluate(f"b3pyViewer.show({t})")
        deepest = max(statuses(lines[t]), key=depth)
        assert inside(deepest), (t, deepest)
    page.keyboard.press("f")  # the whole tree: every box inside, small
    boxes = [page.locator(f'g.node[data-id="{n["id"]}"] rect').first.bounding_box()
             for n in lines[0]["tree"]["nodes"]]
    assert all(svg["y"] - 1 <= b["y"] and b["y"] + b["height"] <= svg["y"] + svg["height"] + 1
               for b in boxes)
    assert max(b["height"] for b in boxes) < 27
    page.keyboard.press("f")
    assert inside(max(statuses(lines[30]), key=depth))
    assert not errors, errors


def test_a_node_titled_by_its_name_shows_its_arguments(tmp_path, page_of):
    """v2 nodes without a desc were boxes all reading "Log" or "Wait": which one is which?"""
    trace = tmp_path / "v2.jsonl"
    r = CliRunner().invoke(cli, ["tick", str(V2_SAMPLE), "--ticks", "2", "--trace", str(trace)])
    assert r.exit_code == 0, r.output
    head = json.loads(trace.read_text().splitlines()[0])
    html = tmp_path / "v2.html"
    assert CliRunner().invoke(cli, ["view", str(trace), "-o", str(html)]).exit_code == 0
    page, _requests, errors = page_of(html)
    plain = [n for n in head["tree"]["nodes"] if n["title"] == n["name"] and
             any(isinstance(v, (int, float, str)) and v != "" for v in n["properties"].values())]
    assert plain, "the sample needs a node titled by its name, with an argument"
    for n in plain:
        sub = page.locator(f'g.node[data-id="{n["id"]}"] text.name').text_content()
        k, v = next((k, v) for k, v in n["properties"].items()
                    if isinstance(v, (int, float, str)) and v != "")
        assert sub.startswith(f'{n["name"]} · {k}='), sub
    assert not errors, errors
