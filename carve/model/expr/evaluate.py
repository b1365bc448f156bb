"""Evaluate a syntax tree by walking it: the simple reference for the compiled form."""

from __future__ import annotations

from carve.model.expr.ast import (Assign, Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical,
                                  Name, Program, StringLiteral, Ternary, Unary)
from carve.model.expr.environment import Environment
from carve.model.expr.errors import Fault, Source, Span, locate
from carve.model.expr.functions import BUILTIN_FUNCTIONS, FunctionRegistry
from carve.model.expr.operators import BINARY, COMPARE, LOGICAL, UNARY, apply, assign, read
from carve.model.expr.values import Value, is_condition_true


def evaluate(node: Expr | Program, env: Environment, *, source: Source | None = None,
             functions: FunctionRegistry = BUILTIN_FUNCTIONS) -> Value:
    """The value of an expression, or of a program's last statement.

    Errors are located in ``source`` (for a program, its own text).
    """
    if isinstance(node, Program):
        walker = _Walker(node.source, functions, env)
        result: Value = False
        for statement in node.statements:
            result = walker.value(statement)
        return result
    return _Walker(source, functions, env).value(node)


class _Walker:
    def __init__(self, source: Source | None, functions: FunctionRegistry, env: Environment) -> None:
        self.source = source
        self.functions = functions
        self.env = env

    def at(self, span: Span, fault: Fault | str) -> Exception:
        return locate(self.source, str(fault), span)

    def value(self, node: Expr) -> Value:
        env = self.env
        try:
            match node:
                case BoolLiteral(value=v) | IntLiteral(value=v) | FloatLiteral(value=v) | StringLiteral(value=v):
                    return v
                case Name(key=key):
                    return read(env, key)
                case Unary(op=op, operand=operand):
                    return UNARY[op](self.value(operand))
                case Binary(op=op, left=left, right=right):
                    a = self.value(left)
                    return BINARY[op](a, self.value(right))
                case Logical(op=op, left=left, right=right):
                    a = self.value(left)
                    return LOGICAL[op](a, self.value(right))
                case Compare():
                    return self.compare(node)
                case Ternary(condition=condition, then=then, otherwise=otherwise):
                    return self.value(then if is_condition_true(self.value(condition)) else otherwise)
                case Assign(op=op, target=target, value=value):
                    return assign(env, op, target.key, self.value(value))
                case Call():
                    return self.call(node)
        except Fault as fault:
            raise self.at(node.condition.span if isinstance(node, Ternary) else node.span, fault) from None
        raise TypeError(f"not an expression: {node!r}")

    def compare(self, node: Compare) -> bool:
        a = self.value(node.operands[0])
        for i, op in enumerate(node.ops):
            b = self.value(node.operands[i + 1])
            try:
                holds = COMPARE[op](a, b, self.env.enum_value)
            except Fault as fault:
                raise self.at((node.operands[i].span[0], node.operands[i + 1].span[1]), fault) from None
            if not holds:
                return False
            a = b
        return True

    def call(self, node: Call) -> Value:
        spec = self.functions.get(node.func)
        if spec is None:
            raise self.at(node.span, f"unknown function '{node.func}'")
        if node.symbolic:
            args: list[Value] = [arg.key for arg in node.args if isinstance(arg, Name)]
        else:
            args = [self.value(arg) for arg in node.args]
        try:
            return apply(spec, self.env, args)
        except ValueError as fault:
            raise self.at(node.span, str(fault)) from None
