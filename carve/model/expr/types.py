"""Static types of expressions, rejecting what BT.CPP would reject when it runs.

The rules follow :mod:`~carve.model.expr.operators`: arithmetic, bitwise, ``-x`` and
``~x`` give DOUBLE; comparisons, ``&& || !`` and ``true``/``false`` give BOOL; an enum
name is a DOUBLE (BT.CPP stores enum values as doubles); only an integer literal or
an INT entry is INT. Text is an error wherever BT.CPP raises "Operation not
permitted" or "Invalid operator for std::string". Text compared with a number is
converted at run time, so only a literal that cannot be converted is an error.
ANY (an entry of unknown type) is accepted wherever some value would do.

A program is typed statement by statement: ``x := 1`` makes ``x`` an INT entry for
the statements after it.
"""

from __future__ import annotations

from typing import Callable, Collection, Iterable, Mapping

from carve.model.expr.ast import (Assign, Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical,
                                  Name, Program, StringLiteral, Ternary, Unary)
from carve.model.expr.errors import Fault, ScriptError, Source, Span, locate
from carve.model.expr.functions import BUILTIN_FUNCTIONS, FunctionRegistry, TypeMismatch, common_type
from carve.model.expr.operators import logical_not
from carve.model.expr.values import ValueType, is_condition_true, string_to_double

BOOL, INT, DOUBLE, STRING, ANY = ValueType.BOOL, ValueType.INT, ValueType.DOUBLE, ValueType.STRING, ValueType.ANY


def infer_type(node: Expr | Program, key_types: Mapping[str, ValueType],
               functions: FunctionRegistry = BUILTIN_FUNCTIONS, *, enums: Collection[str] = frozenset(),
               source: Source | None = None) -> ValueType:
    """The type of an expression (or of a program's last statement).

    ``key_types`` gives the type of every blackboard entry that exists; ``enums`` the
    registered enum names. Raises :class:`ScriptError`, located in ``source`` (a
    program's own text), for an unknown entry or function and for a type error.
    """
    if isinstance(node, Program):
        typer = _Typer(node.source, key_types, functions, enums)
        result = ANY
        for statement in node.statements:
            result = typer.type(statement)
        return result
    return _Typer(source, key_types, functions, enums).type(node)


class _Typer:
    def __init__(self, source: Source | None, key_types: Mapping[str, ValueType], functions: FunctionRegistry,
                 enums: Collection[str]) -> None:
        self.source = source
        self.scope = dict(key_types)
        self.functions = functions
        self.enums = enums

    def fail(self, message: str, span: Span, *, found: str | None = None,
             choices: Iterable[str] | None = None) -> ScriptError:
        return locate(self.source, message, span, found=found, choices=choices)

    def enum_value(self, name: str) -> int | None:
        return 0 if name in self.enums else None

    def type(self, node: Expr) -> ValueType:
        match node:
            case BoolLiteral():
                return BOOL
            case IntLiteral():
                return INT
            case FloatLiteral():
                return DOUBLE
            case StringLiteral():
                return STRING
            case Name(key=key):
                return self.name(key, node.span)
            case Unary():
                return self.unary(node)
            case Binary():
                return self.binary(node)
            case Logical(op=op, left=left, right=right):
                if STRING in (self.type(left), self.type(right)):
                    raise self.fail(f"operator '{op}' needs booleans, not text", node.span)
                return BOOL
            case Compare():
                return self.compare(node)
            case Ternary(condition=condition, then=then, otherwise=otherwise):
                self.type(condition)
                if isinstance(condition, StringLiteral):
                    self.check(condition.span, lambda: is_condition_true(condition.value))
                return common_type((self.type(then), self.type(otherwise)))
            case Assign():
                return self.assign(node)
            case Call():
                return self.call(node)
        raise TypeError(f"not an expression: {node!r}")

    def check(self, span: Span, test: Callable[[], object]) -> None:
        try:
            test()
        except Fault as fault:
            raise self.fail(str(fault), span) from None

    def name(self, key: str, span: Span) -> ValueType:
        if key in self.enums:
            return DOUBLE
        if key in self.scope:
            return self.scope[key]
        raise self.fail(f"unknown blackboard entry '{key}'", span, found=key, choices=tuple(self.scope))

    def unary(self, node: Unary) -> ValueType:
        operand = self.type(node.operand)
        if node.op == "!":
            literal = node.operand
            if isinstance(literal, StringLiteral):
                self.check(node.span, lambda: logical_not(literal.value))
            return BOOL
        if operand is STRING:
            raise self.fail(f"operator '{node.op}' cannot be applied to text", node.span)
        return DOUBLE

    def binary(self, node: Binary) -> ValueType:
        left, right, op = self.type(node.left), self.type(node.right), node.op
        if op == "..":
            if left.numeric and right.numeric:
                raise self.fail("operator '..' needs text on one side, found two numbers", node.span)
            return STRING
        if op == "+" and STRING in (left, right):
            if left.numeric or right.numeric:
                raise self.fail("operator '+' is not permitted between text and a number (use '..')", node.span)
            return STRING
        if STRING in (left, right):
            raise self.fail(f"operator '{op}' is not permitted on text", node.span)
        return ANY if op == "+" and left is ANY and right is ANY else DOUBLE

    def compare(self, node: Compare) -> ValueType:
        types = [self.type(operand) for operand in node.operands]
        operands = node.operands
        for i, op in enumerate(node.ops):
            for text_side, number_side in ((i, i + 1), (i + 1, i)):
                literal = operands[text_side]
                if isinstance(literal, StringLiteral) and types[number_side].numeric:
                    try:
                        string_to_double(literal.value, self.enum_value)
                    except Fault:
                        raise self.fail(f"cannot compare text '{literal.value}' with a number using '{op}'",
                                        (operands[i].span[0], operands[i + 1].span[1])) from None
        return BOOL

    def assign(self, node: Assign) -> ValueType:
        op, key = node.op, node.target.key
        value = self.type(node.value)
        if key not in self.scope:
            if op != ":=":
                raise self.fail(f"the blackboard entry '{key}' does not exist; use ':=' to create it", node.span,
                                found=key, choices=tuple(self.scope))
            self.scope[key] = value
            return value
        entry = self.scope[key]
        if op in (":=", "="):
            if entry is STRING and value.numeric:
                raise self.fail(f"cannot store a number in '{key}', which holds text", node.span)
            return value if entry is ANY else entry
        if value is STRING and op != "+=":
            raise self.fail(f"operator '{op}' cannot be used with text", node.span)
        if (value is STRING and entry.numeric) or (value.numeric and entry is STRING):
            raise self.fail(f"operator '{op}' cannot combine '{key}' ({entry.value}) with {value.value}", node.span)
        return entry

    def call(self, node: Call) -> ValueType:
        spec = self.functions.get(node.func)
        if spec is None:
            raise self.fail(f"unknown function '{node.func}'", node.span, found=node.func, choices=tuple(self.functions))
        if not spec.accepts(len(node.args)):
            raise self.fail(f"function '{node.func}' takes {spec.arity()}, found {len(node.args)}", node.span)
        arg_types = [STRING] * len(node.args) if node.symbolic else [self.type(arg) for arg in node.args]
        try:
            return spec.result(arg_types)
        except TypeMismatch as mismatch:
            raise self.fail(f"function '{node.func}' {mismatch}", node.span) from None
