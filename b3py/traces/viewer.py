"""``b3py view``: one self-contained HTML page that replays a trace (``b3py/viewer.html``).

No network, no CDN, nothing fetched when the page is viewed: the page's own script and styles
are inline, and the trace is embedded as text that the page decodes tick by tick on demand (a
Content-Security-Policy forbids every request). Opens from ``file://`` in any current browser.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from b3py.base.errors import ConfigError
from b3py.traces.http import CONNECTION_TIMEOUT, MAX_CONNECTIONS, make_server  # noqa: F401
from b3py.traces.http import Handler as _Local
from b3py.traces.trace import TraceLines, check_lines

TEMPLATE = Path(__file__).resolve().parent / "viewer.html"


def read_trace(path: str | Path) -> TraceLines:
    """The trace's lines, every one checked (``trace.check_lines``): ConfigError naming the
    first bad line; a cut-off last line is dropped with a warning (``.warning``)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: cannot read: {e}") from None
    return check_lines(text, str(path))


def _embed(lines: list[str]) -> str:
    """JSON lines as the text of a ``<script type="text/plain">``: "</" and "<!--" can only
    occur inside JSON strings, where the escaped forms are the same strings, so no line can end
    the element early."""
    return "\n".join(lines).replace("</", "<\\/").replace("<!--", "<\\u0021--")


def _csp_hash(text: str) -> str:
    import base64
    import hashlib
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode("utf-8")).digest()).decode() + "'"


def page(lines: list[str], live: bool = False, debug: bool = False) -> str:
    """The viewer page for checked trace lines. Its Content-Security-Policy allows only the
    page's own script and style (by hash: nothing a trace holds can run), no request but to
    the serving origin when ``live``, no form target, no base URL. ``debug``: the debugger's
    controls (``b3py.debug``), talking to the serving origin."""
    import re
    html = TEMPLATE.read_text(encoding="utf-8")
    html = html.replace("__LIVE__", "true" if live else "false", 1)
    html = html.replace("__DEBUG__", "true" if debug else "false", 1)
    script = re.search(r"<script>(.*?)</script>", html, re.S).group(1)  # type: ignore[union-attr]
    style = re.search(r"<style>(.*?)</style>", html, re.S).group(1)  # type: ignore[union-attr]
    connect = "'self'" if live else "'none'"
    csp = (f"default-src 'none'; script-src {_csp_hash(script)}; style-src {_csp_hash(style)}; "
           f"img-src data:; connect-src {connect}; form-action 'none'; base-uri 'none'")
    html = html.replace("__CSP__", csp, 1)
    return html.replace("__TRACE__", _embed(lines), 1)


def render(path: str | Path, live: bool = False) -> str:
    """The viewer page for the trace at ``path`` (``live``: it polls its server for more)."""
    return page(read_trace(path).lines, live)


def serve(path: str | Path, port: int = 8765, ready: Any = None) -> None:
    """Serve the page on 127.0.0.1:``port`` and the lines the trace gains while it is written
    (``GET /lines?from=N``: the complete, checked lines from line N on). Only requests whose
    ``Host`` is this server (``127.0.0.1:PORT`` or ``localhost:PORT``) are answered: a web page
    elsewhere cannot read the trace by rebinding a name of its own to 127.0.0.1. Runs until
    interrupted."""
    import urllib.parse
    read_trace(path)  # a clear error before listening
    p = Path(path)

    class Handler(_Local):
        def do_GET(self) -> None:  # noqa: N802
            if not self._local():
                return None
            url = urllib.parse.urlparse(self.path)
            if url.path in ("/", "/index.html"):
                try:
                    body = render(p, live=True)
                except ConfigError as e:
                    return self._refuse(500, f"{e}\n")
                self._send(body.encode("utf-8"), "text/html; charset=utf-8")
            elif url.path == "/lines":
                raw = (urllib.parse.parse_qs(url.query).get("from") or ["0"])[0]
                if not raw.isdigit() or len(raw) > 12:
                    return self._refuse(400, f"from={raw!r}: expected a line number (0, 1, ...)\n")
                start = int(raw)
                try:
                    text = p.read_text(encoding="utf-8")
                except (OSError, UnicodeDecodeError) as e:
                    return self._refuse(500, f"{p}: cannot read: {e}\n")
                complete = text[: text.rfind("\n") + 1]  # a line still being written waits
                lines = complete.split("\n")[start:]
                got = check_lines("\n".join(lines) + "\n" if lines else "", str(p), start + 1,
                                  header=start == 0, strict=False)  # stops at a bad line
                self._send("\n".join(got.lines).encode("utf-8"), "text/plain; charset=utf-8")
            elif url.path == "/favicon.ico":
                self._favicon()
            else:
                self._refuse(404, "not found\n")

    server = make_server(port, Handler)
    if ready is not None:
        ready(server.server_address[1])
    try:
        server.serve_forever()
    finally:
        server.server_close()
