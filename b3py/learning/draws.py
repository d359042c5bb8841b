"""A learning node's draws, read ahead: exactly the values of its ``numpy.random.Generator``.

An ε-greedy decision draws one ``random()`` and, when it explores or breaks a tie, one
``integers(n)``. Called on the generator these cost about 0.25 µs and 1.0 µs each, which is a
large part of a learning node's tick. ``Draws`` reads the generator's raw 64-bit outputs ahead
in blocks (``bit_generator.random_raw``) and turns them into what ``Generator.random()`` and
``Generator.integers(n)`` return, with numpy's own arithmetic (as ``b3py.batch.streams`` does
for many generators at once): ``random()`` is ``(raw >> 11) · 2^-53``; ``integers(n)`` is
Lemire's bounded draw on 32-bit halves (a 64-bit output gives its low half first and keeps its
high half for the next 32-bit draw), rejection included; a bound of 1 draws nothing.

``generator()`` gives the generator back advanced to exactly where the draws left it (the raw
outputs read ahead and not used are given back with ``PCG64.advance``), so that anything that
reads or sets its state, or draws from it directly, sees what it would have without the
read-ahead. Only PCG64 generators (``default_rng``'s) are read ahead; any other is called.
"""

from __future__ import annotations

import numpy as np

_SHIFT = np.uint64(11)
_TO_DOUBLE = 1.0 / 9007199254740992.0
_LOW = 0xFFFFFFFF
#: raw outputs read at a time: the first block is small (a node seeded afresh for each trial
#: may make few draws), each next one twice the last, up to BLOCK_MAX
BLOCK_FIRST, BLOCK_MAX = 32, 1024


class Draws:
    """``random()`` and ``integers(n)`` of one generator, from raw outputs read ahead."""

    __slots__ = ("_gen", "_bg", "_dbl", "_raw", "_at", "_len", "_half", "_u32", "_block",
                 "_direct", "random", "integers")

    def __init__(self, generator: np.random.Generator, read_ahead: bool = True) -> None:
        """``read_ahead`` False: every draw is a call on the generator (as for a bit generator
        other than PCG64)."""
        self._gen = generator
        self._bg = generator.bit_generator
        self._direct = not read_ahead or type(self._bg) is not np.random.PCG64
        self._dbl: list[float] = []
        self._raw: list[int] = []
        self._at = self._len = 0
        self._half: bool | None = None  # None: read from the generator's state on next fill
        self._u32 = 0
        self._block = BLOCK_FIRST
        if self._direct:  # (not read ahead: the generator's own methods)
            self.random = self._direct_random
            self.integers = self._direct_integers
        else:
            self.random = self._random
            self.integers = self._integers

    def _direct_random(self) -> float:
        return self._gen.random()

    def _direct_integers(self, n: int) -> int:
        return int(self._gen.integers(n))

    def _fill(self) -> None:
        """Read the next block (what was not used of the last one has been used: ``_at`` is
        at its end, or the block was given back)."""
        if self._half is None:
            st = self._bg.state
            self._half = bool(st["has_uint32"])
            self._u32 = int(st["uinteger"])
        block = self._block
        raw = self._bg.random_raw(block)
        self._raw = raw.tolist()
        self._dbl = ((raw >> _SHIFT).astype(np.float64) * _TO_DOUBLE).tolist()
        self._at, self._len = 0, block
        if block < BLOCK_MAX:
            self._block = block * 2

    def _random(self) -> float:
        """``generator.random()``."""
        i = self._at
        if i == self._len:
            self._fill()
            i = 0
        self._at = i + 1
        return self._dbl[i]

    def _next32(self) -> int:
        if self._half:
            self._half = False
            return self._u32
        i = self._at
        if i == self._len:
            self._fill()
            i = 0
            if self._half:  # (the generator's state held a high half)
                self._half = False
                return self._u32
        self._at = i + 1
        raw = self._raw[i]
        self._u32 = raw >> 32
        self._half = True
        return raw & _LOW

    def _integers(self, n: int) -> int:
        """``int(generator.integers(n))`` for an int n ≥ 1."""
        if n <= 1:
            return 0
        m = self._next32() * n
        if (m & _LOW) < n:  # Lemire's rejection: (2^32 - n) mod n values are drawn again
            thr = ((1 << 32) - n) % n
            while (m & _LOW) < thr:
                m = self._next32() * n
        return m >> 32

    def generator(self) -> np.random.Generator:
        """The generator, advanced to where the draws left it (nothing read ahead after)."""
        if self._direct or self._half is None:
            return self._gen
        bg = self._bg
        unread = self._len - self._at
        if unread:
            bg.advance(-unread)
        st = bg.state
        st["has_uint32"] = int(self._half)
        st["uinteger"] = int(self._u32)
        bg.state = st
        self._at = self._len = 0
        self._half = None  # (whatever is drawn from it now, the next fill starts from its state)
        return self._gen
