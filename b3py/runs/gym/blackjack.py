"""Blackjack-v1 scored exactly. Gymnasium's Blackjack has no transition table, but its rules
are small: cards drawn with replacement from 1–9 and four 10s, the dealer draws to 17, a
usable ace counts 11, and (``sab=True``, as Blackjack-v1 is registered) a natural the player
sticks on wins unless the dealer has one too. This is those rules as probabilities, so the
optimum and a policy's expected return are sums, not samples. (``natural=True``, the 1.5
payout, is not modelled: no exact score then.)
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

CARDS = {**{c: 1 / 13 for c in range(1, 10)}, 10: 4 / 13}


def _add(total: int, usable: bool, card: int) -> tuple[int, bool]:
    """A hand's (sum, usable ace) after one more card (only the sum and the ace matter)."""
    raw = (total - 10 if usable else total) + card
    # an ace that is not usable now never will be (the raw sum only grows), so only a usable
    # ace or this card can make the new hand's ace usable
    if (usable or card == 1) and raw + 10 <= 21:
        return raw + 10, True
    return raw, False


@cache
def _dealer(total: int, usable: bool) -> tuple[tuple[int, float], ...]:
    """The dealer's final score (0: bust) from a hand, as (score, probability) pairs."""
    if total > 21:
        return ((0, 1.0),)
    if total >= 17:
        return ((total, 1.0),)
    out: dict[int, float] = {}
    for c, p in CARDS.items():
        for s, q in _dealer(*_add(total, usable, c)):
            out[s] = out.get(s, 0.0) + p * q
    return tuple(sorted(out.items()))


@cache
def dealer_final(showing: int) -> tuple[tuple[int, float], ...]:
    """The dealer's final score given the card shown (the hidden one drawn like any other)."""
    out: dict[int, float] = {}
    for c, p in CARDS.items():
        usable = 1 in (showing, c)
        total = showing + c + (10 if usable else 0)
        for s, q in _dealer(total, usable):
            out[s] = out.get(s, 0.0) + p * q
    return tuple(sorted(out.items()))


def stick_value(total: int, showing: int) -> float:
    return sum(q * ((total > s) - (total < s)) for s, q in dealer_final(showing))


def natural_stick_value(showing: int, sab: bool) -> float:
    """Sticking on a natural: with ``sab`` it wins unless the dealer's hidden card makes a
    natural too (a tie); without, it is a 21 like any other."""
    if not sab:
        return stick_value(21, showing)
    dealer_natural = CARDS[10] if showing == 1 else CARDS[1] if showing == 10 else 0.0
    return 1.0 - dealer_natural


def starts() -> list[tuple[tuple[tuple[int, int, int], bool], float]]:
    """Every first observation (player sum, dealer card, usable ace), and whether the hand is
    a natural (an ace and a 10: the observation alone does not tell), with its probability."""
    out: dict[tuple[tuple[int, int, int], bool], float] = {}
    for a, pa in CARDS.items():
        for b, pb in CARDS.items():
            usable = 1 in (a, b)
            total = a + b + (10 if usable else 0)
            for d, pd in CARDS.items():
                key = ((total, d, int(usable)), sorted((a, b)) == [1, 10])
                out[key] = out.get(key, 0.0) + pa * pb * pd
    return sorted(out.items())


def observations() -> list[tuple[int, int, int]]:
    """Every observation a hand can show before it busts."""
    return [(t, d, u) for t in range(4, 22) for d in range(1, 11) for u in (0, 1)
            if not (u and t < 12)]


def evaluate(policy: Callable[[tuple[int, int, int]], int | None], sab: bool = True) -> float:
    """The expected return of ``policy`` (observation → 0 stick, 1 hit; None: it takes no
    action there, and the hand is lost to it: 0 from then on)."""
    memo: dict[tuple[int, int, int], float] = {}

    def value(obs: tuple[int, int, int]) -> float:
        if obs in memo:
            return memo[obs]
        total, showing, usable = obs
        a = policy(obs)
        probs = {a: 1.0} if a is None or isinstance(a, int) else a  # (ties: {0: .5, 1: .5})
        v = 0.0
        for act, pa in probs.items():
            if act is None:
                continue  # no action: nothing more
            if act == 0:
                v += pa * stick_value(total, showing)
                continue
            for c, p in CARDS.items():
                t2, u2 = _add(total, bool(usable), c)
                v += pa * p * (-1.0 if t2 > 21 else value((t2, showing, int(u2))))
        memo[obs] = v
        return v

    def first(obs: tuple[int, int, int], natural: bool) -> float:
        if not natural:
            return value(obs)
        a = policy(obs)
        stick = 1.0 if a == 0 else a.get(0, 0.0) if isinstance(a, dict) else 0.0
        if stick == 0.0:
            return value(obs)
        # (the continuation after a hit from the natural: value() less its stick share)
        hit = value(obs) - stick * stick_value(21, obs[1])
        return stick * natural_stick_value(obs[1], sab) + hit
    return sum(p * first(o, nat) for (o, nat), p in starts())


def optimum(sab: bool = True) -> float:
    """The best expected return (stick or hit, whichever is worth more, in every state) of a
    policy of the observation: on a natural it plays as on any soft 21."""
    memo: dict[tuple[int, int, int], float] = {}

    def best(obs: tuple[int, int, int]) -> float:
        if obs not in memo:
            total, showing, usable = obs
            hit = 0.0
            for c, p in CARDS.items():
                t2, u2 = _add(total, bool(usable), c)
                hit += p * (-1.0 if t2 > 21 else best((t2, showing, int(u2))))
            memo[obs] = max(stick_value(total, showing), hit)
        return memo[obs]
    # a soft 21 is best stuck on (hitting cannot beat it), natural or not
    return sum(p * (natural_stick_value(o[1], sab) if nat else best(o))
               for (o, nat), p in starts())


class Score:
    """Blackjack's exact scores in the shape the trials use (``exact.Table``'s)."""

    deterministic = False

    def __init__(self, sab: bool) -> None:
        self.sab = sab
        self.obs = observations()
        self.index = {o: i for i, o in enumerate(self.obs)}
        self.n_states = len(self.obs)
        self.n_actions = 2

    def optimum(self, horizon: int = 0) -> float:
        return optimum(self.sab)

    def evaluate_actions(self, actions: dict) -> float:
        """``actions``: observation → action (absent: none taken)."""
        return evaluate(lambda o: actions.get(o), self.sab)

    def evaluate_q(self, q: object) -> float:
        """A Q-table over ``self.obs`` (rows) as a greedy policy, ties uniform."""
        import numpy as np
        q = np.asarray(q)

        def pol(o: tuple[int, int, int]) -> dict:
            row = q[self.index[o]]
            ties = np.flatnonzero(row == row.max())
            return {int(a): 1.0 / len(ties) for a in ties}
        return evaluate(pol, self.sab)


def score_for(env: object) -> Score | None:
    """Blackjack's exact scores, when its rules are the modelled ones (``natural=False``)."""
    u = getattr(env, "unwrapped", env)
    if type(u).__name__ != "BlackjackEnv" or getattr(u, "natural", False):
        return None
    return Score(bool(getattr(u, "sab", False)))
