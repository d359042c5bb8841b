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

        def open_(html: Path | str):
            # bypass_csp: Playwright evaluates its own expressions in the page (the page itself
            # makes no request either way: the requests are counted)
            page = browser.new_page(viewport={"width": 1400, "height": 820}, bypass_csp=True)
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
            page.wait_for_function("b3pyViewer.ticks === 59", timeout=10000)
            time.sleep(1.2)  # two more polls: the half line is not taken
            assert page.evaluate("b3pyViewer.ticks") == 59
            fh.write(text[60][10:])
        page.wait_for_function("b3pyViewer.ticks === 60", timeout=10000)
        assert page.evaluate("b3pyViewer.tick") == 60  # it follows the newest tick
        want = statuses(lines[60])
        for nid, st in want.items():
            assert page.locator(f'g.node[data-id="{nid}"]').get_attribute("data-status") == st
        assert not errors, errors
        assert all(u.startswith(url) for u in requests), requests  # 127.0.0.1 only
    finally:
        proc.terminate()
        proc.wait(timeout=10)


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
