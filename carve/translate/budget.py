"""The time a translation may take: a deadline checked once per node of the tree.

A large tree takes seconds to translate (the symbolic tick goes through every node, for
every wake-up pass), time that belongs to the property's ``--timeout``. The caller sets
the deadline around :func:`~carve.translate.translate` with :func:`translating_until`;
the translation calls :func:`check` as it goes (per node ticked or halted, per node
declared, per candidate lemma's node) and raises :class:`TranslationTimeout` once the
deadline has passed, which the engines report as UNKNOWN. Without a deadline (the
default) :func:`check` does nothing.
"""

from __future__ import annotations

import contextlib
import contextvars
import time
from typing import Iterator

_END: contextvars.ContextVar[float | None] = contextvars.ContextVar("carve_translation_end", default=None)


class TranslationTimeout(Exception):
    """The translation ran past its deadline (:func:`time.monotonic` ``end``)."""

    def __init__(self, end: float) -> None:
        super().__init__("the translation ran past its deadline")
        self.end = end


@contextlib.contextmanager
def translating_until(end: float | None) -> Iterator[None]:
    """Translations in this block stop at ``end`` (a :func:`time.monotonic` instant; None: never)."""
    token = _END.set(end)
    try:
        yield
    finally:
        _END.reset(token)


def check() -> None:
    """Raise :class:`TranslationTimeout` when the deadline of the translation has passed."""
    end = _END.get()
    if end is not None and time.monotonic() > end:
        raise TranslationTimeout(end)
