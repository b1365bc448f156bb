"""SubTree blackboard scoping, scripts, and scripted pre-/post-conditions."""

from carve.runtime.engine import Engine
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from tests.runtime.trees import trace, tree

SUB = ('<BehaviorTree ID="Sub"><Sequence><Script code="inner := 7; seen := outer_in"/>'
       '<ScriptCondition code="seen == 5"/></Sequence></BehaviorTree>')


def _board(body: str, *subtrees: str, entries: dict[str, object] | None = None) -> dict[str, object]:
    t = tree(body, *subtrees)
    engine = Engine(t)
    state = engine.initial_state(entries)  # type: ignore[arg-type]
    state, _ = engine.step(state, ScriptedLeaves(parse_script_text("default: S")))
    return dict(state.blackboard)


def test_subtree_remaps_ports_to_the_parents_entries() -> None:
    body = '<SubTree ID="Sub" outer_in="{x}" inner="{y}" seen="{=}"/>'
    board = _board(body, SUB, entries={"x": 5})
    assert board["y"] == 7 and board["seen"] == 5


def test_subtree_without_remapping_keeps_its_entries_private() -> None:
    body = '<Sequence><Script code="outer_in := 5"/><SubTree ID="Sub" outer_in="{outer_in}"/></Sequence>'
    board = _board(body, SUB)
    assert "inner" not in board
    assert board["3:inner"] == 7  # the SubTree node is uid 3


def test_subtree_autoremap_shares_every_key_not_starting_with_underscore() -> None:
    sub = '<BehaviorTree ID="Auto"><Script code="shared := 1; _private := 2"/></BehaviorTree>'
    board = _board('<SubTree ID="Auto" _autoremap="true"/>', sub)
    assert board["shared"] == 1 and "_private" not in board
    assert any(key.endswith(":_private") for key in board)


def test_subtree_literal_port_is_stored_in_the_subtrees_blackboard() -> None:
    sub = '<BehaviorTree ID="Lit"><ScriptCondition code="goal == \'kitchen\'"/></BehaviorTree>'
    assert trace('<SubTree ID="Lit" goal="kitchen"/>', "default: S", 1, "once", sub) == ["1 SUCCESS"]


def test_at_key_always_means_the_root_blackboard() -> None:
    sub = '<BehaviorTree ID="Root"><Script code="@flag := true"/></BehaviorTree>'
    assert _board('<SubTree ID="Root"/>', sub)["flag"] is True


def test_failure_if_precondition_wins_over_success_if() -> None:
    body = '<A name="a" _failureIf="true" _successIf="true"/>'
    assert trace(body, "default: S", 1) == ["1 FAILURE"]


def test_skip_if_skips_a_node_without_ticking_it() -> None:
    body = '<Sequence><A name="a" _skipIf="true"/><A name="b"/></Sequence>'
    assert trace(body, "default: S", 1) == ["1 SUCCESS b:S"]


def test_sequence_of_only_skipped_children_is_skipped() -> None:
    body = '<Sequence><Sequence><A name="a" _skipIf="true"/></Sequence><A name="b"/></Sequence>'
    assert trace(body, "default: S", 1) == ["1 SUCCESS b:S"]


def test_while_false_halts_a_running_node_and_skips_it() -> None:
    body = '<Sequence><A name="a" _while="go"/><A name="b"/></Sequence>'
    script = "@set 1 go = bool:true\n@set 2 go = bool:false\na: R\nb: S"
    assert trace(body, script, 2) == ["1 RUNNING a:R", "2 SUCCESS a:H b:S"]


def test_on_success_runs_after_the_node_succeeds_even_when_a_precondition_decided() -> None:
    body = '<Sequence><A name="a" _onSuccess="hits += 1"/><A name="b" _successIf="true" _onSuccess="hits += 10"/>' \
           '<ScriptCondition code="hits == 11"/></Sequence>'
    assert trace(body, "@set 1 hits = int:0\ndefault: S", 1) == ["1 SUCCESS a:S"]


def test_on_failure_and_post_run_after_failure_but_not_after_halt() -> None:
    body = ('<Sequence><ForceSuccess><A name="a" _onFailure="f := 1" _post="p := 1" _onHalted="h := 1"/>'
            '</ForceSuccess><ScriptCondition code="f == 1 &amp;&amp; p == 1"/></Sequence>')
    assert trace(body, "a: F", 1) == ["1 SUCCESS a:F"]


def test_on_halted_runs_when_a_running_node_is_halted() -> None:
    body = ('<ReactiveSequence><ScriptCondition code="go"/><A name="a" _onHalted="stopped := true"/>'
            '</ReactiveSequence>')
    t = tree(body)
    engine = Engine(t)
    leaves = ScriptedLeaves(parse_script_text("a: R"))
    state = engine.initial_state({"go": True})
    state, _ = engine.step(state, leaves)
    state, result = engine.step(state.with_entries({"go": False}), leaves)
    assert [str(e) for e in result.events] == ["a:H"] and state.entry("stopped") is True


def test_script_condition_reads_the_blackboard() -> None:
    body = '<Fallback><ScriptCondition code="battery &gt; 20"/><A name="charge"/></Fallback>'
    assert trace(body, "@set 1 battery = int:10", 1) == ["1 SUCCESS charge:S"]
    assert trace(body, "@set 1 battery = int:50", 1) == ["1 SUCCESS"]


def test_set_blackboard_copies_a_literal_or_an_entry() -> None:
    body = '<Sequence><SetBlackboard value="kitchen" output_key="goal"/><SetBlackboard value="{goal}" output_key="{copy}"/></Sequence>'
    board = _board(body)
    assert board["goal"] == "kitchen" and board["copy"] == "kitchen"


def test_a_leaf_that_answers_idle_stops_the_tick_with_its_xml_line() -> None:
    import pytest

    from carve.runtime.machine import TickError
    from carve.runtime.status import Status

    class IdleLeaves:
        def tick(self, context: object) -> Status:
            return Status.IDLE

        def halt(self, context: object) -> None:
            return None

    engine = Engine(tree("<Sequence>\n<GoTo/></Sequence>"))
    with pytest.raises(TickError, match=r"<string>:2: error: leaf GoTo returned IDLE"):
        engine.step(engine.initial_state(), IdleLeaves())


def test_assigning_text_to_an_integer_entry_is_an_error_at_the_node() -> None:
    import pytest

    from carve.runtime.machine import TickError

    with pytest.raises(TickError, match="Script"):
        trace('<Script code="n := 1; n = \'abc\'"/>', "default: S", 1)
