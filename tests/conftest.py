"""Shared test set-up: paths, and the helpers module on sys.path."""

from __future__ import annotations

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

# A shell that starts a command in the background without job control (``cmd &`` in a script,
# ``nohup``) makes it ignore SIGINT, and Python then leaves Ctrl-C ignored: the tests of what
# Ctrl-C does would fail for how they were started, not for what b3py does. Ctrl-C is handled
# as in a terminal (the processes the tests start inherit a default disposition on exec).
import signal  # noqa: E402

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
