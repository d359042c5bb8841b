"""Writing trees as editor 0.3.0 JSON files that the Behavior3 editor imports (``b3py.save``).

The data itself comes from ``b3py.core.dump`` (``tree.dump()``): children keep their order, nodes
keep ids, titles, descriptions, properties and positions, every node gets a ``display``, and a
tree that uses subtrees is written as a project whose used trees come first.
"""

from __future__ import annotations

import os
from typing import Any

from b3py.base.atomic import write_json
from b3py.core.dump import (  # noqa: F401  (their old place: b3py.writer)
    EDITOR_BUILTINS,
    VERSION,
    custom_node_entry,
    declared_entry,
    dump_tree,
)


def save(tree: Any, path: str | os.PathLike) -> None:
    """Write ``tree.dump()`` to ``path`` atomically (2-space JSON, as the editor exports).
    A value JSON cannot hold (NaN, infinity) is a TreeError naming where it is; the file on disk
    is then untouched."""
    from b3py.base.errors import TreeError, non_finite
    data = dump_tree(tree)
    bad = non_finite(data)
    if bad:
        raise TreeError(f"{path}: cannot write " + "; ".join(
            f"{p}: {v} (JSON has no NaN or infinity)" for p, v in bad[:5]) +
            (f" and {len(bad) - 5} more" if len(bad) > 5 else ""))
    write_json(path, data)
