"""The viewer on big traces, in Debian's chromium (Playwright, as the tests drive it):
the time to open the page and to step, for 100,000 ticks of the 7-node fire tree and 1,000
ticks of a 1,101-node tree; and the cost of tracing itself (ticks/s traced vs untraced).

  .venv/bin/python bench/bench_viewer.py
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
B3PY = str(Path(sys.executable).parent / "b3py")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def main() -> None:
    sys.path.insert(0, str(HERE))
    from playwright.sync_api import sync_playwright

    import b3py
    import bench
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        b3py.save(b3py.BehaviorTree(bench.seq_of_seqs(100, 10, True, "priority")), d / "t1101.json")
        cases = [("fire-2, 7 nodes, 100,000 ticks", ["tick", "--scenario", "fire-2", "-n", "100000"]),
                 ("1,101 nodes, 1,000 ticks", ["tick", str(d / "t1101.json"), "-n", "1000"])]
        rows = []
        for name, args in cases:
            trace = d / "t.jsonl"
            t0 = time.perf_counter()
            subprocess.run([B3PY, *args, "--trace", str(trace)], check=True,
                           stdout=subprocess.DEVNULL)
            t_trace = time.perf_counter() - t0
            t0 = time.perf_counter()
            subprocess.run([B3PY, *args], check=True, stdout=subprocess.DEVNULL)
            t_plain = time.perf_counter() - t0
            subprocess.run([B3PY, "view", str(trace), "-o", str(d / "v.html")], check=True,
                           stdout=subprocess.DEVNULL)
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=ARGS)
                page = browser.new_page()
                t0 = time.perf_counter()
                page.goto((d / "v.html").as_uri())
                page.wait_for_function("window.b3pyViewer !== undefined", timeout=120000)
                t_open = time.perf_counter() - t0
                t0 = time.perf_counter()
                for _ in range(20):
                    page.keyboard.press("ArrowRight")
                page.evaluate("b3pyViewer.tick")
                t_step = (time.perf_counter() - t0) / 20
                browser.close()
            rows.append((name, trace.stat().st_size / 1e6, t_plain, t_trace, t_open, t_step))
    print(f"{'trace':<34}{'MB':>8}{'tick s':>9}{'traced s':>10}{'open s':>8}{'step ms':>9}")
    for name, mb, tp, tt, to, ts in rows:
        print(f"{name:<34}{mb:>8.0f}{tp:>9.2f}{tt:>10.2f}{to:>8.2f}{ts * 1000:>9.1f}")


if __name__ == "__main__":
    main()
