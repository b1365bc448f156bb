"""The closed system's clock: set back to 0 after every tick, exactly as good as the executor's.

The executor runs root tick k at (k-1)·period on an absolute clock; the closed system of
``carve verify`` keeps its clock at 0 and moves the times in node memory instead
(``Engine.shift_clock``). Both must tick every tree the same, for every node that reads
the clock, at any period: that is what makes a timing verdict a verdict about the run.
"""

from __future__ import annotations

import inspect

from hypothesis import given, settings
from hypothesis import strategies as st

from carve.model.registry import known_ids
from carve.runtime.engine import Engine
from carve.runtime.nodes.base import Runner
from carve.runtime.registry import runner_factory
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.tick_trace import format_tick
from tests.runtime.trees import tree

CLOCKED = ('<Timeout msec="{ms}">{child}</Timeout>', '<Delay delay_msec="{ms}">{child}</Delay>',
           '<Sequence><Sleep msec="{ms}"/>{child}</Sequence>', '<RateController hz="{hz}">{child}</RateController>',
           '<SpeedController min_rate="0.5" max_rate="{hz}" min_speed="0.0" max_speed="1.0">{child}</SpeedController>')
# the controls that re-tick a completed child while a later one runs come twice: there a
# rate limiter waits for its period
CONTROLS = ("Sequence", "Fallback", "ReactiveSequence", "ReactiveFallback", "PipelineSequence", "SequenceWithMemory",
            "PipelineSequence", "ReactiveSequence")


@st.composite
def clocked_tree(draw: st.DrawFn) -> tuple[str, list[str]]:
    """A random tree of controls over leaves, timers and rate limiters."""
    names: list[str] = []

    def leaf() -> str:
        names.append(f"L{len(names) + 1}")
        return f'<A name="{names[-1]}"/>'

    def node(depth: int) -> str:
        if depth > 0 and (depth >= 3 or len(names) >= 6 or draw(st.integers(0, 3)) == 0):
            return leaf()
        if depth > 0 and draw(st.booleans()):
            wrapper = draw(st.sampled_from(CLOCKED))
            return wrapper.format(ms=draw(st.sampled_from((0, 30, 100, 150, 250, 1000))),
                                  hz=draw(st.sampled_from(("1", "3", "7.5", "10", "0.4"))), child=node(depth + 1))
        kind = draw(st.sampled_from(CONTROLS))
        return f"<{kind}>{''.join(node(depth + 1) for _ in range(draw(st.integers(2, 3))))}</{kind}>"

    return node(0), names


def _scripts(names: list[str]) -> st.SearchStrategy[str]:
    return st.lists(st.lists(st.sampled_from("SFRRR"), min_size=1, max_size=6), min_size=len(names),
                    max_size=len(names)).map(
        lambda plans: "\n".join(f"{name}: {', '.join(plan)} *" for name, plan in zip(names, plans)))


def _ticks(body: str, script: str, period_ms: int, ticks: int, shifted: bool) -> list[str]:
    engine = Engine(tree(body + ""))
    engine_leaves = ScriptedLeaves(parse_script_text(script))
    state = engine.initial_state()
    lines = []
    for tick in range(1, ticks + 1):
        if not shifted:
            state = state.with_time((tick - 1) * period_ms)  # the executor's clock
        state, result = engine.step(state, engine_leaves)
        lines.append(format_tick(tick, result))
        if shifted:  # the closed system's: back to 0, times in memory moved
            state = engine.shift_clock(state.with_time(state.now_ms + period_ms), state.now_ms + period_ms)
            assert state.now_ms == 0
    return lines


@settings(max_examples=300, deadline=None)
@given(st.data(), st.sampled_from((10, 33, 50, 100, 250)))
def test_a_clock_set_back_to_zero_after_every_tick_ticks_every_tree_as_the_executors_clock(
        data: st.DataObject, period_ms: int) -> None:
    body, names = data.draw(clocked_tree())
    script = data.draw(_scripts(names))
    entries = '<Script code="robot_speed := 0.7"/>' if "SpeedController" in body else ""
    body = f"<Sequence>{entries}{body}</Sequence>" if entries else body
    assert _ticks(body, script, period_ms, 40, shifted=True) == _ticks(body, script, period_ms, 40, shifted=False)


def test_a_rate_controller_in_a_pipeline_fires_again_after_its_period_on_the_closed_systems_clock() -> None:
    # The case: with the clock reset to 0 and the start of the period kept, the
    # planner never ran again while the controller followed the path.
    body = '<PipelineSequence><RateController hz="1"><A name="plan"/></RateController><A name="follow"/></PipelineSequence>'
    shifted = _ticks(body, "plan: S *\nfollow: R *", 100, 12, shifted=True)
    assert shifted == _ticks(body, "plan: S *\nfollow: R *", 100, 12, shifted=False)
    assert shifted[0] == "1 RUNNING plan:S follow:R"
    assert shifted[1:10] == [f"{tick} RUNNING follow:R" for tick in range(2, 11)]
    assert shifted[10] == "11 RUNNING plan:S follow:R"  # t = 1000 ms, a full period after t = 0


def test_every_node_type_that_reads_the_clock_says_so_and_can_shift_its_memory() -> None:
    # A runner that keeps times but not the way to shift them would make the closed system
    # reset its clock under it: the class of bug where RateController never fired again.
    checked = 0
    for node_id in known_ids():
        factory = runner_factory(node_id)
        if factory is None or not isinstance(factory, type):
            continue
        classes = [cls for cls in factory.__mro__ if issubclass(cls, Runner) and cls is not Runner]
        reads = any("now_ms" in inspect.getsource(cls) for cls in classes)
        assert reads == factory.reads_clock, f"{node_id}: reads the clock: {reads}, declares reads_clock: " \
                                             f"{factory.reads_clock}"
        if reads:
            assert any("shift_clock" in vars(cls) for cls in classes), node_id
            checked += 1
    assert checked >= 5  # Timeout, Delay, Sleep, RateController, SpeedController
