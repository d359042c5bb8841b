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

    def __init__(self, generators: Sequence[np.random.Generator], block: int | None = None
                 ) -> None:
        """``block``: the raw outputs read ahead per generator (default: up to 1,024, less for
        many generators, 4 M in all; at least 16)."""
        for g in generators:
            if type(g.bit_generator) is not np.random.PCG64:
                raise TreeError(f"Streams reads PCG64 generators (numpy's default_rng), got "
                                f"{type(g.bit_generator).__name__}")
        self.generators = list(generators)
        n = len(self.generators)
        if block is None:
            block = min(BLOCK_MAX, READ_AHEAD // max(n, 1))
        self.block = block = max(16, int(block))
        self._buf = np.empty((n, block), np.uint64)
        self._half = np.zeros(n, bool)  # a high half waits for the next 32-bit draw
        self._u32 = np.zeros(n, np.uint64)
        for i, g in enumerate(self.generators):
            st = g.bit_generator.state
            self._half[i] = bool(st["has_uint32"])
            self._u32[i] = st["uinteger"]
            self._buf[i] = g.bit_generator.random_raw(block)
        self._flat = self._buf.reshape(-1)
        self._dbl = (self._flat >> np.uint64(11)).astype(np.float64) * _TO_DOUBLE  # as random()
        self._base = np.arange(n, dtype=np.int64) * block
        self._at = self._base.copy()  # the flat index of each agent's next raw output
        self._safe = block  # every agent has at least this many raw outputs left

    def __len__(self) -> int:
        return len(self.generators)

    def _rebalance(self) -> None:
        """Read on for the agents with less than half a block left (what they have not used
        moves to the front), so that every agent has at least half a block."""
        block = self.block
        left = self._base + block - self._at
        for i in (left < block // 2).nonzero()[0].tolist():
            p = int(self._at[i] - self._base[i])
            row = self._buf[i]
            rest = row[p:].copy()
            row[:len(rest)] = rest
            row[len(rest):] = self.generators[i].bit_generator.random_raw(p)
            lo = int(self._base[i])
            self._dbl[lo:lo + block] = (row >> np.uint64(11)).astype(np.float64) * _TO_DOUBLE
            self._at[i] = lo
        self._safe = int((self._base + block - self._at).min())

    def _next(self, agents: np.ndarray) -> np.ndarray:
        """The flat indices of the agents' next raw outputs, now used (each agent at most
        once: every call uses at most one output of an agent, so ``_safe`` calls can run
        before any agent runs out)."""
        if self._safe <= 0:
            self._rebalance()
        self._safe -= 1
        at = self._at.take(agents)
        self._at[agents] = at + 1
        return at

    def _raw(self, agents: np.ndarray) -> np.ndarray:
        """The next raw 64-bit output of each agent's generator (each agent at most once)."""
        return self._flat.take(self._next(agents))

    def random(self, agents: np.ndarray) -> np.ndarray:
        """``generators[a].random()`` for each agent ``a`` of ``agents`` (distinct agents)."""
        return self._dbl.take(self._next(agents))

    def _next32(self, agents: np.ndarray) -> np.ndarray:
        half = self._half.take(agents)
        if not np.count_nonzero(half):  # every agent starts a 64-bit output: its low half now
            raw = self._raw(agents)
            self._u32[agents] = raw >> np.uint64(32)
            self._half[agents] = True
            return raw & _U32
        out = np.empty(len(agents), np.uint64)
        if np.count_nonzero(half):
            at = agents[half]
            out[half] = self._u32.take(at)
            self._half[at] = False
        fresh = ~half
        if np.count_nonzero(fresh):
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
            go = (n > 1).nonzero()[0]
            if not len(go):
                return out
            who, excl = agents[go], n[go]
        m = self._next32(who) * excl
        left = m & _U32
        low = left < excl
        if np.count_nonzero(low):  # Lemire's rejection: (2^32 - n) mod n values are drawn again
            excl = np.broadcast_to(excl, who.shape)
            thr = (np.uint64(1 << 32) - excl) % excl
            again = (low & (left < thr)).nonzero()[0]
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
        unread = int(self._base[i] + self.block - self._at[i])
        bg = g.bit_generator
        bg.advance(-unread)  # (the raw outputs read ahead and not used)
        st = bg.state
        st["has_uint32"] = int(self._half[i])
        st["uinteger"] = int(self._u32[i])
        bg.state = st
        # (nothing read ahead now: a further draw reads on from the generator's state)
        self._at[i] = self._base[i] + self.block
        self._safe = 0
        return g
