"""The run plot's timeline as data: bars end in the tick their skill ended, so consecutive
skills touch and only skills that ran at once overlap; world values and verdicts on the
same time axis."""

from __future__ import annotations

from carve.runtime.trace import MonitorRecord, TraceEvent, TraceStep
from carve.sim.timeline import INSTANT_PERIODS, Bar, ValueSpan, VerdictMark, skill_bars, verdict_marks, world_spans


def _step(tick: int, events: str = "", world: dict[str, object] | None = None,
          monitors: tuple[MonitorRecord, ...] = ()) -> TraceStep:
    """``events``: 'go:R grasp:S' (leaf name, outcome)."""
    parsed = tuple(TraceEvent(0, name, outcome) for name, outcome in (e.split(":") for e in events.split()))
    return TraceStep(tick, "RUNNING", (parsed,), world=tuple(sorted((world or {}).items())),  # type: ignore[arg-type]
                     monitors=monitors)


# go runs in ticks 1-3 and succeeds in tick 3, where the Sequence starts grasp, which
# succeeds in tick 5; look runs beside go (a Parallel) from tick 2 to 3; beep is instant.
#   tick 1: go:R
#   tick 2: go:R look:R
#   tick 3: go:S look:F grasp:R beep:S
#   tick 4: grasp:R
#   tick 5: grasp:S
STEPS = [_step(0, world={"holding": "nothing"}), _step(1, "go:R", {"holding": "nothing"}),
         _step(2, "go:R look:R", {"holding": "nothing"}), _step(3, "go:S look:F grasp:R beep:S", {"holding": "nothing"}),
         _step(4, "grasp:R", {"holding": "nothing"}),
         _step(5, "grasp:S", {"holding": "right_arm"},
               (MonitorRecord("held", "satisfied", 5), MonitorRecord("one_arm", "violated", 5)))]


def test_each_run_of_a_skill_is_a_bar_from_its_first_to_its_last_tick() -> None:
    assert skill_bars(STEPS) == [Bar("go", 1, 3, "S"), Bar("look", 2, 3, "F"), Bar("beep", 3, 3, "S"),
                                 Bar("grasp", 3, 5, "S")]


def test_consecutive_skills_touch_and_only_skills_that_ran_at_once_overlap() -> None:
    spans = {bar.name: bar.span_s(0.1) for bar in skill_bars(STEPS)}
    go_end = spans["go"][0] + spans["go"][1]
    assert abs(go_end - spans["grasp"][0]) < 1e-9  # go ends where grasp starts: no tick of both
    look_start, look_width = spans["look"]
    assert spans["go"][0] < look_start < go_end  # look really ran beside go
    assert abs(spans["beep"][1] - INSTANT_PERIODS * 0.1) < 1e-9  # an instant skill is still visible


def test_a_world_value_is_a_span_up_to_the_tick_it_changed_in_and_constant_ones_are_left_out() -> None:
    steps = [*STEPS[:-1], _step(5, "grasp:S", {"holding": "right_arm", "still": 1})]
    steps = [_step(s.tick, "", {**dict(s.world), "still": 1}) for s in steps[:-1]] + [steps[-1]]
    assert world_spans(steps) == [ValueSpan("holding", "nothing", 0, 5), ValueSpan("holding", "right_arm", 5, 6)]


def test_each_property_is_marked_at_the_first_tick_its_verdict_was_reached() -> None:
    later = _step(6, "", {"holding": "right_arm"}, (MonitorRecord("one_arm", "violated", 5),))
    assert verdict_marks([*STEPS, later]) == [VerdictMark("held", "satisfied", 5), VerdictMark("one_arm", "violated", 5)]
