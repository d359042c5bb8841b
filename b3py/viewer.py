"""``b3py view``: one self-contained HTML page that replays a trace (``b3py/viewer.html``).

No network, no CDN, nothing fetched when the page is viewed: the page's own script and styles
are inline, and the trace is embedded as text that the page decodes tick by tick on demand (a
Content-Security-Policy forbids every request). Opens from ``file://`` in any current browser.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .errors import ConfigError

TEMPLATE = Path(__file__).resolve().parent / "viewer.html"


def read_trace(path: str | Path) -> str:
    """The trace's text, after checking it starts with a b3py trace header."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: cannot read: {e}") from None
    first = text.split("\n", 1)[0]
    try:
        head = json.loads(first)
    except ValueError:
        head = None
    if not (isinstance(head, dict) and head.get("format") == "b3py-trace"):
        raise ConfigError(f"{path} line 1: not a b3py trace (a trace starts with its header, "
                          "{\"format\": \"b3py-trace\", ...}: write one with b3py tick --trace, "
                          "b3py trials --trace-trial N or b3py.record)")
    return text


def render(path: str | Path, live: bool = False) -> str:
    """The viewer page for the trace at ``path`` (``live``: it polls its server for more)."""
    text = read_trace(path)
    # the JSON lines go in as they are: "</" can only occur inside a JSON string, where "<\/"
    # is the same string, so no line can end the script element early
    data = text.replace("</", "<\\/").replace("<!--", "<\\u0021--")
    page = TEMPLATE.read_text(encoding="utf-8")
    page = page.replace("__CONNECT__", "'self'" if live else "'none'", 1)
    page = page.replace("__LIVE__", "true" if live else "false", 1)
    return page.replace("__TRACE__", data, 1)


def serve(path: str | Path, port: int = 8765, ready: Any = None) -> None:
    """Serve the page on 127.0.0.1:``port`` and the lines the trace gains while it is written
    (``GET /lines?from=N``: complete lines from line N on). Runs until interrupted."""
    import http.server
    import urllib.parse
    read_trace(path)  # a clear error before listening
    p = Path(path)

    class Handler(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args: Any) -> None:  # quiet
            pass

        def _send(self, body: bytes, ctype: str) -> None:
            self.send_response(200)
            self.send_header("Content-Type", ctype)
            self.send_header("Cache-Control", "no-store")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self) -> None:  # noqa: N802
            url = urllib.parse.urlparse(self.path)
            if url.path in ("/", "/index.html"):
                self._send(render(p, live=True).encode("utf-8"), "text/html; charset=utf-8")
            elif url.path == "/lines":
                start = int((urllib.parse.parse_qs(url.query).get("from") or ["0"])[0])
                text = p.read_text(encoding="utf-8")
                complete = text[: text.rfind("\n") + 1]  # a line still being written waits
                lines = complete.splitlines()[start:]
                self._send("\n".join(lines).encode("utf-8"), "text/plain; charset=utf-8")
            elif url.path == "/favicon.ico":  # browsers ask; there is none
                self.send_response(204)
                self.end_headers()
            else:
                self.send_error(404)

    server = http.server.ThreadingHTTPServer(("127.0.0.1", port), Handler)
    if ready is not None:
        ready(server.server_address[1])
    try:
        server.serve_forever()
    finally:
        server.server_close()
