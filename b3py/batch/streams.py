"""Many generators drawn from at once: the exact draws of N ``numpy.random.Generator``\\ s.

A batch of trials keeps each trial's own seeded generators, so that trial i's report is the
one its own loop gives. One ``rng.random()`` call costs about 0.5 µs, which bounds a batch that
calls each agent's generator in turn. ``Streams`` reads each generator's raw 64-bit outputs
ahead in blocks (``bit_generator.random_raw``: C speed) and turns them into the values numpy's
``Generator.random()`` and ``Generator.integers(n)`` return, for a subset of the agents at a
time, with numpy's own arithmetic: ``random()`` is ``(raw >> 11) · 2^-53``; ``integers(n)`` is
Lemire's bounded draw on 32-bit halves (a 64-bit output gives its low half first, and its high
half to the next 32-bit draw), rejection included. Only PCG64 generators (``default_rng``'s)
are read this way; ``tests/test_batch_trials.py`` checks the values draw for draw against the
generators themselves.

After a batch, ``generator(i)`` gives agent i's generator advanced to exactly where its draws
left it (its state as if the calls had been made on it).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from b3py.base.errors import TreeError

#: raw outputs read ahead per generator: up to 1,024, less for many generators (4 M in all)
BLOCK_MAX, READ_AHEAD = 1024, 1 << 22
_U32 = np.uint64(0xFFFFFFFF)
_TO_DOUBLE = 1.0 / 9007199254740992.0


class Streams:
    """The draws of ``generators`` (one per agent), agent subsets at a time."""

    def __init__(self, generators: Sequence[np.random.Generator]) -> None:
        for g in generators:
            if type(g.bit_generator) is not np.random.PCG64:
                raise TreeError(f"Streams reads PCG64 generators (numpy's default_rng), got "
                                f"{type(g.bit_generator).__name__}")
        self.generators = list(generators)
        n = len(self.generators)
        self.block = block = max(16, min(BLOCK_MAX, READ_AHEAD // max(n, 1)))
        self._buf = np.empty((n, block), np.uint64)
        self._pos = np.zeros(n, np.int64)
        self._half = np.zeros(n, bool)  # a high half waits for the next 32-bit draw
        self._u32 = np.zeros(n, np.uint64)
        for i, g in enumerate(self.generators):
            st = g.bit_generator.state
            self._half[i] = bool(st["has_uint32"])
            self._u32[i] = st["uinteger"]
            self._buf[i] = g.bit_generator.random_raw(block)
        self._flat = self._buf.reshape(-1)
        self._base = np.arange(n, dtype=np.int64) * block

    def __len__(self) -> int:
        return len(self.generators)

    def _refill(self, agents: np.ndarray) -> None:
        for i in agents.tolist():
            p = int(self._pos[i])
            rest = self._buf[i, p:].copy()
            self._buf[i, :len(rest)] = rest
            self._buf[i, len(rest):] = self.generators[i].bit_generator.random_raw(p)
            self._pos[i] = 0

    def _raw(self, agents: np.ndarray) -> np.ndarray:
        """The next raw 64-bit output of each agent's generator (each agent at most once)."""
        pos = self._pos.take(agents)
        if len(pos) and pos.max() >= self.block:
            self._refill(agents[pos >= self.block])
            pos = self._pos.take(agents)
        self._pos[agents] = pos + 1
        return self._flat.take(self._base.take(agents) + pos)

    def random(self, agents: np.ndarray) -> np.ndarray:
        """``generators[a].random()`` for each agent ``a`` of ``agents`` (distinct agents)."""
        return (self._raw(agents) >> np.uint64(11)).astype(np.float64) * _TO_DOUBLE

    def _next32(self, agents: np.ndarray) -> np.ndarray:
        half = self._half.take(agents)
        if not half.any():  # every agent starts a 64-bit output: its low half now
            raw = self._raw(agents)
            self._u32[agents] = raw >> np.uint64(32)
            self._half[agents] = True
            return raw & _U32
        out = np.empty(len(agents), np.uint64)
        if half.any():
            at = agents[half]
            out[half] = self._u32.take(at)
            self._half[at] = False
        fresh = ~half
        if fresh.any():
            at = agents[fresh]
            raw = self._raw(at)
            out[fresh] = raw & _U32
            self._u32[at] = raw >> np.uint64(32)
            self._half[at] = True
        return out

    def integers(self, agents: np.ndarray, n: Any) -> np.ndarray:
        """``generators[a].integers(n[a])`` for each agent (``n``: an array of one bound ≥ 1
        per agent, or one int for all): 0 ≤ value < n. A bound of 1 draws nothing, as
        numpy's."""
        if type(n) is int:  # one bound for all
            if n <= 1:
                return np.zeros(len(agents), np.int64)
            out = None
            who, excl = agents, np.uint64(n)
        else:
            n = np.asarray(n, np.uint64)
            out = np.zeros(len(agents), np.int64)
            go = np.flatnonzero(n > 1)
            if not len(go):
                return out
            who, excl = agents[go], n[go]
        m = self._next32(who) * excl
        left = m & _U32
        low = left < excl
        if low.any():  # Lemire's rejection: (2^32 - n) mod n values are drawn again
            excl = np.broadcast_to(excl, who.shape)
            thr = (np.uint64(1 << 32) - excl) % excl
            again = np.flatnonzero(low & (left < thr))
            while len(again):
                m[again] = self._next32(who[again]) * excl[again]
                left = m[again] & _U32
                again = again[left < thr[again]]
        got = (m >> np.uint64(32)).astype(np.int64)
        if out is None:
            return got
        out[go] = got
        return out

    def generator(self, i: int) -> np.random.Generator:
        """Agent i's generator, advanced to where its draws left it."""
        g = self.generators[i]
        unread = self.block - int(self._pos[i])
        bg = g.bit_generator
        bg.advance(-unread)  # (the raw outputs read ahead and not used)
        st = bg.state
        st["has_uint32"] = int(self._half[i])
        st["uinteger"] = int(self._u32[i])
        bg.state = st
        self._pos[i] = self.block  # (nothing read ahead: a further draw reads on from its state)
        return g
