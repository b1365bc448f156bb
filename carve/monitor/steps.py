"""Root ticks from the transition stream: observed steps, and the ticks no transition shows.

BT.CPP's publisher records every ``setStatus`` that changes a node's status, in order,
timed in microseconds since recording started; nothing marks where a root tick begins
or ends. What the stream can show:

- the transitions of one ``tickOnce`` come in a burst: a tick takes microseconds to a
  few milliseconds, and the executor ticks every period (``--period-ms``). A gap of more
  than ``gap_us`` (half a period by default) between two transitions is a tick boundary;
- a root that went back to IDLE (the reset after it returned SUCCESS or FAILURE, or a
  halt of the tree) ended its tick: the next transition that is not to IDLE starts a
  new one, whatever the gap.

An :class:`ObservedStep` is one such burst: one root tick, as long as the executor's
ticks take less than ``gap_us`` and come at least ``gap_us`` apart. A tick in which no
status changes (every RUNNING leaf answers RUNNING again, every condition the same) is
not in the stream at all: :func:`unseen_ticks` estimates how many there were from the
time between two steps, were the executor ticking every period (an estimate only: an
executor that falls behind and catches up, or waits, breaks it, so nothing is decided
on it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

from carve.groot2.protocol import Transition
from carve.runtime.status import IDLE


@dataclass(frozen=True, slots=True)
class ObservedStep:
    """The transitions of one root tick, in the executor's order."""

    transitions: tuple[Transition, ...]

    @property
    def start_us(self) -> int:
        return self.transitions[0].time_us

    @property
    def end_us(self) -> int:
        return self.transitions[-1].time_us


class Segmenter:
    """Cuts the stream of ``root``'s tree into steps (see the module's docstring)."""

    def __init__(self, root: int, gap_us: int) -> None:
        self.root = root
        self.gap_us = gap_us
        self._current: list[Transition] = []
        self._root_idle = False  # the current step reset the root: the tick is over
        self._closed: list[ObservedStep] = []

    def add(self, transitions: Iterable[Transition]) -> None:
        for transition in transitions:
            current = self._current
            if current and (transition.time_us - current[-1].time_us > self.gap_us or
                            (self._root_idle and transition.status != IDLE)):
                self._close()
            self._current.append(transition)
            if transition.uid == self.root:
                self._root_idle = transition.status == IDLE

    def _close(self) -> None:
        self._closed.append(ObservedStep(tuple(self._current)))
        self._current = []
        self._root_idle = False

    def take(self, now_us: int | None) -> list[ObservedStep]:
        """The steps that are over: every one but the last, which is over too once the
        publisher's clock (``now_us``, None: not known) is more than a gap past its last transition."""
        if self._current and now_us is not None and now_us - self._current[-1].time_us > self.gap_us:
            self._close()
        closed, self._closed = self._closed, []
        return closed

    def flush(self) -> list[ObservedStep]:
        """Every step, the last one closed too (the stream is over)."""
        if self._current:
            self._close()
        return self.take(None)


def unseen_ticks(previous_start_us: int, start_us: int, period_us: int) -> int:
    """About how many ticks between two steps that started at these times changed nothing (an estimate)."""
    return max(0, round((start_us - previous_start_us) / period_us) - 1)
