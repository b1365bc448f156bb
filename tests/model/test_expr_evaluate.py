"""Running scripts: BT.CPP's value semantics, through both the compiler and the walker."""

from __future__ import annotations

import math
from typing import Callable

import pytest

from carve.errors import SourceLocation
from carve.model.expr import (MappingEnvironment, ScriptError, Value, compile_condition, compile_expression,
                              compile_program, evaluate, parse_expression, parse_script)
from carve.model.expr.errors import Source

ENUMS = {"RED": 1, "BLUE": 3, "GREEN": 5}
Runner = Callable[[str, MappingEnvironment], Value]


def compiled(text: str, env: MappingEnvironment) -> Value:
    return compile_program(parse_script(text))(env)


def compiled_with_enums(text: str, env: MappingEnvironment) -> Value:
    return compile_program(parse_script(text), enums=ENUMS)(env)


def walked(text: str, env: MappingEnvironment) -> Value:
    return evaluate(parse_script(text), env)


@pytest.fixture(params=[compiled, compiled_with_enums, walked], ids=["compiled", "compiled-enums", "walked"])
def run(request: pytest.FixtureRequest) -> Runner:
    return request.param  # type: ignore[no-any-return]


def env(**values: Value) -> MappingEnvironment:
    return MappingEnvironment(dict(values), enums=ENUMS)


def result(run: Runner, text: str, **values: Value) -> Value:
    return run(text, env(**values))


def failure(run: Runner, text: str, **values: Value) -> ScriptError:
    with pytest.raises(ScriptError) as info:
        run(text, env(**values))
    return info.value


# --- numbers -------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "value"), [
    ("628", 628), ("0x100", 256), ("3.14", 3.14),
    ("1 + 2", 3.0), ("5 / 2", 2.5), ("5 - 2 + 1", 4.0), ("10 - 3 - 2", 5.0), ("12 / 3 / 2", 2.0),
    ("12 / 3 * 2", 8.0), ("2 + 3 * 4 - 1", 13.0), ("(2 + 3) * 4", 20.0), ("-628", -628.0), ("10 + -3", 7.0),
    ("-(3 + 2)", -5.0), ("6 | 3 & 5", 7.0), ("5 ^ 3", 6.0), ("~0", -1.0), ("~2.7", -3.0), ("1/0", math.inf),
    ("-1/0", -math.inf),
])
def test_arithmetic_yields_doubles_and_only_literals_stay_integers(run: Runner, text: str, value: Value) -> None:
    got = result(run, text)
    assert got == value and type(got) is type(value)


def test_zero_divided_by_zero_is_nan(run: Runner) -> None:
    got = result(run, "0 / 0")
    assert isinstance(got, float) and math.isnan(got)


def test_bitwise_operators_reject_fractional_numbers(run: Runner) -> None:
    assert failure(run, "y ^ 5.1", y=5).message == "operator '^' needs integers, found number 5 and number 5.1"
    assert result(run, "y & 4.0", y=5) == 4.0


# --- logic ---------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "value"), [
    ("!true", False), ("!false", True), ("!!true", True), ("!0", True), ("!2.5", False),
    ("false || true && true", True), ("false && true || true", True), ("true && (6 | 0)", True),
    ("(1 + 1) && true", True), ("1 && 0", False),
])
def test_logic_yields_booleans(run: Runner, text: str, value: bool) -> None:
    assert result(run, text) is value


def test_logic_on_an_integer_other_than_0_or_1_is_an_error_as_in_bt_cpp(run: Runner) -> None:
    assert failure(run, "count && true", count=2).message == \
        "operator '&&' needs booleans, found number 2 and number true"


def test_logic_evaluates_both_sides_without_short_circuit(run: Runner) -> None:
    board = env(done=False)
    run("done && (touched := true)", board)
    assert board.values["touched"] is True


@pytest.mark.parametrize(("true", "false"), [("true", "false"), ("True", "False"), ("TRUE", "FALSE"), ("1", "0")])
def test_not_accepts_boolean_spellings_of_text(run: Runner, true: str, false: str) -> None:
    assert result(run, f"!'{true}'") is False
    assert result(run, f"!'{false}'") is True


def test_not_rejects_other_text(run: Runner) -> None:
    assert failure(run, "!'yes'").message == "operator '!' cannot be applied to text 'yes'"


# --- comparisons ---------------------------------------------------------------------

@pytest.mark.parametrize(("text", "value"), [
    ("1 < 2 < 3", True), ("3 > 2 > 1", True), ("1 < 2 > 3", False), ("5 == 5 == 5", True), ("5 == 5 != 3", True),
    ("1 <= 2 <= 3", True), ("3 >= 2 >= 1", True), ("0.1 + 0.2 == 0.3", True), ("1 == 1.0000001", True),
    ("'hello' == 'hello'", True), ("'hello' < 'world'", True), ("'hello' > 'world'", False),
    ("'3' == 3", True), ("3 == '3.0'", True), ("'3abc' == 3", True), ("'true' == 1", True),
    ("'BLUE' == 3", True), ("RED == 1", True), ("'10' < '9'", True),
])
def test_comparisons_follow_bt_cpp(run: Runner, text: str, value: bool) -> None:
    assert result(run, text) is value


def test_chained_comparison_stops_evaluating_at_the_first_false_link(run: Runner) -> None:
    board = env()
    assert run("3 < 2 < (reached := 1)", board) is False
    assert "reached" not in board.values


def test_text_that_is_no_number_cannot_be_compared_with_a_number(run: Runner) -> None:
    error = failure(run, "x := 1; 'abc' == x")
    assert error.message == "cannot compare text 'abc' with number 1 using '=='"
    assert error.location == SourceLocation("<script>", 1, 9)


# --- text ----------------------------------------------------------------------------

def test_text_concatenates_with_dot_dot_printing_numbers_like_std_to_string(run: Runner) -> None:
    assert result(run, "A:='hello'; B:=' world'; A .. B") == "hello world"
    assert result(run, "'n=' .. 3 .. ' x=' .. 1.5") == "n=3 x=1.500000"
    assert result(run, "'a' .. (1 + 2)") == "a3.000000"
    assert result(run, "A:='65'; B:='66'; A..B") == "6566"


def test_plus_concatenates_two_texts_only(run: Runner) -> None:
    assert result(run, "'ab' + 'cd'") == "abcd"
    assert failure(run, "'a' + 1").message == "operator '+' is not permitted between text 'a' and number 1"


def test_dot_dot_of_two_numbers_is_an_error(run: Runner) -> None:
    assert failure(run, "1 .. 2").message == "operator '..' needs text on one side, found number 1 and number 2"


@pytest.mark.parametrize("text", ["'a' - 1", "'a' * 'b'", "-'a'", "~'a'", "'a' && true", "'a' | 1"])
def test_arithmetic_on_text_is_an_error(run: Runner, text: str) -> None:
    failure(run, text)


# --- ternary -------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "value"), [
    ("true ? 1 : 2", 1), ("false ? 1 : 2", 2), ("true ? 2 + 3 : 10", 5.0), ("3 > 2 ? 'yes' : 'no'", "yes"),
    ("0.0 ? 1 : 2", 2), ("'0' ? 1 : 2", 2), ("'2' ? 1 : 2", 1),
])
def test_ternary_tests_its_condition_as_a_double(run: Runner, text: str, value: Value) -> None:
    assert result(run, text) == value


def test_ternary_rejects_text_that_is_no_number(run: Runner) -> None:
    error = failure(run, "x := 'abc' ? 1 : 2")
    assert error.message == "the condition of '?:' is the text 'abc', which is not a number"
    assert error.location == SourceLocation("<script>", 1, 6)


def test_ternary_evaluates_only_the_chosen_branch(run: Runner) -> None:
    assert result(run, "true ? 1 : missing") == 1


# --- names, enums, entries -----------------------------------------------------------

def test_enum_names_evaluate_to_their_value_as_a_double(run: Runner) -> None:
    board = env()
    assert run("A:=RED; B:=RED; C:=BLUE; A==B && A!=C", board) is True
    assert board.values == {"A": 1.0, "B": 1.0, "C": 3.0}


def test_enum_names_take_precedence_over_blackboard_entries(run: Runner) -> None:
    assert result(run, "RED", RED=7) == 1.0


def test_root_blackboard_keys_are_ordinary_keys_of_the_environment(run: Runner) -> None:
    assert result(run, "@battery < 20", **{"@battery": 10}) is True


def test_a_missing_entry_is_an_error_naming_the_key_at_its_location(run: Runner) -> None:
    error = failure(run, "a := 1; a + hits")
    assert error.message == "the blackboard entry 'hits' is not set"
    assert error.location == SourceLocation("<script>", 1, 13)
    assert str(error).endswith("    a := 1; a + hits\n                ^")


# --- assignment ----------------------------------------------------------------------

def test_colon_equals_creates_missing_entry_but_equals_rejects_it(run: Runner) -> None:
    board = env()
    assert run("x := 3", board) == 3 and board.values == {"x": 3}
    assert run("x = 4", board) == 4 and board.values == {"x": 4}
    error = failure(run, "new_var = 69")
    assert error.message == "the blackboard entry 'new_var' does not exist; use ':=' to create it"


def test_compound_assignment_requires_an_existing_entry(run: Runner) -> None:
    assert failure(run, "n += 1").message == "the blackboard entry 'n' does not exist, so '+=' cannot update it"


def test_compound_assignment_keeps_the_entry_type(run: Runner) -> None:
    board = env()
    assert run("x:= 3; y:=5; x+y", board) == 8.0
    for text, value in [("x+=1", 4), ("x -= 1", 3), ("x*=2", 6), ("x/=2", 3)]:
        got = run(text, board)
        assert got == value and type(got) is int
    assert board.values == {"x": 3, "y": 5}


def test_compound_assignment_to_an_integer_entry_rejects_a_fraction(run: Runner) -> None:
    error = failure(run, "x := 3; x /= 2")
    assert error.message == "cannot store 1.5 in 'x': the number 1.5 is not a 64-bit integer"


def test_plus_equals_appends_text_to_a_text_entry(run: Runner) -> None:
    board = env(name="bot")
    assert run("name += '_1'", board) == "bot_1"
    assert failure(run, "name -= 'x'", name="bot").message == "operator '-=' cannot be used with text"
    assert failure(run, "n += 'x'", n=1).message == \
        "'+=' with text cannot be stored in an entry holding the number 1"


def test_an_entry_keeps_its_type_once_created(run: Runner) -> None:
    board = env(x=3, A="hello")
    for text in ["x = A", "x = 'msg'", "A = 1.0"]:
        with pytest.raises(ScriptError):
            run(text, board)
    assert run("x = '7'", board) == 7.0
    assert run("flag := true; flag = 1.0", board) is True


def test_assignment_value_is_what_the_entry_holds(run: Runner) -> None:
    assert result(run, "x = 2.0", x=1) == 2
    assert result(run, "v2:= false; v2 = !v2") is True


def test_a_script_returns_its_last_statement(run: Runner) -> None:
    assert result(run, "a:=10; b:=20; a+b") == 30.0


# --- conditions and expressions ------------------------------------------------------

def test_condition_scripts_cast_their_result_to_bool_like_bt_cpp() -> None:
    assert compile_condition(parse_script("x < 3"))(env(x=1)) is True
    assert compile_condition(parse_script("1.5"))(env()) is True
    assert compile_condition(parse_script("x"))(env(x=0)) is False
    with pytest.raises(ScriptError, match="the integer 2 is not a boolean"):
        compile_condition(parse_script("x"))(env(x=2))
    with pytest.raises(ScriptError, match="the text 'yes' is not a boolean"):
        compile_condition(parse_script("'yes'"))(env())


def test_compiled_expressions_locate_errors_in_their_source() -> None:
    source = Source("speed > limit", SourceLocation("skills.yaml", 4, 12))
    code = compile_expression(parse_expression(source.text, source.location), source=source)
    with pytest.raises(ScriptError) as info:
        code(env(speed=1))
    assert info.value.location == SourceLocation("skills.yaml", 4, 20)


def test_errors_without_a_source_have_no_location() -> None:
    with pytest.raises(ScriptError) as info:
        evaluate(parse_expression("missing"), env())
    assert info.value.location is None and str(info.value) == "error: the blackboard entry 'missing' is not set"
