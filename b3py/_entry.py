"""The ``b3py`` console script: a Ctrl-C while the command line is still importing ends quietly
(exit 130), as it does once it runs."""

from __future__ import annotations

import os
import signal
import sys


def main() -> None:
    # b3py does no linear algebra: the BLAS thread pool numpy starts on import (a thread per
    # core) is only CPU spent at start-up, and with --jobs N it oversubscribes the cores N
    # times. One thread, as Dask's worker processes have it; a value the user set is kept.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    hit: list[int] = []
    # while importing, Ctrl-C is only noted: a KeyboardInterrupt raised in the middle of an
    # import (or of importlib's own bookkeeping) would print a traceback
    signal.signal(signal.SIGINT, lambda *_: hit.append(1))
    try:
        from .cli.main import main as run
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if hit:
        sys.stderr.write("aborted\n")
        sys.exit(130)
    run()
