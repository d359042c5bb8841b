"""The C heap under a batch's arrays.

A batch tick makes and frees numpy arrays of the agents' size at every node. With glibc's
default settings a free that leaves more than its trim threshold at the top of the heap gives
that memory back to the system, and the next tick takes it again page by page: each page a
fault that zeroes 4 KiB. At 100,000 agents on a 7-node tree that was some 490 faults a tick and
60 % of its time (bench/bench_batch.py; 50,000 agents the same, 20,000 and 200,000 not: it
depends on where glibc's moving thresholds end up). A pad kept at the top of the heap (glibc's
``M_TOP_PAD``, the ``MALLOC_TOP_PAD_`` environment variable) ends it: the freed arrays' pages
stay with the process for the next tick.

``BatchTree`` asks for a pad when it has at least ``AUTO_AGENTS`` agents (``heap_pad=0``: leave
the allocator alone). The pad is process-wide: the process keeps up to that much freed memory
instead of returning it. Nothing changes where the C library is not glibc, or where the
environment sets ``MALLOC_TOP_PAD_`` (the user's own choice stands).
"""

from __future__ import annotations

import os
import sys
from typing import Any

#: glibc's mallopt parameter number for the top pad (malloc.h: M_TOP_PAD)
M_TOP_PAD = -2
#: BatchTree reserves a pad from this many agents on (smaller arrays stay below the thresholds)
AUTO_AGENTS = 8_192
MIB = 1 << 20

_state: dict[str, Any] = {"pad": 0, "mallopt": None}


def _mallopt() -> Any:
    """glibc's ``mallopt``, or False where there is none."""
    f = _state["mallopt"]
    if f is None:
        f = False
        if sys.platform.startswith("linux"):
            import ctypes
            import platform
            if platform.libc_ver()[0] == "glibc":
                try:
                    f = ctypes.CDLL(None).mallopt
                    f.argtypes = (ctypes.c_int, ctypes.c_int)
                    f.restype = ctypes.c_int
                except (OSError, AttributeError):
                    f = False
        _state["mallopt"] = f
    return f


def reserve(nbytes: int) -> bool:
    """Keep ``nbytes`` of freed memory at the top of the C heap (never less than a pad set
    before). Returns whether a pad of at least that size is in place: False where the C library
    is not glibc, or ``MALLOC_TOP_PAD_`` is set (then it is left as the environment says)."""
    nbytes = int(min(max(nbytes, 0), 2 ** 31 - 1))
    if "MALLOC_TOP_PAD_" in os.environ:
        return False
    if nbytes <= _state["pad"]:
        return True
    f = _mallopt()
    if not f or f(M_TOP_PAD, nbytes) != 1:
        return False
    _state["pad"] = nbytes
    return True


def pad_for(agents: int) -> int:
    """The pad a batch of ``agents`` agents asks for: 160 bytes an agent (a tick's temporaries
    on the npc tree at 10^5 agents), at least 16 MiB, at most 64 MiB; none below AUTO_AGENTS."""
    if agents < AUTO_AGENTS:
        return 0
    return min(64 * MIB, max(16 * MIB, 160 * agents))


def pad() -> int:
    """The pad this process set through ``reserve`` (0: none)."""
    return int(_state["pad"])
