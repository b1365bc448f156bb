"""Static typing of expressions and scripts, and carve's function calls."""

from __future__ import annotations

from typing import Sequence

import pytest

from carve.errors import SourceLocation
from carve.model.expr import (BUILTIN_FUNCTIONS, Call, FunctionSpec, MappingEnvironment, Name, ScriptError, TypeMismatch,
                              Value, ValueType, common_type, compile_expression, evaluate, infer_type,
                              parse_expression, parse_script)
from carve.model.expr.environment import Environment
from carve.model.expr.errors import Source

BOOL, INT, DOUBLE, STRING, ANY = ValueType.BOOL, ValueType.INT, ValueType.DOUBLE, ValueType.STRING, ValueType.ANY
KEYS = {"hits": INT, "speed": DOUBLE, "name": STRING, "ok": BOOL, "blob": ANY}


def type_of(text: str, functions: object = BUILTIN_FUNCTIONS) -> ValueType:
    source = Source(text, SourceLocation("skills.yaml", 2, 9))
    return infer_type(parse_expression(text, source.location, functions=functions),  # type: ignore[arg-type]
                      KEYS, functions, enums={"RED"}, source=source)  # type: ignore[arg-type]


def type_error(text: str) -> ScriptError:
    with pytest.raises(ScriptError) as info:
        type_of(text)
    return info.value


@pytest.mark.parametrize(("text", "expected"), [
    ("1", INT), ("1.5", DOUBLE), ("true", BOOL), ("'a'", STRING), ("hits", INT), ("RED", DOUBLE),
    ("hits + 1", DOUBLE), ("hits / 2", DOUBLE), ("hits & 3", DOUBLE), ("-hits", DOUBLE), ("~hits", DOUBLE),
    ("!hits", BOOL), ("hits < 3 && ok", BOOL), ("name == 'x'", BOOL), ("name < hits", BOOL),
    ("'a' + name", STRING), ("name .. hits", STRING), ("blob + 1", DOUBLE), ("blob + name", STRING),
    ("blob + blob", ANY), ("ok ? hits : 2", INT), ("ok ? hits : speed", DOUBLE), ("ok ? hits : name", ANY),
    ("max(hits, speed, 3)", DOUBLE), ("abs(hits)", DOUBLE), ("!'true'", BOOL), ("hits == 'RED'", BOOL),
])
def test_types_follow_bt_cpp_evaluation(text: str, expected: ValueType) -> None:
    assert type_of(text) is expected


@pytest.mark.parametrize(("text", "message"), [
    ("'a' - 1", "operator '-' is not permitted on text"),
    ("name * 2", "operator '*' is not permitted on text"),
    ("name + 1", "operator '+' is not permitted between text and a number (use '..')"),
    ("hits .. 1", "operator '..' needs text on one side, found two numbers"),
    ("-name", "operator '-' cannot be applied to text"),
    ("name && ok", "operator '&&' needs booleans, not text"),
    ("!'yes'", "operator '!' cannot be applied to text 'yes'"),
    ("hits == 'many'", "cannot compare text 'many' with a number using '=='"),
    ("'x' ? 1 : 2", "the condition of '?:' is the text 'x', which is not a number"),
    ("min(name, 1)", "function 'min' expects numbers, found text"),
    ("hit < 3", "unknown blackboard entry 'hit'"),
])
def test_type_errors_are_those_bt_cpp_raises_at_run_time(text: str, message: str) -> None:
    assert type_error(text).message == message


def test_type_errors_are_located_and_suggest_known_entries() -> None:
    error = type_error("hit < 3")
    assert error.location == SourceLocation("skills.yaml", 2, 9)
    assert "did you mean 'hits'?" in str(error)


def test_a_script_is_typed_statement_by_statement() -> None:
    program = parse_script("count := 0; count += 1; label := 'n=' .. count; label")
    assert infer_type(program, {}) is STRING


@pytest.mark.parametrize(("text", "message"), [
    ("total = 1", "the blackboard entry 'total' does not exist; use ':=' to create it"),
    ("name = 3", "cannot store a number in 'name', which holds text"),
    ("name -= 'x'", "operator '-=' cannot be used with text"),
    ("hits += 'x'", "operator '+=' cannot combine 'hits' (int) with string"),
])
def test_script_type_errors(text: str, message: str) -> None:
    with pytest.raises(ScriptError) as info:
        infer_type(parse_script(text), KEYS)
    assert info.value.message == message


def test_assignment_has_the_type_of_the_entry() -> None:
    assert infer_type(parse_script("hits = 2.0"), KEYS) is INT
    assert infer_type(parse_script("fresh := 2.0"), KEYS) is DOUBLE


# --- functions -----------------------------------------------------------------------

def test_builtin_functions_compute_doubles() -> None:
    board = MappingEnvironment({"hits": 7})
    assert evaluate(parse_expression("min(hits, 3, 5)"), board) == 3.0
    assert evaluate(parse_expression("max(hits, 3)"), board) == 7.0
    assert evaluate(parse_expression("abs(-hits)"), board) == 7.0


def test_unknown_function_lists_the_valid_names_with_the_closest_one() -> None:
    with pytest.raises(ScriptError) as info:
        parse_expression("mn(a, b)")
    assert info.value.message == "unknown function 'mn'"
    assert info.value.choices == ("abs", "max", "min")
    assert "did you mean 'min'?" in str(info.value)


def test_wrong_argument_count_is_a_parse_error() -> None:
    with pytest.raises(ScriptError, match="function 'abs' takes 1 argument, found 2"):
        parse_expression("abs(1, 2)")
    with pytest.raises(ScriptError, match="function 'min' takes at least 2 arguments, found 1"):
        parse_expression("min(1)")


def test_scripts_allow_calls_only_when_asked() -> None:
    assert parse_script("x := max(a, 1)", allow_calls=True).writes == {"x"}


def _status(env: Environment, args: Sequence[Value]) -> Value:
    return "SUCCESS" if args == ["Charge"] else "IDLE"


def _text_result(arg_types: Sequence[ValueType]) -> ValueType:
    return STRING


def test_registered_functions_may_take_node_names_instead_of_entries() -> None:
    functions = BUILTIN_FUNCTIONS.with_functions(FunctionSpec("status", 1, 1, _text_result, _status, symbolic=True))
    expr = parse_expression("status(Charge) == 'SUCCESS'", functions=functions)
    assert expr.operands[0] == Call("status", (Name("Charge"),), symbolic=True)  # type: ignore[union-attr]
    assert infer_type(expr, {}, functions) is BOOL
    assert compile_expression(expr, functions=functions)(MappingEnvironment()) is True
    with pytest.raises(ScriptError, match="the arguments of 'status' must be names"):
        parse_expression("status(1)", functions=functions)


def test_a_function_without_implementation_is_typed_but_cannot_run() -> None:
    functions = BUILTIN_FUNCTIONS.with_functions(FunctionSpec("any_of", 1, None, common_type))
    expr = parse_expression("any_of(1, 2.5)", functions=functions)
    assert infer_type(expr, {}, functions) is DOUBLE
    assert infer_type(parse_expression("any_of(1, 'a')", functions=functions), {}, functions) is ANY
    with pytest.raises(ScriptError, match="function 'any_of' has no value at run time"):
        compile_expression(expr, functions=functions)(MappingEnvironment())


def test_result_rules_report_mismatches() -> None:
    def needs_int(arg_types: Sequence[ValueType]) -> ValueType:
        if arg_types[0] is not INT:
            raise TypeMismatch("expects an integer")
        return INT
    functions = BUILTIN_FUNCTIONS.with_functions(FunctionSpec("ticked", 1, 1, needs_int))
    with pytest.raises(ScriptError, match="function 'ticked' expects an integer"):
        infer_type(parse_expression("ticked(1.5)", functions=functions), {}, functions)
