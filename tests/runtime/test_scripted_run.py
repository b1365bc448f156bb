"""``carve run --skills scripted`` ticks a tree as ``carve tick`` does, whatever the tree.

The run goes through the executor, the observing engine and the monitors and writes the
run trace; ``carve tick`` steps the engine alone. Both must show the same leaf events,
tick by tick, on every tree (hypothesis, random trees and leaf scripts).
"""

from __future__ import annotations

import io
import re
import tempfile
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from carve.runtime.machine import TickMode
from carve.runtime.run import Run, RunOptions
from carve.runtime.scripted import parse_script_text
from carve.runtime.tick_trace import scripted_trace
from carve.runtime.trace import format_step, read_jsonl
from tests.runtime.random_trees import leaf_script, tree_xml
from tests.runtime.trees import tree

TICKS = 8


@st.composite
def scenario(draw: st.DrawFn) -> tuple[str, str, bool]:
    body, names = draw(tree_xml())
    script = re.sub(r"^@halt \d+$", "", draw(leaf_script(names)), flags=re.MULTILINE)  # a run's halts are its own
    return body, script, draw(st.booleans())


@settings(max_examples=40, deadline=None)
@given(scenario())
def test_a_scripted_run_shows_the_leaf_events_carve_tick_shows(case: tuple[str, str, bool]) -> None:
    body, script, exactly = case
    xml = f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree></root>'
    with tempfile.TemporaryDirectory() as directory:
        tree_path, script_path, trace_path = (Path(directory) / name for name in ("t.xml", "t.script", "t.jsonl"))
        tree_path.write_text(xml)
        script_path.write_text(script)
        out = io.StringIO()
        run = Run(RunOptions(str(tree_path), no_properties=True, skills="scripted", script=str(script_path),
                             exactly=exactly, max_ticks=TICKS, trace_out=str(trace_path), quiet=True), out, out)
        run.prepare()
        with run:
            summary = run.execute().summary
        steps = read_jsonl(trace_path).steps
    mode = TickMode.EXACTLY if exactly else TickMode.ONCE
    ticked = scripted_trace(tree(body), parse_script_text(script), summary.ticks, mode)
    assert [format_step(step) for step in steps[1:summary.ticks + 1]] == ticked
    if summary.outcome == "MAX_TICKS":  # the run halts the tree at its end; every leaf RUNNING is halted
        assert steps[-1].root == "IDLE" and all(call.outcome == "H" for call in steps[-1].leaves)
