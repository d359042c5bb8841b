"""The debugger's page in a real browser (Debian's chromium, Playwright, the page under its own
Content-Security-Policy) attached to a real ``b3py tick --debug`` process: set a breakpoint,
run to it, force a result, edit a value, ask what if, continue. The trace the process writes
must equal the offline run with the same forced result and edit injected through the Python
API."""

from __future__ import annotations

import json
import os
import urllib.parse
import urllib.request
from pathlib import Path

import pytest
from test_debugger import Client, Debugged, by_title, fire, rerun
from test_viewer import ARGS, CHROMIUM

import b3py
import b3py.debug

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture()
def debugged(tmp_path):
    trace = tmp_path / "run.jsonl"
    run = Debugged("tick", "--scenario", "fire-2", "--ticks", "30", "--seed", "3", "--trace",
                   str(trace))
    with run as (p, _):
        yield p, run.port, trace


class Browser:
    """Debian's chromium on the debugger's page (under the page's own policy): ``with
    Browser(port) as (page, requests, errors):``."""

    def __init__(self, port: int):
        self.port = port

    def __enter__(self):
        assert Path(CHROMIUM).exists(), "Debian's chromium is needed: apt-get install chromium"
        from playwright.sync_api import expect, sync_playwright
        expect.set_options(timeout=60_000)  # (waits guard against a hang: a busy machine is slow)
        self.pw = sync_playwright().start()
        self.browser = self.pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = self.browser.new_page(viewport={"width": 1500, "height": 900})
        requests, errors = [], []
        page.on("request", lambda r: requests.append(r.url))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"http://127.0.0.1:{self.port}/")
        return page, requests, errors

    def __exit__(self, *exc):
        self.browser.close()
        self.pw.stop()


def force_and_set(page, status, how, key, value):
    """Force the selected node's result (``how``: once, always) and set ``key`` to the JSON
    text ``value`` in the set row's scope; the blackboard cell where the value shows."""
    page.locator("#fstatus").select_option(status)
    page.locator("#fhow").select_option(how)
    page.locator("#force").click()
    page.locator("#skey").fill(key)
    page.locator("#svalue").fill(value)
    page.locator("#sset").click()
    return page.locator(f'#blackboard tr[data-key="{key}"] td.value')


def test_break_force_edit_whatif_continue_in_the_page(debugged):
    p, port, trace = debugged
    from playwright.sync_api import expect
    tree, _ = fire()
    use, save = by_title(tree, "Use extinguisher"), by_title(tree, "Save victim")
    c = Client(port)
    with Browser(port) as (page, requests, errors):
        where = page.locator("#dbgwhere")
        expect(where).to_contain_text("paused before", timeout=120_000)
        # a breakpoint after the node, when it returns SUCCESS
        page.locator(f'g.node[data-id="{use.id}"]').click()
        page.locator("#bpret").select_option("SUCCESS")
        page.locator("#bpafter").click()
        expect(page.locator("#bps li")).to_have_count(1)
        page.locator("#dcont").click()
        expect(where).to_contain_text("paused after Use extinguisher", timeout=120_000)
        expect(page.locator(f'g.node.paused[data-id="{use.id}"]')).to_have_count(1)
        st = c.get("/api/state")
        k, at = st["paused"]["tick"], st["paused"]["point"]
        # force its result, always; edit a value (markup in it stays text)
        cell = force_and_set(page, "FAILURE", "always", "note", '"<img src=x onerror=alert(1)>"')
        expect(page.locator("#forced li")).to_contain_text("FAILURE (always)")
        expect(cell).to_have_text('"<img src=x onerror=alert(1)>"')
        assert page.locator("#blackboard img").count() == 0
        page.locator(f'g.node[data-id="{tree.root.id}"]').click()
        page.locator("#qnow").click()
        expect(page.locator("#learning .qnow")).to_contain_text("Choose a behaviour")
        if os.environ.get("B3PY_DEBUG_SCREENSHOT"):  # docs/debugger.md's picture
            page.locator(f'g.node[data-id="{use.id}"]').click()
            page.screenshot(path=os.environ["B3PY_DEBUG_SCREENSHOT"])
        # what if "Save victim" had failed from tick 5 on
        page.locator(f'g.node[data-id="{save.id}"]').click()
        page.locator("#wtick").fill("5")
        page.locator("#wstatus").select_option("FAILURE")
        page.locator("#whatif").click()
        expect(page.locator("#wresult")).to_contain_text("the first tick that differs",
                                                         timeout=300_000)
        first = int(page.locator("#wresult [data-first]").get_attribute("data-first"))
        # no more breakpoints; continue to the end, and end the run
        page.locator("#bps button").click()
        expect(page.locator("#bps li")).to_have_count(0)
        page.locator("#dcont").click()
        expect(where).to_contain_text("the run is over", timeout=120_000)
        seen = list(errors)  # (once the process ends, the page's next poll fails: expected)
        page.locator("#dcont").click()
        out, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    assert not seen, seen
    assert all(u.startswith(f"http://127.0.0.1:{port}/") for u in requests), requests
    injected = [{"kind": "force", "node": use.id, "status": "FAILURE", "always": True,
                 "tick": k, "at": at},
                {"kind": "set", "scope": "global", "key": "note",
                 "value": "<img src=x onerror=alert(1)>", "tick": k, "at": at}]
    assert trace.read_text().splitlines()[1:] == rerun(injected, ticks=30)[1:]
    # the what-if's first difference is that of a fresh run with the change
    base = rerun(injected, ticks=30)
    w = rerun([c for c in injected if c["tick"] < 5] +
              [{"kind": "force", "node": save.id, "status": "FAILURE", "always": True,
                "tick": 5, "at": 1}], ticks=30)
    assert first == next(i for i in range(1, 31) if json.loads(w[i]) != json.loads(base[i]))


HERO = (ROOT / "tests" / "data" / "behavior3-v2-samples" /
        "zhandouxiaojiji-behavior3editor@9d0261f" / "sample" / "workdir" / "hero.json")


def test_a_v2_tree_in_the_page(tmp_path):
    """A Behavior3 v2 tree (the editor's hero sample, its game nodes declared): pause before
    its Wait, force the Wait to succeed once, set a variable, continue; the trace is the
    offline run with the same changes."""
    from playwright.sync_api import expect

    from b3py import v2
    trace, bp = tmp_path / "run.jsonl", tmp_path / "bp.json"
    bp.write_text(json.dumps({"breakpoints": [{"node": "5"}]}))
    run = Debugged("tick", str(HERO), "--declared", "--ticks", "6", "--trace", str(trace),
                   "--breakpoints", str(bp))
    with run as (p, c), Browser(run.port) as (page, requests, errors):
        where = page.locator("#dbgwhere")
        expect(where).to_contain_text("paused before", timeout=120_000)
        st = c.get("/api/state")
        assert st["kind"] == "v2" and st["path"][-1] == "5"
        k, at = st["paused"]["tick"], st["paused"]["point"]
        expect(page.locator("#open li")).to_have_count(len(st["path"]))
        page.locator('g.node[data-id="5"]').click()
        expect(page.locator("#sscope option")).to_have_count(1)  # (one blackboard: the tree's)
        cell = force_and_set(page, "SUCCESS", "once", "mood", '"brave"')
        expect(page.locator("#forced li")).to_have_count(1)
        expect(cell).to_have_text('"brave"')
        # what if the variable had been set from tick 1 instead
        page.locator("#wtick").fill("1")
        page.locator("#wkind").select_option("set")
        page.locator("#whatif").click()
        expect(page.locator("#wresult table")).to_have_count(1, timeout=300_000)
        assert c.get("/api/state")["whatifs"] == 1
        agent = urllib.parse.quote(st["agent"], safe="")
        with urllib.request.urlopen(f"http://127.0.0.1:{run.port}/agent/{agent}/whatif/0/new"
                                    ) as r:
            html = r.read().decode()
        import re
        embedded = re.search(r'<script id="trace-data" type="text/plain">(.*?)</script>', html,
                             re.S).group(1).split("\n")
        first_tick = embedded[1]  # (the header, then tick 1)
        assert '{"scope":"tree","key":"mood","value":"brave"}' in first_tick
        page.locator("#bps button").click()
        page.locator("#dcont").click()
        expect(where).to_contain_text("the run is over", timeout=120_000)
        seen = list(errors)
        out, err = run.end(c)
    assert p.returncode == 0, err
    assert not seen, seen
    tree = v2.load(str(HERO), declared=True)
    changes = [{"kind": "force", "node": "5", "status": "SUCCESS", "always": False, "tick": k,
                "at": at},
               {"kind": "set", "scope": "tree", "key": "mood", "value": "brave", "tick": k,
                "at": at}]
    offline = b3py.debug.replay(tree, None, changes, 6, step=lambda i: tree.context.update(0.5)
                                if i > 1 else None, file=str(HERO))
    recorded = trace.read_text().splitlines()
    assert recorded[1:] == offline[1:]
    assert any(e == ["tick", "5", "SUCCESS"] for e in json.loads(recorded[k])["events"])
