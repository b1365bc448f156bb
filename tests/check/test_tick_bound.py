"""The tick cap: every engine saturates ``tick`` where no formula can change its truth any more.

Regression tests for a false PROVED: the cap used to be the largest literal + 1, exact
only for ``tick OP literal``, so ``never: tick > 3 + 5`` was PROVED (it is violated at
tick 9). Each formula runs on every engine; a hypothesis test checks the analysis itself
(:mod:`carve.check.tick_bound`) against carve's own evaluator on random formulas.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carve.check.portfolio import check
from carve.check.replay import replay
from carve.check.system import System
from carve.check.tick_bound import UnboundedTick, model_tick_cap, settles_from, tick_cap_for
from carve.check.verdict import CheckResult, Verdict
from carve.cli import main
from carve.model.contracts import BoundModel
from carve.model.expr import MappingEnvironment, Value, evaluate, parse_expression
from carve.model.expr.values import to_bool
from carve.model.ir import Tree
from carve.model.observables import PROPERTY_FUNCTIONS, STATUS_VALUES
from carve.model.properties import PropertyKind
from carve.model.world import Domain, Kind
from tests.check import bind, boolean, contract, formula, integer, prop
from tests.runtime.trees import tree

K = PropertyKind
ENGINES = ("explicit", "bmc", "kind", "pdr", "auto")
#: The symbolic engines do not encode '/' (BT.CPP divides in doubles): UNKNOWN is their honest verdict.
DIVIDES = ("bmc", "kind", "pdr")
TIMEOUT_S = 60.0


def working(max_ticks: int | None = None) -> tuple[Tree, BoundModel]:
    """One leaf, ticked forever: it runs (at most ``max_ticks`` ticks), then succeeds, sets
    ``x`` and picks a new ``level``; the root ticks it again."""
    t = tree('<Work name="work"/>')
    work = contract("Work", max_ticks=max_ticks,
                    outcomes=[("SUCCESS", None, [("level", "any_of(0, 1, 2, 3)"), ("x", "true")])])
    return t, bind(t, {"Work": work}, [integer("level", 0, 3), boolean("x")])


def idle() -> tuple[Tree, BoundModel]:
    """A tree that only succeeds: the smallest model whose ``tick`` goes on forever (k-induction
    needs 101 steps for ``tick > 10 * 10`` and is slow on anything bigger)."""
    t = tree("<AlwaysSuccess/>")
    return t, bind(t, {})


def run(model: tuple[Tree, BoundModel], kind: PropertyKind, text: str, engine: str) -> CheckResult:
    t, bound = model
    return check(t, bound, prop(kind, formula_text=text), engine, TIMEOUT_S,
                 max_depth=40 if engine == "bmc" else None)


@pytest.mark.parametrize("engine", ENGINES)
def test_never_tick_above_three_plus_five_is_violated_at_tick_9(engine: str) -> None:
    result = run(working(), K.NEVER, "tick > 3 + 5", engine)
    assert result.verdict is Verdict.VIOLATED and result.reason.startswith("violated at tick 9"), result.reason
    assert result.trace is not None and result.trace.steps[-1].tick == 9


@pytest.mark.parametrize("engine", ENGINES)
def test_never_tick_above_ten_times_ten_is_violated_at_tick_101(engine: str) -> None:
    # bmc's max depth here is the portfolio's default (10 000 ticks), far past 101
    t, bound = idle()
    result = check(t, bound, prop(K.NEVER, formula_text="tick > 10 * 10"), engine, TIMEOUT_S)
    assert result.verdict is Verdict.VIOLATED and result.reason.startswith("violated at tick 101"), result.reason


@pytest.mark.parametrize("engine", ENGINES)
def test_never_half_the_tick_above_four_is_violated_at_tick_9(engine: str) -> None:
    result = run(working(), K.NEVER, "tick / 2 > 4", engine)
    if engine in DIVIDES:
        assert result.verdict is Verdict.UNKNOWN and "division '/'" in result.reason
        return
    assert result.verdict is Verdict.VIOLATED and result.reason.startswith("violated at tick 9"), result.reason


@pytest.mark.parametrize("engine", ENGINES)
def test_tick_equal_to_two_times_five_is_reached_at_tick_10(engine: str) -> None:
    result = run(working(), K.REACHABLE, "tick == 2 * 5", engine)
    assert result.verdict is Verdict.PROVED and result.reason.startswith("reachable at tick 10"), result.reason
    assert result.trace is not None and result.trace.steps[-1].tick == 10


@pytest.mark.parametrize("engine", ENGINES)
def test_an_invariant_that_only_binds_from_tick_12_is_violated_there_when_the_leaf_may_run_forever(
        engine: str) -> None:
    result = run(working(), K.INVARIANT, "tick < 12 || x", engine)
    assert result.verdict is Verdict.VIOLATED and result.reason.startswith("violated at tick 12"), result.reason


@pytest.mark.parametrize("engine", ENGINES)
def test_an_invariant_that_only_binds_from_tick_12_holds_when_the_leaf_succeeds_within_4_ticks(engine: str) -> None:
    result = run(working(max_ticks=3), K.INVARIANT, "tick < 12 || x", engine)
    wanted = Verdict.HOLDS_UP_TO if engine == "bmc" else Verdict.PROVED
    assert result.verdict is wanted, result.reason


@pytest.mark.parametrize("engine", ENGINES)
def test_a_bound_over_an_int_variable_is_violated_at_the_first_tick_past_it(engine: str) -> None:
    # level is 3 after the leaf's first success; 3 * 2 + 7 < tick first holds at tick 14
    result = run(working(), K.NEVER, "tick > level * 2 + 7 && level == 3", engine)
    assert result.verdict is Verdict.VIOLATED and result.reason.startswith("violated at tick 14"), result.reason


@pytest.mark.parametrize("engine", ENGINES)
def test_a_formula_over_tick_that_never_settles_is_unknown_with_the_reason(engine: str) -> None:
    # carve's expressions have no '%'; '&' is as periodic in tick
    result = run(working(), K.NEVER, "tick & 1 == 1", engine)
    assert result.verdict is Verdict.UNKNOWN
    assert result.reason == ("cannot bound 'tick & 1 == 1': the truth of a formula over tick must stop changing "
                             "after some tick; '&' is not monotone in tick")


@pytest.mark.parametrize("engine", ENGINES)
def test_a_trigger_over_tick_that_never_settles_makes_a_response_unknown(engine: str) -> None:
    t, bound = working()
    response = prop(K.RESPONSE, trigger="tick * tick > 5", response="x", within=3)
    result = check(t, bound, response, engine, TIMEOUT_S)
    assert result.verdict is Verdict.UNKNOWN and "'tick * tick' multiplies two numbers that change with tick" in \
        result.reason


def test_the_cap_is_the_tick_before_the_formula_settles() -> None:
    def cap(text: str) -> int:
        return tick_cap_for([prop(K.NEVER, formula_text=text)], [integer("level", 0, 5), boolean("x")])

    assert cap("tick > 8") == 8  # tick exact up to 8; 9 stands for 9 and more
    assert cap("tick > 3 + 5") == 8 and cap("tick / 2 > 4") == 8 and cap("tick == 2 * 5") == 10
    assert cap("tick > 10 * 10") == 100 and cap("tick < 1000 || x") == 1000
    assert cap("tick > level * 2") == 10  # level up to 5
    assert cap("tick > 3 && root == FAILURE") == 3
    assert cap("x && level > 2") == 0  # no tick: nothing to keep
    assert cap("min(tick, 7) == 7") <= 8 and cap("abs(tick - 5) > 2") <= 8


def test_the_cap_covers_every_formula_of_the_property() -> None:
    p = prop(K.RESPONSE, trigger="tick > 20", response="tick == 30", fairness=[("infinitely_often", "tick > 40")])
    assert tick_cap_for([p]) == 40


@pytest.mark.parametrize("text, why", [
    ("tick & 3 == 0", "'&' is not monotone in tick"),
    ("tick * tick > 5", "'tick * tick' multiplies two numbers that change with tick"),
    ("10 / tick < 1", "'10 / tick' divides by a number that changes with tick"),
    ("tick / level > 1", "the divisor 'level' may be 0"),
    ("tick > other", "is not bounded over the variables' domains"),
    ("tick * level / 2 > 5", "which may be 0 or of either sign"),
    ("tick * 0.1 - tick / 10 > 0", "only up to rounding"),
    ("tick && x", "'tick' is a number that changes with tick, used as a truth value"),
    ("tick > 2e9", "past the 1000000000 ticks carve counts"),
])
def test_what_cannot_be_bounded_is_refused_with_the_reason(text: str, why: str) -> None:
    with pytest.raises(UnboundedTick) as refused:
        tick_cap_for([prop(K.NEVER, formula_text=text)], [integer("level", -2, 2), boolean("x")])
    assert why in str(refused.value) and str(refused.value).startswith("cannot bound '")


def test_tick_times_an_int_of_either_sign_settles_since_its_rate_is_0_or_at_least_1() -> None:
    # level in -2..2: tick * level > 5 is false for level <= 0, and settles at tick 6 for level >= 1
    assert settles_from(formula("tick * level > 5"), {"level": Domain(Kind.INT, min=-2, max=2)}) == 6


def test_a_trace_over_an_unbounded_formula_is_not_confirmed_by_replay() -> None:
    t, bound = working()
    system = System(t, bound)
    fine = check(t, bound, prop(K.NEVER, formula_text="tick > 3 + 5"), "explicit", TIMEOUT_S)
    assert fine.trace is not None and replay(fine.trace, system, fine.property).confirmed
    result = replay(fine.trace, system, prop(K.NEVER, formula_text="tick & 1 == 1"))
    assert not result.confirmed and "cannot bound 'tick & 1 == 1'" in result.message
    assert model_tick_cap(t, bound, [fine.property]) == 8


# --- carve verify and carve replay ---------------------------------------------------------------

TREE = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Work name="work"/>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Work"/>
  </TreeNodesModel>
</root>
"""
CONTRACTS = """world:
  x: {type: bool, initial: false}
contracts:
  Work:
    kind: action
    running: {min_ticks: 0}
    outcomes:
      - status: SUCCESS
        effects: {x: true}
"""


def files(tmp_path: Path, *properties: str) -> list[str]:
    (tmp_path / "work.xml").write_text(TREE)
    (tmp_path / "work.contracts.yaml").write_text(CONTRACTS)
    (tmp_path / "work.yaml").write_text("contracts: [work.contracts.yaml]\nproperties:\n" + "".join(properties))
    return [str(tmp_path / "work.xml"), str(tmp_path / "work.yaml")]


@pytest.mark.parametrize("engine", ENGINES)
def test_verify_reports_the_violation_past_the_old_cap_and_replay_confirms_it(
        engine: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    paths = files(tmp_path, "  - name: late\n    never: tick > 3 + 5\n")
    trace = tmp_path / "cex.jsonl"
    assert main(["verify", *paths, "--engine", engine, "--property", "late", "--trace-out", str(trace)]) == 1
    assert "late at tick 9" in capsys.readouterr().out
    assert main(["replay", str(trace)]) == 0
    assert "'late' is violated at tick 9" in capsys.readouterr().out


@pytest.mark.parametrize("engine", ENGINES)
def test_verify_says_unknown_with_the_reason_and_exits_3_for_a_formula_it_cannot_bound(
        engine: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    paths = files(tmp_path, "  - name: odd\n    never: tick & 1 == 1 && x\n")
    assert main(["verify", *paths, "--engine", engine, "--property", "odd"]) == 3
    out, err = capsys.readouterr()
    assert "UNKNOWN" in out and "cannot bound 'tick & 1 == 1'" in out and "'&' is not monotone in tick" in out
    assert "Traceback" not in out + err


# --- the analysis on random formulas --------------------------------------------------------------

VARIABLES = (integer("a", -3, 3), integer("b", 0, 4), boolean("flag"))
LITERALS = st.sampled_from(["0", "1", "2", "3", "5", "7", "10", "100", "-4", "0.5", "2.5"])
COMPARISONS = st.sampled_from(["==", "!=", "<", ">", "<=", ">="])


def numbers(depth: int) -> st.SearchStrategy[str]:
    leaf = st.one_of(st.just("tick"), LITERALS, st.sampled_from(["tick", "a", "b", "flag"]))
    if depth == 0:
        return leaf
    sub = numbers(depth - 1)
    return st.one_of(
        leaf,
        st.tuples(sub, st.sampled_from(["+", "-", "*", "/", "&"]), sub).map(lambda p: f"({p[0]} {p[1]} {p[2]})"),
        sub.map(lambda x: f"(-{x})"),
        st.tuples(st.sampled_from(["min", "max"]), sub, sub).map(lambda p: f"{p[0]}({p[1]}, {p[2]})"),
        sub.map(lambda x: f"abs({x})"),
        st.tuples(truths(depth - 1), sub, sub).map(lambda p: f"({p[0]} ? {p[1]} : {p[2]})"),
        truths(depth - 1).map(lambda x: f"({x})"),
    )


def truths(depth: int) -> st.SearchStrategy[str]:
    below = numbers(max(depth - 1, 0))
    compared = st.tuples(below, COMPARISONS, below).map(lambda p: f"({p[0]} {p[1]} {p[2]})")
    if depth == 0:
        return st.one_of(compared, st.just("flag"))
    sub = truths(depth - 1)
    return st.one_of(
        compared,
        st.tuples(below, COMPARISONS, below, COMPARISONS, below).map(lambda p: "({} {} {} {} {})".format(*p)),
        st.tuples(sub, st.sampled_from(["&&", "||"]), sub).map(lambda p: f"({p[0]} {p[1]} {p[2]})"),
        sub.map(lambda x: f"!{x}"),
        below.map(lambda x: f"!{x}"),
    )


def truth_at(text: str, tick: int, values: Mapping[str, Value]) -> tuple[str, object]:
    """The formula's truth as System.holds reads it, or the kind of error evaluating it raises."""
    expr = parse_expression(text, functions=PROPERTY_FUNCTIONS)
    try:
        env: dict[str, Value] = {"tick": tick, **values}
        value = evaluate(expr, MappingEnvironment(env, STATUS_VALUES),
                         functions=PROPERTY_FUNCTIONS)
        return ("truth", value if isinstance(value, bool) else to_bool(value))
    except Exception as error:  # an error (e.g. to_bool of 2) must not come or go with tick either
        return ("error", type(error).__name__)


VALUATIONS = st.fixed_dictionaries({"a": st.integers(-3, 3), "b": st.integers(0, 4), "flag": st.booleans()})


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(truths(3), st.data())
def test_past_the_cap_a_formula_has_the_truth_it_has_at_the_cap_plus_one(text: str, data: st.DataObject) -> None:
    try:
        cap = tick_cap_for([prop(K.NEVER, formula_text=text)], VARIABLES)
    except UnboundedTick:
        return  # refusing is always sound
    for values in data.draw(st.lists(VALUATIONS, min_size=1, max_size=6)):
        at_cap = truth_at(text, cap + 1, values)
        later = data.draw(st.lists(st.one_of(st.integers(cap + 2, cap + 40), st.integers(cap + 2, 10 ** 7)),
                                   min_size=1, max_size=4))
        for tick in later:
            assert truth_at(text, tick, values) == at_cap, f"{text}: cap {cap}, {values}, tick {tick}"
