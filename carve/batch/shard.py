"""``--shard K/N``: the K-th of N equal shares of a verification, for a CI matrix.

The work is every (tree, property) pair in the order the command line names them; the
K-th shard takes pairs K, K+N, K+2N, ... (counting from 1). Every machine of the matrix
computes the same list from the same checkout, so the N shards together check each pair
exactly once, and their sizes differ by at most one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, TypeVar

from carve.errors import CarveError

T = TypeVar("T")


@dataclass(frozen=True)
class Shard:
    index: int  # from 1
    count: int

    @staticmethod
    def parse(text: str) -> Shard:
        """``K/N`` with 1 <= K <= N."""
        parts = text.split("/")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise CarveError(f"--shard '{text}' is not K/N", expected="K/N, e.g. 2/4 (the second of 4 shares)",
                             found=text)
        index, count = int(parts[0]), int(parts[1])
        if not 1 <= index <= count:
            raise CarveError(f"--shard {text}: K must be between 1 and N", expected=f"1/{count} ... {count}/{count}"
                             if count else "N >= 1", found=text)
        return Shard(index, count)

    def select(self, work: Sequence[T]) -> list[T]:
        """This shard's items of ``work``."""
        return list(work[self.index - 1::self.count])

    def __str__(self) -> str:
        return f"{self.index}/{self.count}"


#: The whole of the work.
EVERYTHING = Shard(1, 1)
