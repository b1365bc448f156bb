"""Parsing BT.CPP scripts: precedence, associativity, statements and located errors."""

from __future__ import annotations

import pytest

from carve.errors import SourceLocation
from carve.model.expr import (Assign, Binary, BoolLiteral, Call, Compare, FloatLiteral, IntLiteral, Logical, Name,
                              ScriptError, StringLiteral, Ternary, Unary, parse_expression, parse_script, to_source)

a, b, c, d = Name("a"), Name("b"), Name("c"), Name("d")


def expr(text: str) -> object:
    return parse_script(text).statements[0]


def script_error(text: str, location: SourceLocation = SourceLocation("tree.xml", 7, 21)) -> ScriptError:
    with pytest.raises(ScriptError) as info:
        parse_script(text, location)
    return info.value


# --- precedence and associativity ----------------------------------------------------

def test_multiplication_binds_tighter_than_addition() -> None:
    assert expr("a + b * c") == Binary("+", a, Binary("*", b, c))
    assert expr("a * b + c") == Binary("+", Binary("*", a, b), c)


def test_subtraction_and_division_associate_to_the_left() -> None:
    assert expr("a - b + c") == Binary("+", Binary("-", a, b), c)
    assert expr("a / b * c") == Binary("*", Binary("/", a, b), c)


def test_concatenation_shares_the_level_of_addition() -> None:
    assert expr("a .. b + c") == Binary("+", Binary("..", a, b), c)
    assert expr("a + b .. c") == Binary("..", Binary("+", a, b), c)


def test_bitwise_and_binds_tighter_than_or_and_xor_which_bind_looser_than_arithmetic() -> None:
    assert expr("a | b & c") == Binary("|", a, Binary("&", b, c))
    assert expr("a ^ b | c") == Binary("|", Binary("^", a, b), c)
    assert expr("a & b + c") == Binary("&", a, Binary("+", b, c))


def test_and_binds_tighter_than_or() -> None:
    assert expr("a || b && c") == Logical("||", a, Logical("&&", b, c))
    assert expr("a && b || c") == Logical("||", Logical("&&", a, b), c)


def test_comparison_binds_looser_than_bitwise_and_tighter_than_logic() -> None:
    assert expr("a | b == c") == Compare(("==",), (Binary("|", a, b), c))
    assert expr("a == b && c < d") == Logical("&&", Compare(("==",), (a, b)), Compare(("<",), (c, d)))


def test_comparisons_chain_into_one_node() -> None:
    assert expr("a < b <= c != d") == Compare(("<", "<=", "!="), (a, b, c, d))


def test_prefix_operators_bind_tightest() -> None:
    assert expr("-a * b") == Binary("*", Unary("-", a), b)
    assert expr("!a == b") == Compare(("==",), (Unary("!", a), b))
    assert expr("~-!a") == Unary("~", Unary("-", Unary("!", a)))


def test_a_negative_number_is_negation_of_a_literal() -> None:
    assert expr("a != -1") == Compare(("!=",), (a, Unary("-", IntLiteral(1))))


def test_ternary_binds_looser_than_or_and_nests_to_the_right() -> None:
    assert expr("a || b ? c : d") == Ternary(Logical("||", a, b), c, d)
    assert expr("a ? b : c ? d : a") == Ternary(a, b, Ternary(c, d, a))
    assert expr("a ? b ? c : d : a") == Ternary(a, Ternary(b, c, d), a)


def test_assignment_takes_a_whole_expression_and_nests_to_the_right() -> None:
    assert expr("a := b ? c : d") == Assign(":=", a, Ternary(b, c, d))
    assert expr("a = b = c") == Assign("=", a, Assign("=", b, c))
    assert expr("a += b * 2") == Assign("+=", a, Binary("*", b, IntLiteral(2)))


def test_parentheses_override_precedence_and_may_wrap_an_assignment_target() -> None:
    assert expr("(a + b) * c") == Binary("*", Binary("+", a, b), c)
    assert expr("(a) := 1") == Assign(":=", a, IntLiteral(1))
    assert expr("(a := 1) + 2") == Binary("+", Assign(":=", a, IntLiteral(1)), IntLiteral(2))


# --- literals and names --------------------------------------------------------------

@pytest.mark.parametrize(("text", "literal"), [
    ("628", IntLiteral(628)), ("0x100", IntLiteral(256)), ("0X1f", IntLiteral(31)), ("3.14", FloatLiteral(3.14)),
    ("3.14e2", FloatLiteral(314.0)), ("3e-2", FloatLiteral(0.03)), ("true", BoolLiteral(True)),
    ("false", BoolLiteral(False)), ("'hello world '", StringLiteral("hello world ")), ("''", StringLiteral("")),
])
def test_literals_are_read_as_bt_cpp_reads_them(text: str, literal: object) -> None:
    assert expr(text) == literal


def test_root_blackboard_names_keep_their_at_sign() -> None:
    assert expr("@battery < 20") == Compare(("<",), (Name("@battery"), IntLiteral(20)))


def test_integer_followed_by_dot_dot_is_a_concatenation() -> None:
    assert expr("65..66") == Binary("..", IntLiteral(65), IntLiteral(66))


def test_spans_cover_the_text_of_each_node_including_parentheses() -> None:
    node = expr("x := (a + b) * 2")
    assert isinstance(node, Assign) and isinstance(node.value, Binary)
    assert node.span == (0, 16)
    assert node.value.left.span == (5, 12)
    assert node.value.right.span == (15, 16)


# --- statements ----------------------------------------------------------------------

def test_statements_are_separated_by_optional_repeated_semicolons() -> None:
    program = parse_script("a:=1;;; b:=2;;")
    assert program.statements == (Assign(":=", a, IntLiteral(1)), Assign(":=", b, IntLiteral(2)))


def test_statements_need_no_separator_as_in_bt_cpp() -> None:
    assert len(parse_script("a:=1 b:=2").statements) == 2


def test_newlines_are_whitespace() -> None:
    assert len(parse_script("A:=5;\nB:=6\r\n").statements) == 2


def test_program_lists_the_keys_it_reads_and_writes() -> None:
    program = parse_script("x := y + 1; z += x; w = RED")
    assert program.writes == {"x", "z", "w"}
    assert program.reads == {"y", "z", "x", "RED"}


def test_expressions_accept_calls_and_reject_assignments() -> None:
    assert parse_expression("max(a, 1)") == Call("max", (a, IntLiteral(1)))
    with pytest.raises(ScriptError, match="assignment ':=' is not allowed in an expression"):
        parse_expression("a := 1")


def test_expression_must_be_a_single_expression() -> None:
    with pytest.raises(ScriptError, match="expected the end of the expression, found ';'"):
        parse_expression("a; b")


# --- errors --------------------------------------------------------------------------

def test_missing_operand_reports_the_end_of_the_script_with_a_caret() -> None:
    error = script_error("hits >= ", SourceLocation("<script>", 1, 1))
    assert str(error) == ("<script>:1:9: error: expected an expression, found end of script\n"
                          "    hits >= \n"
                          "            ^")


def test_errors_point_at_the_file_column_of_the_offending_text() -> None:
    error = script_error("a := (b + 1")
    assert error.message == "expected ')', found end of script"
    assert error.location == SourceLocation("tree.xml", 7, 32)
    assert str(error).splitlines()[1:] == ["    " + " " * 20 + "a := (b + 1", "    " + " " * 31 + "^"]


def test_errors_on_a_later_line_of_the_script_count_lines_and_columns_from_there() -> None:
    error = script_error("a := 1;\n  b := * 2")
    assert error.location == SourceLocation("tree.xml", 8, 8)
    assert str(error).splitlines()[1:] == ["      b := * 2", "           ^"]


@pytest.mark.parametrize(("text", "message", "column"), [
    ("", "empty script (BT.CPP rejects a script without statements)", 1),
    ("  \t\n", "empty script (BT.CPP rejects a script without statements)", 1),
    (";a:=1", "expected an expression, found ';'", 1),
    ("a := 'open", "unterminated string (missing closing ')", 6),
    ('a == "x"', "BT.CPP strings use single quotes, not '\"'", 6),
    ("a $ b", "invalid character '$' in a script", 3),
    ("65.", "malformed number '65.'", 1),
    ("x := 65.43foo", "malformed number '65.43foo'", 6),
    ("3e+", "malformed number '3e+'", 1),
    ("0x", "malformed number '0x'", 1),
    ("0X100g", "malformed number '0X100g'", 1),
    ("a ? b", "expected ':' of the '?:' operator, found end of script", 6),
    ("a ? b : c = 1", "expected an expression, found '='", 11),
    ("a + b = 1", "the left side of '=' must be a blackboard entry name", 1),
    ("3 := 1", "the left side of ':=' must be a blackboard entry name", 1),
    ("x := 99999999999999999999", "the integer 99999999999999999999 does not fit in 64 bits", 6),
    ("x := 1e999", "the number 1e999 is too large for a double", 6),
    ("abs(x)", "function calls are not part of BT.CPP scripts", 1),
    ("a, b", "expected an expression, found ','", 2),
])
def test_syntax_errors_name_the_problem_at_its_column(text: str, message: str, column: int) -> None:
    error = script_error(text, SourceLocation("t.xml", 3, 1))
    assert error.message == message
    assert error.location == SourceLocation("t.xml", 3, column)


def test_deep_nesting_is_limited_like_bt_cpp() -> None:
    assert expr("(" * 255 + "1" + ")" * 255) == IntLiteral(1)
    with pytest.raises(ScriptError, match="nested too deeply"):
        parse_script("(" * 256 + "1" + ")" * 256)


def test_parsed_source_prints_back_to_equivalent_text() -> None:
    text = "x := a < b ? (c + 1) * 2 : -d"
    assert parse_script(to_source(expr(text))).statements == parse_script(text).statements
