"""The runtime contract monitors against the explicit engine, on random closed systems.

Each case is a random tree of control nodes, decorators, Scripts and SetBlackboards that
write blackboard entries in the middle of a tick, and leaves whose contracts read those
entries (``requires``, outcome guards, conditions' ``returns``), with a random leaf
script. The scripted run goes through the runtime monitors (``carve run --skills
scripted``), and its recorded choices are replayed on the explicit engine ``carve
verify`` explores. Tick by tick, until the first tick the model does not allow, both
must agree on which leaves started while their ``requires`` was false (what
``contract_preconditions`` is about), and the model must allow a tick exactly when no
contract monitor found anything else wrong with it.

``CARVE_EXAMPLES`` sets the number of cases (default 120, a few seconds).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hypothesis import event, given, note, settings
from hypothesis import strategies as st

from carve.check.system import System
from carve.runtime.status import FAILURE, SUCCESS

from tests.runtime.board_runs import PRECONDITION, Closed, closed_system, monitored_run, replay

ENTRIES = ("b0", "b1")
ACTIONS = ("Act0", "Act1", "Act2")
CONDITIONS = ("Check0", "Check1")
CONTROLS = ("Sequence", "Fallback", "ReactiveSequence", "ReactiveFallback", "SequenceWithMemory")
DECORATORS = ("Inverter", "ForceSuccess", "ForceFailure")

TICKS = 8
SETTINGS = settings(max_examples=int(os.environ.get("CARVE_EXAMPLES", "120")), deadline=None)


def condition(draw: st.DrawFn) -> str:
    a, b = draw(st.sampled_from(ENTRIES)), draw(st.sampled_from(ENTRIES))
    return draw(st.sampled_from([a, f"!{a}", f"{a} && {b}", f"{a} || !{b}"]))


@st.composite
def contracts(draw: st.DrawFn) -> str:
    lines = ["blackboard:"]
    lines += [f"  {name}: {{type: bool, initial: {str(draw(st.booleans())).lower()}}}" for name in ENTRIES]
    lines.append("contracts:")
    for name in ACTIONS:
        lines += [f"  {name}:", "    kind: action"]
        if draw(st.booleans()):
            lines.append(f'    requires: "{condition(draw)}"')
        most = draw(st.sampled_from([None, 1, 2]))
        lines.append("    running: false" if most is None else f"    running: {{max_ticks: {most}}}")
        lines.append("    outcomes:")
        for status in ("SUCCESS", "FAILURE"):
            when = f', when: "{condition(draw)}"' if draw(st.booleans()) else ""
            lines.append(f"      - {{status: {status}{when}}}")
    for name in CONDITIONS:
        lines += [f"  {name}:", "    kind: condition", f'    returns: "{condition(draw)}"']
        if draw(st.booleans()):
            lines.append(f'    requires: "{condition(draw)}"')
    return "\n".join(lines) + "\n"


@st.composite
def trees(draw: st.DrawFn) -> tuple[str, list[str]]:
    """A tree body and its leaves' names (L1, L2, ...)."""
    names: list[str] = []

    def writer() -> str:
        entry = draw(st.sampled_from(ENTRIES))
        if draw(st.booleans()):
            value = draw(st.sampled_from(["true", "false", f"!{draw(st.sampled_from(ENTRIES))}", condition(draw)]))
            return f'<Script code="{entry} := {value.replace("&", "&amp;")}"/>'
        return f'<SetBlackboard output_key="{entry}" value="{draw(st.sampled_from(["true", "false"]))}"/>'

    def leaf() -> str:
        names.append(f"L{len(names) + 1}")
        leaf = f'<{draw(st.sampled_from(ACTIONS + CONDITIONS))} name="{names[-1]}"/>'
        # the case at stake: an entry written in the tick, right before the leaf reads it, and after
        before = writer() if draw(st.booleans()) else ""
        after = writer() if draw(st.booleans()) else ""
        return f"<Sequence>{before}{leaf}{after}</Sequence>" if before or after else leaf

    def node(depth: int) -> str:
        kind = draw(st.integers(0, 5)) if depth < 3 else 0
        if kind <= 1:
            return leaf()
        if kind == 2:
            return writer()
        if kind == 3:
            decorator = draw(st.sampled_from(DECORATORS + ("Repeat", "RetryUntilSuccessful")))
            count = ' num_cycles="2"' if decorator == "Repeat" else ' num_attempts="2"' \
                if decorator == "RetryUntilSuccessful" else ""
            return f"<{decorator}{count}>{node(depth + 1)}</{decorator}>"
        control = draw(st.sampled_from(CONTROLS))
        return f"<{control}>{''.join(node(depth + 1) for _ in range(draw(st.integers(1, 4))))}</{control}>"

    body = "".join(node(1) for _ in range(draw(st.integers(1, 4))))
    # a few rounds, a tick apart at least: entries written in one tick are read in the next too
    return f'<Repeat num_cycles="3"><Sequence><ForceSuccess><Sequence>{body}</Sequence></ForceSuccess>' \
           f'<Sleep msec="100"/></Sequence></Repeat>', names


MODELS = "".join(f'<Action ID="{a}"/>' for a in ACTIONS) + "".join(f'<Condition ID="{c}"/>' for c in CONDITIONS)


def model_script(closed: Closed, names: list[str], data: st.DataObject, ticks: int) -> str:
    """A leaf script of answers the model allows: a random path of the explicit engine, its leaf
    answers in order per leaf; sometimes one answer changed at random (which the model may refuse)."""
    model = System(closed.tree, closed.bound)
    (state,) = model.initial_states()
    answers: dict[str, list[str]] = {name: [] for name in names}
    for _ in range(ticks):
        if state.observation.root in (SUCCESS, FAILURE):
            break
        steps = model.successors(state)
        choices, state = steps[data.draw(st.integers(0, len(steps) - 1))]
        for record in choices.leaves:
            if record.outcome != "H":
                answers[closed.tree.node(record.uid).name].append(record.outcome)
    if names and data.draw(st.integers(0, 2)) == 0:
        name = data.draw(st.sampled_from(names))
        answers[name].insert(data.draw(st.integers(0, len(answers[name]))), data.draw(st.sampled_from("SFR")))
    return "\n".join(f"{name}: {', '.join(results)}" for name, results in answers.items() if results) \
        or "default: S"


@SETTINGS
@given(contracts(), trees(), st.data())
def test_the_runtime_monitors_and_the_explicit_engine_agree_on_every_tick_of_a_scripted_run(
        yaml: str, tree: tuple[str, list[str]], data: st.DataObject) -> None:
    body, names = tree
    with tempfile.TemporaryDirectory() as directory:
        closed = closed_system(Path(directory), body, yaml, MODELS)
    script = model_script(closed, names, data, TICKS)
    note(f"tree: {body}\ncontracts:\n{yaml}script:\n{script}")
    run = monitored_run(closed, script, max_ticks=TICKS)
    note(run.text())
    ticks = replay(closed, run)
    event(f"ticks allowed: {sum(t.allowed for t in ticks)}")
    event(f"precondition violations: {sum(len(t.started_while_false) for t in ticks)}")
    for tick in ticks:
        found = run.at(tick.tick)
        started_while_false = tuple(v.node for v in found if PRECONDITION in v.detail)
        others = [f"{v.monitor}: {v.detail}" for v in found if PRECONDITION not in v.detail]
        if tick.allowed:
            assert (started_while_false, others) == (tick.started_while_false, []), f"tick {tick.tick}"
        else:
            assert others, f"tick {tick.tick}: the model does not allow it ({tick.problem}), the monitors found " \
                           "nothing wrong"
