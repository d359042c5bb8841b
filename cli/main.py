"""``b3py``: validate, show and tick Behavior3 trees; run learning trials; inspect Q-tables.

The command line, assembled: each command group is a module of its own (``check``: validate,
show, nodes, upgrade; ``ticking``; ``running``: trials; ``sweeping``; ``view``; ``building``:
v2 build; ``qtables``), the shared options and error handling are in ``common``.
"""

from __future__ import annotations

import sys

import click

import b3py
from b3py.base.errors import B3Error

from . import building, check, qtables, running, sweeping, ticking, view
from .common import Group, _quiet_stdout


@click.group(cls=Group,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(b3py.__version__, prog_name="b3py")
def cli() -> None:
    """Behavior3 behavior trees with learning nodes.

    Load trees made in the Behavior3 editor, check them, draw them, tick them, and run the
    paper's learning experiments on them.
    """


cli.add_command(check.validate)
cli.add_command(check.show)
cli.add_command(check.nodes_cmd)
cli.add_command(check.upgrade)
cli.add_command(view.view)
cli.add_command(ticking.tick)
cli.add_command(running.trials)
cli.add_command(building.build)
cli.add_command(sweeping.sweep)
cli.add_command(qtables.qtable)


def main() -> None:
    """Entry point: B3Errors print their message and exit with their code, never a traceback;
    a closed pipe (``b3py ... | head``) ends quietly; text the terminal cannot encode is escaped."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")  # type: ignore[union-attr]
        except (AttributeError, ValueError):
            pass
    try:
        rc = cli.main(standalone_mode=False)
        sys.stdout.flush()
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.ClickException as e:
        e.show()
        sys.exit(e.exit_code)
    except (click.Abort, KeyboardInterrupt):
        click.echo("aborted", err=True)
        sys.exit(130)
    except B3Error as e:
        click.echo(e.show(), err=True)
        sys.exit(e.exit_code)
    except BrokenPipeError:
        _quiet_stdout()
        sys.exit(0)
    sys.exit(rc if isinstance(rc, int) else 0)


if __name__ == "__main__":
    main()
