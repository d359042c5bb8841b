"""``b3py``: validate, show, tick Behavior3 trees; run learning trials."""

from __future__ import annotations

import sys

import click

import b3py


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(b3py.__version__, prog_name="b3py")
def cli() -> None:
    """Behavior3 behavior trees with learning nodes."""


def main() -> None:
    try:
        cli.main(standalone_mode=False)
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.ClickException as e:
        e.show()
        sys.exit(e.exit_code)
    except click.Abort:
        click.echo("aborted", err=True)
        sys.exit(130)
    except b3py.B3Error as e:
        click.echo(e.show(), err=True)
        sys.exit(e.exit_code)
