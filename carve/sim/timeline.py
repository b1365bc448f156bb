"""What the run plot's timeline shows, as data: skill bars, world-value rows, verdicts.

Tick k of a run happens at (k - 1) periods of simulated time. A skill's bar starts at the
tick that started it and ends at the tick it ended in (its last answer), so the skill a
Sequence starts in that same tick begins where the previous one's bar ends: the bars of
two skills overlap only when the two really ran at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from carve.runtime.state import Value
from carve.runtime.trace import TraceStep

#: The width of the bar of a skill that started and ended in one tick [periods].
INSTANT_PERIODS = 0.25
#: The most world variables shown as rows (the ones that change, in name order).
MAX_WORLD_ROWS = 6


@dataclass(frozen=True)
class Bar:
    """One run of a leaf: from its first to its last tick, how it ended (S F H, or R: still running)."""

    name: str
    first_tick: int
    last_tick: int
    outcome: str

    def span_s(self, period_s: float) -> tuple[float, float]:
        """(left, width) in seconds of simulated time."""
        return (self.first_tick - 1) * period_s, max(self.last_tick - self.first_tick, INSTANT_PERIODS) * period_s


@dataclass(frozen=True)
class ValueSpan:
    """A world variable keeping one value from ``first_tick`` up to (not including) ``end_tick``."""

    name: str
    value: Value | None  # None: not set
    first_tick: int
    end_tick: int


@dataclass(frozen=True)
class VerdictMark:
    """The tick a monitor's verdict on a property was reached (violated or satisfied)."""

    property: str
    state: str
    tick: int


def skill_bars(steps: Sequence[TraceStep]) -> list[Bar]:
    """Every run of a leaf, in the order they started."""
    bars: list[Bar] = []
    running: dict[str, int] = {}
    for step in steps:
        for event in step.events:
            start = running.get(event.name, step.tick)
            if event.outcome == "R":
                running.setdefault(event.name, step.tick)
            else:
                running.pop(event.name, None)
                bars.append(Bar(event.name, start, step.tick, event.outcome))
    last = steps[-1].tick if steps else 0
    bars.extend(Bar(name, start, last, "R") for name, start in running.items())
    return sorted(bars, key=lambda bar: (bar.first_tick, bar.last_tick))


def world_spans(steps: Sequence[TraceStep]) -> list[ValueSpan]:
    """The values of the world variables that change during the run (at most
    :data:`MAX_WORLD_ROWS` of them), as spans of ticks."""
    if not steps:
        return []
    names = sorted({name for step in steps for name, _ in step.world})
    changing = [n for n in names if len({repr(step.value(n)) for step in steps if step.value(n) is not None}) > 1]
    spans: list[ValueSpan] = []
    end = steps[-1].tick + 1
    for name in changing[:MAX_WORLD_ROWS]:
        current: tuple[Value | None, int] | None = None
        for step in steps:
            value = step.value(name)
            if current is not None and value == current[0]:
                continue
            if current is not None:
                spans.append(ValueSpan(name, current[0], current[1], step.tick))
            current = (value, step.tick)
        if current is not None:
            spans.append(ValueSpan(name, current[0], current[1], end))
    return spans


def verdict_marks(steps: Sequence[TraceStep]) -> list[VerdictMark]:
    """The first tick each property's monitor said violated, or satisfied."""
    marks: dict[str, VerdictMark] = {}
    for step in steps:
        for record in step.monitors:
            if record.state in ("violated", "satisfied") and record.property not in marks:
                marks[record.property] = VerdictMark(record.property, record.state, step.tick)
    return sorted(marks.values(), key=lambda mark: (mark.tick, mark.property))
