"""One source of random decisions for the generator: hypothesis in tests, a seeded RNG in the benchmark.

The generator asks a :class:`Draw` for integers, booleans and picks; under hypothesis
every decision is a draw (so failing systems shrink), in the benchmark a
:class:`random.Random` seeded per case makes case ``i`` of seed ``s`` reproducible.
"""

from __future__ import annotations

import random
from typing import Protocol, Sequence, TypeVar

from hypothesis import strategies as st

T = TypeVar("T")


class Draw(Protocol):
    def integer(self, low: int, high: int) -> int: ...

    def boolean(self, p_true: float = 0.5) -> bool: ...

    def pick(self, options: Sequence[T]) -> T: ...


class HypothesisDraw:
    """Decisions drawn through hypothesis (inside ``@st.composite``)."""

    def __init__(self, draw: st.DrawFn) -> None:
        self._draw = draw

    def integer(self, low: int, high: int) -> int:
        return self._draw(st.integers(low, high))

    def boolean(self, p_true: float = 0.5) -> bool:
        # hypothesis has no biased coin; a small die keeps shrinking towards False
        sides = max(2, round(1 / min(max(p_true, 0.01), 0.99)))
        return self._draw(st.integers(0, sides - 1)) == sides - 1 if p_true < 0.5 else self._draw(st.booleans())

    def pick(self, options: Sequence[T]) -> T:
        return self._draw(st.sampled_from(options))


class RandomDraw:
    """Decisions from a seeded :class:`random.Random`."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng

    def integer(self, low: int, high: int) -> int:
        return self.rng.randint(low, high)

    def boolean(self, p_true: float = 0.5) -> bool:
        return self.rng.random() < p_true

    def pick(self, options: Sequence[T]) -> T:
        return options[self.rng.randrange(len(options))]
