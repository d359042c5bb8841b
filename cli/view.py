"""``view``: the trace viewer page (written, or served live on 127.0.0.1)."""

from __future__ import annotations

from pathlib import Path

import click

from b3py.base.errors import ConfigError

from .common import (
    _writable_file,
)


@click.command()
@click.argument("trace", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False),
              help="The page to write [default: TRACE with .html].")
@click.option("--serve", is_flag=True, help="Serve the page on 127.0.0.1 instead and follow the "
              "trace while it is still being written (a live view).")
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="With --serve (0: any free port).")
def view(trace: str, out: str | None, serve: bool, port: int) -> None:
    """Write a self-contained HTML page that replays a trace: the tree, a tick slider with
    play/step (← → space Home End; f fits the whole tree), node colours per tick, open nodes,
    the blackboard, learning decisions, breakpoints. No network: open it from file://.

    Example: b3py tick --scenario fire-2 -n 200 --trace run.jsonl && b3py view run.jsonl
    """
    from b3py.base.atomic import write_text
    from b3py.traces.viewer import page, read_trace
    if serve:
        from b3py.traces.viewer import serve as run_server
        try:
            run_server(trace, port, lambda p: click.echo(f"serving http://127.0.0.1:{p}/ "
                                                          "(Ctrl-C stops)", err=True))
        except OSError as e:
            raise ConfigError(f"--port {port}: cannot listen on 127.0.0.1 ({e.strerror or e})") \
                from None
        return
    target = Path(out) if out else Path(trace).with_suffix(".html")
    _writable_file(str(target), "--output")
    lines = read_trace(trace)
    if lines.warning:
        click.echo(f"warning: {lines.warning}", err=True)
    write_text(target, page(lines.lines))
    click.echo(f"wrote {target}")
