"""Turn a syntax tree into nested Python closures, once, so ticking never walks the AST.

Each closure evaluates its operands and calls the operator of
:mod:`~carve.model.expr.operators`; an operator failure becomes a located
:class:`ScriptError`. Passing ``enums`` (the table the environment will answer with)
resolves enum names at compile time, saving a lookup per name per evaluation.
"""

from __future__ import annotations

from typing import Callable, Mapping

from carve.model.expr.ast import (Assign, Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical,
                                  Name, Program, StringLiteral, Ternary, Unary)
from carve.model.expr.environment import Environment
from carve.model.expr.errors import Fault, ScriptError, Source, Span, locate
from carve.model.expr.functions import BUILTIN_FUNCTIONS, FunctionRegistry
from carve.model.expr.operators import (BINARY, COMPARE, LOGICAL, NUMERIC_COMPARE, UNARY, apply, assign, cannot_store,
                                        missing, not_set, read)
from carve.model.expr.values import EnumLookup, Value, is_condition_true, to_bool

Compiled = Callable[[Environment], Value]
_LITERALS = (BoolLiteral, IntLiteral, FloatLiteral, StringLiteral)


def _constant(value: Value) -> Compiled:
    return lambda env: value


class _Compiler:
    def __init__(self, source: Source | None, functions: FunctionRegistry, enums: Mapping[str, int] | None) -> None:
        self.source = source
        self.functions = functions
        self.enums = enums

    def fail(self, fault: Fault | str, span: Span) -> ScriptError:
        return locate(self.source, str(fault), span)

    def compile(self, node: Expr, used: bool = True) -> Compiled:
        match node:
            case BoolLiteral(value=constant) | IntLiteral(value=constant) | FloatLiteral(value=constant) | \
                    StringLiteral(value=constant):
                return _constant(constant)
            case Name():
                return self.name(node)
            case Unary():
                return self.unary(node)
            case Binary() | Logical():
                return self.binary(node)
            case Compare():
                return self.compare(node)
            case Ternary():
                return self.ternary(node)
            case Assign():
                return self.assign(node, used)
            case Call():
                return self.call(node)
        raise TypeError(f"not an expression: {node!r}")

    def name(self, node: Name) -> Compiled:
        key, span, fail = node.key, node.span, self.fail
        if self.enums is None:
            def lookup(env: Environment) -> Value:
                try:
                    return read(env, key)
                except Fault as fault:
                    raise fail(fault, span) from None
            return lookup
        if key in self.enums:
            return _constant(float(self.enums[key]))

        def get(env: Environment) -> Value:
            try:
                return env.get(key)
            except KeyError:
                raise fail(not_set(key), span) from None
        return get

    def unary(self, node: Unary) -> Compiled:
        op, operand, span, fail = UNARY[node.op], self.compile(node.operand), node.span, self.fail

        def run(env: Environment) -> Value:
            value = operand(env)
            try:
                return op(value)
            except Fault as fault:
                raise fail(fault, span) from None
        return run

    def binary(self, node: Binary | Logical) -> Compiled:
        op = BINARY[node.op] if isinstance(node, Binary) else LOGICAL[node.op]
        left, span, fail = self.compile(node.left), node.span, self.fail
        if isinstance(node.right, _LITERALS):
            constant = node.right.value

            def run_constant(env: Environment) -> Value:
                a = left(env)
                try:
                    return op(a, constant)
                except Fault as fault:
                    raise fail(fault, span) from None
            return run_constant
        right = self.compile(node.right)

        def run(env: Environment) -> Value:
            a = left(env)
            b = right(env)
            try:
                return op(a, b)
            except Fault as fault:
                raise fail(fault, span) from None
        return run

    def compare(self, node: Compare) -> Compiled:
        if len(node.ops) == 1:
            return self.pair(node)
        enums: EnumLookup | None = self.enums.get if self.enums is not None else None
        first, *rest = [self.compile(operand) for operand in node.operands]
        steps = [(COMPARE[op], operand, (node.operands[i].span[0], node.operands[i + 1].span[1]))
                 for i, (op, operand) in enumerate(zip(node.ops, rest))]
        fail = self.fail

        def chain(env: Environment) -> Value:
            a = first(env)
            for op, operand, span in steps:
                b = operand(env)  # BT.CPP evaluates each operand only when it is reached
                try:
                    holds = op(a, b, enums or env.enum_value)
                except Fault as fault:
                    raise fail(fault, span) from None
                if not holds:
                    return False
                a = b
            return True
        return chain

    def pair(self, node: Compare) -> Compiled:
        """One comparison, with a fast path for numbers and for a numeric literal on the right."""
        enums: EnumLookup | None = self.enums.get if self.enums is not None else None
        op, numeric = COMPARE[node.ops[0]], NUMERIC_COMPARE[node.ops[0]]
        left, right_node, span, fail = self.compile(node.operands[0]), node.operands[1], node.span, self.fail
        if isinstance(right_node, (IntLiteral, FloatLiteral, BoolLiteral)):
            constant, number = right_node.value, float(right_node.value)

            def versus_number(env: Environment) -> Value:
                a = left(env)
                if a.__class__ is not str:
                    return numeric(float(a), number)
                try:
                    return op(a, constant, enums or env.enum_value)
                except Fault as fault:
                    raise fail(fault, span) from None
            return versus_number
        right = self.compile(right_node)

        def run(env: Environment) -> Value:
            a = left(env)
            b = right(env)
            if a.__class__ is not str and b.__class__ is not str:
                return numeric(float(a), float(b))
            try:
                return op(a, b, enums or env.enum_value)
            except Fault as fault:
                raise fail(fault, span) from None
        return run

    def ternary(self, node: Ternary) -> Compiled:
        condition, then, otherwise = self.compile(node.condition), self.compile(node.then), self.compile(node.otherwise)
        span, fail = node.condition.span, self.fail

        def run(env: Environment) -> Value:
            value = condition(env)
            if value is True:
                return then(env)
            if value is False:
                return otherwise(env)
            try:
                holds = is_condition_true(value)
            except Fault as fault:
                raise fail(fault, span) from None
            return then(env) if holds else otherwise(env)
        return run

    def assign(self, node: Assign, used: bool) -> Compiled:
        op, key, value, span, fail = node.op, node.target.key, self.compile(node.value), node.span, self.fail
        if op not in (":=", "="):
            def update(env: Environment) -> Value:
                result = value(env)
                try:
                    return assign(env, op, key, result)
                except Fault as fault:
                    raise fail(fault, span) from None
            return update
        create = op == ":="

        def store(env: Environment) -> Value:
            result = value(env)
            try:
                env.set(key, result, create)
            except KeyError:
                raise fail(missing(op, key), span) from None
            except ValueError as exc:
                raise fail(cannot_store(key, result, exc), span) from None
            return env.get(key) if used else result
        return store

    def call(self, node: Call) -> Compiled:
        spec = self.functions.get(node.func)
        if spec is None:
            raise self.fail(f"unknown function '{node.func}'", node.span)
        span, fail = node.span, self.fail
        if node.symbolic:
            args = [_constant(arg.key) for arg in node.args if isinstance(arg, Name)]
        else:
            args = [self.compile(arg) for arg in node.args]

        def run(env: Environment) -> Value:
            values = [arg(env) for arg in args]
            try:
                return apply(spec, env, values)
            except ValueError as fault:
                raise fail(str(fault), span) from None
        return run


def compile_expression(expr: Expr, *, source: Source | None = None, functions: FunctionRegistry = BUILTIN_FUNCTIONS,
                       enums: Mapping[str, int] | None = None) -> Compiled:
    """A function computing ``expr`` in an environment; ``source`` locates its errors."""
    return _Compiler(source, functions, enums).compile(expr)


def compile_program(program: Program, *, functions: FunctionRegistry = BUILTIN_FUNCTIONS,
                    enums: Mapping[str, int] | None = None) -> Compiled:
    """A function running the script and returning its last statement's value."""
    compiler = _Compiler(program.source, functions, enums)
    *init, last = program.statements
    if not init:
        return compiler.compile(last)
    steps = [compiler.compile(statement, used=False) for statement in init]
    final = compiler.compile(last)

    def run(env: Environment) -> Value:
        for step in steps:
            step(env)
        return final(env)
    return run


def compile_condition(program: Program, *, functions: FunctionRegistry = BUILTIN_FUNCTIONS,
                      enums: Mapping[str, int] | None = None) -> Callable[[Environment], bool]:
    """A condition script (``ScriptCondition``, ``_skipIf``...): its result cast to bool
    as BT.CPP's ``Any::cast<bool>`` does."""
    code = compile_program(program, functions=functions, enums=enums)
    fail = _Compiler(program.source, functions, enums).fail

    def run(env: Environment) -> bool:
        result = code(env)
        if result is True or result is False:
            return result
        try:
            return to_bool(result)
        except Fault as fault:
            raise fail(f"the script's result is not a boolean: {fault}", (0, len(program.text))) from None
    return run
