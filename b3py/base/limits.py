"""The limits every tree meets, classic or v2: how deep, how many nodes with its subtrees
expanded, and the interpreter's recursion limit raised to what a tree's depth needs."""

from __future__ import annotations

#: Deepest tree b3py loads (subtrees expanded). A tree raises the interpreter's recursion limit
#: to what its depth needs when it is built (``tree.room_for``); 2,000 levels is 6,000 frames,
#: well inside the C stack of CPython 3.10 (3.11+ does not use the C stack for them).
MAX_DEPTH = 2000


def max_depth() -> int:
    """Deepest tree the runtime ticks: each level costs up to three Python frames."""
    return MAX_DEPTH


#: Most nodes a tree may have once its subtrees are expanded (``max_nodes=``, ``--max-nodes``):
#: a 16 KB project whose trees each use the next one twice would otherwise expand to 2^30 nodes.
DEFAULT_MAX_NODES = 1_000_000


FRAMES_PER_LEVEL = 3  # a traced or hooked level: its driver, the composite's tick, a closer


def room_for(depth: int) -> None:
    """Make the interpreter's recursion limit fit a tree ``depth`` levels deep (never lower
    it): a deep tree ticks instead of raising RecursionError halfway down."""
    import sys
    need = FRAMES_PER_LEVEL * depth + 200
    if sys.getrecursionlimit() < need:
        sys.setrecursionlimit(need)
