"""Printing trees back to text with the fewest parentheses that keep their meaning."""

from __future__ import annotations

import pytest

from carve.model.expr import FloatLiteral, StringLiteral, parse_script, to_source


@pytest.mark.parametrize(("text", "printed"), [
    ("((a + b)) * c", "(a + b) * c"),
    ("a + (b * c)", "a + b * c"),
    ("(a - b) - c", "a - b - c"),
    ("a - (b - c)", "a - (b - c)"),
    ("a .. (b + c)", "a .. (b + c)"),
    ("(a || b) && c", "(a || b) && c"),
    ("a || (b && c)", "a || b && c"),
    ("(a < b) < c", "(a < b) < c"),
    ("a < (b | c)", "a < b | c"),
    ("-(a * b)", "-(a * b)"),
    ("(-a) * b", "-a * b"),
    ("!(a == b)", "!(a == b)"),
    ("(a ? b : c) ? d : e", "(a ? b : c) ? d : e"),
    ("a ? b : (c ? d : e)", "a ? b : c ? d : e"),
    ("a ? (x := 1) : (y := 2)", "a ? x := 1 : (y := 2)"),
    ("(x := 1) + 2", "(x := 1) + 2"),
    ("x := (y := 2)", "x := y := 2"),
    ("(a + b) ? c : d", "a + b ? c : d"),
    ("0x10 + 1.50 + 'hi' + @key + true", "16 + 1.5 + 'hi' + @key + true"),
])
def test_printer_uses_only_the_parentheses_the_parser_needs(text: str, printed: str) -> None:
    program = parse_script(text)
    assert to_source(program) == printed
    assert parse_script(printed).statements == program.statements


def test_a_program_prints_its_statements_separated_by_semicolons() -> None:
    assert to_source(parse_script("a:=1;;b:=a")) == "a := 1; b := a"


def test_values_a_script_cannot_write_are_rejected() -> None:
    with pytest.raises(ValueError, match="contains a quote"):
        to_source(StringLiteral("it's"))
    with pytest.raises(ValueError, match="cannot be written"):
        to_source(FloatLiteral(float("inf")))
