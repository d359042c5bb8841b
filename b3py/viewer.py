"""``b3py view``: one self-contained HTML page that replays a trace (``b3py/viewer.html``).

No network, no CDN, nothing fetched when the page is viewed: the page's own script and styles
are inline, and the trace is embedded as text that the page decodes tick by tick on demand (a
Content-Security-Policy forbids every request). Opens from ``file://`` in any current browser.
"""

from __future__ import annotations

import json
from pathlib import Path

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


def render(path: str | Path) -> str:
    """The viewer page for the trace at ``path``."""
    text = read_trace(path)
    # the JSON lines go in as they are: "</" can only occur inside a JSON string, where "<\/"
    # is the same string, so no line can end the script element early
    data = text.replace("</", "<\\/").replace("<!--", "<\\u0021--")
    return TEMPLATE.read_text(encoding="utf-8").replace("__TRACE__", data, 1)
