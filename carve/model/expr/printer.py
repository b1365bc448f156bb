"""Print syntax trees back to script text, with only the parentheses the parser needs.

An operand is parenthesized exactly when the parser, reading the unparenthesized text,
would attach it differently: a left operand binding looser than its operator, a right
operand binding no tighter (operators are left-associative), any comparison inside a
chain, and anything but an atom or prefix under a prefix operator.
"""

from __future__ import annotations

import math

from carve.model.expr.ast import (Assign, Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical,
                                  Name, Program, StringLiteral, Ternary, Unary)
from carve.model.expr.parser import BINDING_POWER, COMPARE_BP, PREFIX_BP, TERNARY_BP

_ATOM = 100


def precedence(node: Expr) -> int:
    """The binding power of the operator at the top of ``node`` (atoms bind tightest)."""
    match node:
        case Binary(op=op) | Logical(op=op):
            return BINDING_POWER[op]
        case Compare():
            return COMPARE_BP
        case Ternary():
            return TERNARY_BP
        case Assign():
            return BINDING_POWER[":="]
        case Unary():
            return PREFIX_BP
    return _ATOM


def _wrap(node: Expr, parenthesize: bool) -> str:
    text = to_source(node)
    return f"({text})" if parenthesize else text


def to_source(node: Expr | Program) -> str:
    """Script text that parses back to ``node`` (a program's statements joined by ``;``).

    Raises ValueError for what BT.CPP cannot write: text containing ``'`` (there are no
    escapes) and infinite or NaN numbers.
    """
    match node:
        case Program(statements=statements):
            return "; ".join(to_source(statement) for statement in statements)
        case BoolLiteral(value=value):
            return "true" if value else "false"
        case IntLiteral(value=value):
            return str(value)
        case FloatLiteral(value=value):
            if not math.isfinite(value):
                raise ValueError(f"the number {value} cannot be written in a script")
            return repr(value)
        case StringLiteral(value=value):
            if "'" in value:
                raise ValueError(f"the text {value!r} contains a quote, which a script cannot write")
            return f"'{value}'"
        case Name(key=key):
            return key
        case Unary(op=op, operand=operand):
            return op + _wrap(operand, precedence(operand) < PREFIX_BP)
        case Binary(op=op, left=left, right=right) | Logical(op=op, left=left, right=right):
            bp = BINDING_POWER[op]
            return f"{_wrap(left, precedence(left) < bp)} {op} {_wrap(right, precedence(right) <= bp)}"
        case Compare(ops=ops, operands=operands):
            parts = [_wrap(operands[0], precedence(operands[0]) <= COMPARE_BP)]
            for compare_op, operand in zip(ops, operands[1:]):
                parts.append(f"{compare_op} {_wrap(operand, precedence(operand) <= COMPARE_BP)}")
            return " ".join(parts)
        case Ternary(condition=condition, then=then, otherwise=otherwise):
            return (f"{_wrap(condition, precedence(condition) <= TERNARY_BP)} ? {to_source(then)} : "
                    f"{_wrap(otherwise, precedence(otherwise) < TERNARY_BP)}")
        case Assign(op=op, target=target, value=value):
            return f"{target.key} {op} {to_source(value)}"
        case Call(func=func, args=args):
            return f"{func}({', '.join(to_source(arg) for arg in args)})"
    raise TypeError(f"not an expression: {node!r}")
