"""``build``: Behavior3 v2 trees as the editors' build writes them."""

from __future__ import annotations

import sys
from pathlib import Path

import click

import b3py
from b3py.base.errors import B3Error

from .common import (
    palette_option,
)


@click.command()
@click.argument("source", type=click.Path(exists=True), metavar="WORKDIR|WORKSPACE|TREE")
@click.option("-o", "--output", "out", type=click.Path(file_okay=False), required=True,
              help="Folder for the built trees (each at its path relative to the work folder).")
@palette_option
def build(source: str, out: str, palette: str | None) -> None:
    """Build Behavior3 v2 trees as the editors' build does: subtrees inlined, overrides applied,
    argument defaults filled, ids renumbered with the tree's prefix, editor-only keys dropped,
    `export: false` trees skipped.

    Every tree is checked against the palette; every problem of every tree is printed at the
    end. Exit 0 when clean, 2 when any tree has errors (the trees are written either way, as the
    editors write them).

    Example: b3py build sample/workspace.b3-workspace -o build/
    """
    from b3py import v2
    from b3py.base.atomic import write_text
    from b3py.base.errors import count_line, summarize
    from b3py.runs.outdir import writable_dir
    from b3py.v2 import build as vb
    from b3py.v2.palette import find_workdir
    src = Path(source)
    if src.is_dir():
        workdir = src
        pal = Path(palette) if palette else (src / v2.palette.PALETTE_NAME
                                             if (src / v2.palette.PALETTE_NAME).is_file() else None)
        trees = vb.tree_files(workdir)
    elif src.suffix == ".b3-workspace":
        workdir = src.resolve().parent
        pal = Path(palette) if palette else (workdir / v2.palette.PALETTE_NAME
                                             if (workdir / v2.palette.PALETTE_NAME).is_file()
                                             else None)
        trees = vb.tree_files(workdir)
    else:
        workdir, found, _ = find_workdir(src)
        pal = Path(palette) if palette else found
        trees = [src]
    out_dir = Path(out)
    writable_dir(out_dir, "--output")
    if out_dir.resolve() == workdir.resolve() or workdir.resolve() in out_dir.resolve().parents:
        trees = [t for t in trees if out_dir.resolve() not in t.resolve().parents]
    errors: list = []
    warnings: list = []
    built = skipped = unread = 0
    for t in trees:
        parse_warnings: list = []
        try:
            data, _ = b3py.loader.read_source(str(t), parse_warnings)
        except B3Error as e:
            errors += getattr(e, "problems", [])
            unread += 1  # (counted among the files: its errors are)
            continue
        if not v2.is_v2(data):
            continue  # not a tree (a palette, a settings file)
        try:
            proj = v2.open_tree(t, pal, workdir=workdir, data=data,
                                parse_warnings=parse_warnings)
        except B3Error as e:
            errors += getattr(e, "problems", [])
            unread += 1
            continue
        errors += proj.errors
        warnings += proj.warnings
        tree = vb.build_tree(proj.tree, proj.palette)
        if tree is None:
            skipped += 1
            click.echo(f"skip: {t} (export: false)")
            if len(trees) == 1:
                click.echo(f"{t}: the tree has \"export\": false (a tree in progress, which the "
                           "editors' build skips): nothing written; set export to true to build "
                           "it (`b3py tick` and `validate` take it as it is)", err=True)
            continue
        rel = t.resolve().relative_to(workdir.resolve()) if workdir.resolve() in \
            t.resolve().parents else Path(t.name)
        dest = out_dir / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        write_text(dest, vb.dumps(tree))
        built += 1
        click.echo(f"build: {dest}")
    for line in summarize(list(dict.fromkeys(errors + warnings))):
        click.echo(line, err=True)
    click.echo(f"built {built} tree(s), skipped {skipped}"
               + (f", {unread} not read (errors above)" if unread else "") + "; "
               + count_line(len(set(errors)), len(set(warnings)), built + skipped + unread),
               err=True)
    if errors:
        sys.exit(2)
