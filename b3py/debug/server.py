"""The debugger's protocol: JSON over HTTP on 127.0.0.1 (``docs/debugger.md``), and the page.

``GET /api/agents``, ``GET /api/state?agent=NAME&since=VERSION`` (waits up to
``WAIT_SECONDS`` for a change after ``since``), ``POST /api/command`` with a JSON object
(``Content-Type: application/json``), ``GET /agent/NAME/`` the page for one agent and
``GET /agent/NAME/lines?from=N`` its trace, ``GET /agent/NAME/whatif/I/(new|base)`` a what-if
run as a replay page. The viewer's rules hold: loopback only, ``Host`` and ``Origin`` checked,
the page's strict Content-Security-Policy, every value shown as text.
"""

from __future__ import annotations

import json
import threading
import urllib.parse
from typing import Any

from b3py.debug.engine import Breakpoint, DebugError, Debugger
from b3py.traces.http import Handler, make_server

#: longest a state request waits for something to change
WAIT_SECONDS = 8.0
#: largest command body read
MAX_BODY = 1 << 20


def command(d: Debugger, msg: Any) -> Any:
    """Carry out one command of the protocol; its JSON answer (DebugError: what is wrong)."""
    if not isinstance(msg, dict):
        raise DebugError(f"a command is a JSON object, got {type(msg).__name__}")
    cmd = msg.get("cmd")
    if cmd == "break":
        from b3py.debug.breakpoints import check_breakpoint
        spec = check_breakpoint(msg.get("breakpoint"), _all_nodes(d), "/breakpoint")
        with d._cond:
            d.breakpoints.append(Breakpoint(spec))
        d._changed()
        return {"breakpoints": [b.spec for b in d.breakpoints]}
    if cmd == "clear":
        i = msg.get("index")
        with d._cond:
            if i is None:
                d.breakpoints.clear()
            elif type(i) is int and 0 <= i < len(d.breakpoints):
                del d.breakpoints[i]
            else:
                raise DebugError(f"clear index {i!r}: expected 0 to {len(d.breakpoints) - 1}")
        d._changed()
        return {"breakpoints": [b.spec for b in d.breakpoints]}
    s = _session(d, msg.get("agent"))
    if cmd in ("continue", "step", "tick"):
        with d._cond:
            s.resume(cmd)
            d._version += 1
            d._cond.notify_all()
        return {"ok": True}
    if cmd == "pause":
        s.mode = "node"
        return {"ok": True}
    if cmd in ("force", "unforce", "set", "choose"):
        with d._cond:
            c = s.change({k: v for k, v in msg.items() if k not in ("cmd", "agent")} |
                         {"kind": cmd})
            d._version += 1
            d._cond.notify_all()
        return {"change": c}
    if cmd == "q":
        with d._cond:
            return s.qvalues(str(msg.get("node")))
    if cmd == "whatif":
        changes = msg.get("changes")
        if not isinstance(changes, list):
            raise DebugError("whatif: expected changes, a list of changes")
        w = s.whatif(changes)
        d._changed()
        return w
    raise DebugError(f"command {cmd!r}: expected one of break, clear, continue, step, tick, "
                     "pause, force, unforce, set, choose, q, whatif")


def _session(d: Debugger, name: Any) -> Any:
    if name is None and len(d.sessions) == 1:
        return next(iter(d.sessions.values()))
    s = d.sessions.get(name) if isinstance(name, str) else None
    if s is None:
        raise DebugError(f"agent {name!r}: expected one of {sorted(d.sessions)}")
    return s


def _all_nodes(d: Debugger) -> dict:
    out: dict = {}
    for s in d.sessions.values():
        out.update(s.nodes)
    return out


def state(d: Debugger, name: Any) -> dict:
    s = _session(d, name)
    with d._cond:
        out = s.state()
        out["version"] = d._version
        out["agents"] = [{"name": k, "paused": v.paused is not None, "tick": v.tick_no,
                          "finished": v.finished} for k, v in d.sessions.items()]
    return out


def serve(d: Debugger, port: int = 8766) -> int:
    """Serve the page and the protocol for ``d`` on 127.0.0.1:``port`` (0: a free one) from a
    thread of its own (``d.server``); the port it listens on."""

    class H(Handler):
        def _json(self, obj: Any, code: int = 200) -> None:
            self._send(json.dumps(obj, ensure_ascii=False, allow_nan=False, default=str)
                       .encode("utf-8"), "application/json; charset=utf-8", code)

        def do_GET(self) -> None:  # noqa: N802
            if not self._local():
                return
            url = urllib.parse.urlparse(self.path)
            q = urllib.parse.parse_qs(url.query)
            parts = [urllib.parse.unquote(p) for p in url.path.split("/")[1:]]
            try:
                if url.path == "/":
                    if not d.sessions:
                        return self._refuse(503, "no agent is attached yet: reload soon\n")
                    first = urllib.parse.quote(next(iter(d.sessions)), safe="")
                    self.send_response(302)
                    self.send_header("Location", f"/agent/{first}/")
                    self.send_header("Content-Length", "0")
                    self.end_headers()
                elif url.path == "/api/agents":
                    self._json([{"name": k, "kind": v.kind, "tick": v.tick_no,
                                 "paused": v.paused is not None} for k, v in d.sessions.items()])
                elif url.path == "/api/state":
                    since = (q.get("since") or ["-1"])[0]
                    if since.lstrip("-").isdigit():
                        d.wait(int(since), WAIT_SECONDS)
                    self._json(state(d, (q.get("agent") or [None])[0]))
                elif len(parts) >= 3 and parts[0] == "agent":
                    self._agent(parts[1], parts[2:], q)
                elif url.path == "/favicon.ico":
                    self._favicon()
                else:
                    self._refuse(404, "not found\n")
            except DebugError as e:
                self._json({"error": str(e)}, 400)
            except Exception as e:  # noqa: BLE001 (an answer, never a traceback on the run's terminal)
                self._json({"error": f"{type(e).__name__}: {e}"}, 500)

        def _agent(self, name: str, rest: list[str], q: dict) -> None:
            from b3py.traces.viewer import page
            s = _session(d, name)
            if rest == [""]:
                body = page(list(s.lines), live=True, debug=True)
                self._send(body.encode("utf-8"), "text/html; charset=utf-8")
            elif rest == ["lines"]:
                raw = (q.get("from") or ["0"])[0]
                if not raw.isdigit() or len(raw) > 12:
                    return self._refuse(400, f"from={raw!r}: expected a line number\n")
                self._send("\n".join(s.lines[int(raw):]).encode("utf-8"),
                           "text/plain; charset=utf-8")
            elif len(rest) == 3 and rest[0] == "whatif" and rest[1].isdigit() and \
                    rest[2] in ("new", "base") and int(rest[1]) < len(s.whatifs):
                lines = s.whatifs[int(rest[1])][rest[2]]
                self._send(page(lines).encode("utf-8"), "text/html; charset=utf-8")
            else:
                self._refuse(404, "not found\n")

        def do_POST(self) -> None:  # noqa: N802
            if not self._local():
                return
            if urllib.parse.urlparse(self.path).path != "/api/command":
                return self._refuse(404, "not found\n")
            if self.headers.get("Content-Type", "").split(";")[0].strip() != "application/json":
                return self._refuse(415, "a command is sent as application/json\n")
            try:
                n = int(self.headers.get("Content-Length", "0"))
            except ValueError:
                n = -1
            if not 0 < n <= MAX_BODY:
                return self._refuse(400, f"expected a JSON body of 1 to {MAX_BODY} bytes\n")
            try:
                msg = json.loads(self.rfile.read(n).decode("utf-8"))
            except (ValueError, UnicodeDecodeError) as e:
                return self._json({"error": f"the body is not JSON: {e}"}, 400)
            try:
                self._json(command(d, msg))
            except DebugError as e:
                self._json({"error": str(e)}, 400)
            except Exception as e:  # noqa: BLE001 (e.g. a what-if run whose node code raised)
                self._json({"error": f"{type(e).__name__}: {e}"}, 500)

    d.server = make_server(port, H)
    threading.Thread(target=d.server.serve_forever, name="b3py-debugger", daemon=True).start()
    return d.server.server_address[1]
