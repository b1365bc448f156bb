"""carve's expression language, symbolically: the bool / integer / enum fragment.

Values are :data:`SymVal`: booleans, integers (BT.CPP computes arithmetic in doubles,
which is exact on the integers of bounded domains), enum names (as the index of the name
in its domain) and constant texts. The operators follow
:mod:`carve.model.expr.operators` on that fragment; whatever BT.CPP would reject at run
time (an integer other than 0/1 used as a boolean, a value outside an entry's domain)
becomes an *error* condition, which the engines report instead of a verdict. Anything
outside the fragment (division, floating-point literals, text arithmetic, bitwise
operators) raises :class:`Unsupported`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import z3  # type: ignore[import-untyped]

from carve.model.expr.ast import (Assign, Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical,
                                  Name, StringLiteral, Ternary, Unary)
from carve.model.expr.errors import Fault
from carve.model.expr.operators import COMPARE
from carve.model.expr.values import is_condition_true, string_to_double
from carve.model.world import Domain, Kind
from carve.translate.terms import FALSE, TRUE, Fin, and_, int_value, is_false, is_true, ite, ite_bool, ite_int, not_, \
    or_


class Unsupported(Exception):
    """A construct the symbolic engines do not encode (the verdict is UNKNOWN)."""

    def __init__(self, construct: str) -> None:
        super().__init__(f"unsupported in the symbolic engines: {construct}")
        self.construct = construct


@dataclass(frozen=True, slots=True)
class SBool:
    t: z3.BoolRef


@dataclass(frozen=True, slots=True)
class SNum:
    """An integer-valued number; ``double`` when BT.CPP holds it as a double."""

    t: z3.ArithRef
    double: bool = False


@dataclass(frozen=True, slots=True)
class SEnum:
    """A name of ``names``, as its index."""

    names: tuple[str, ...]
    t: z3.ArithRef


@dataclass(frozen=True, slots=True)
class SStr:
    text: str


SymVal = SBool | SNum | SEnum | SStr


def merge(c: z3.BoolRef, a: SymVal, b: SymVal) -> SymVal:
    """The value that is ``a`` where ``c`` holds, else ``b``."""
    if is_true(c):
        return a
    if is_false(c):
        return b
    if isinstance(a, SBool) and isinstance(b, SBool):
        return SBool(ite_bool(c, a.t, b.t))
    if isinstance(a, (SNum, SBool)) and isinstance(b, (SNum, SBool)):
        x, y = as_num(a), as_num(b)
        return SNum(ite_int(c, x.t, y.t), x.double or y.double)
    if isinstance(a, SStr) and isinstance(b, SStr) and a.text == b.text:
        return a
    if isinstance(a, (SEnum, SStr)) and isinstance(b, (SEnum, SStr)):
        # texts: an enum over the union of the names (the domain's order first)
        names = list(a.names) if isinstance(a, SEnum) else [a.text]
        for name in (b.names if isinstance(b, SEnum) else (b.text,)):
            if name not in names:
                names.append(name)
        union = tuple(names)
        ai, bi = _reindex(a, union), _reindex(b, union)
        return SEnum(union, ite_int(c, ai, bi))
    raise Unsupported(f"a value that is {describe(a)} on one path and {describe(b)} on another")


def describe(value: SymVal) -> str:
    if isinstance(value, SBool):
        return "a boolean"
    if isinstance(value, SNum):
        return "a number"
    if isinstance(value, SEnum):
        return "an enum name"
    return f"the text '{value.text}'"


def enum_index(value: SymVal, names: tuple[str, ...]) -> z3.ArithRef | None:
    if isinstance(value, SEnum) and value.names == names:
        return value.t
    if isinstance(value, SStr) and value.text in names:
        return z3.IntVal(names.index(value.text))
    return None


def _reindex(value: SEnum | SStr, names: tuple[str, ...]) -> z3.ArithRef:
    """The index of a text value in ``names`` (which contains all of its names)."""
    if isinstance(value, SStr):
        return z3.IntVal(names.index(value.text))
    if value.names == names[:len(value.names)]:
        return value.t
    term: z3.ArithRef = z3.IntVal(names.index(value.names[-1]))
    for i in range(len(value.names) - 2, -1, -1):
        term = ite_int(value.t == i, z3.IntVal(names.index(value.names[i])), term)
    return term


def as_num(value: SymVal) -> SNum:
    if isinstance(value, SNum):
        return value
    if isinstance(value, SBool):
        return SNum(ite_int(value.t, z3.IntVal(1), z3.IntVal(0)))
    raise TypeError(value)


def from_domain(domain: Domain, term: z3.ExprRef) -> SymVal:
    """The value of a state variable of this domain (bool term, or int term)."""
    if domain.kind is Kind.BOOL:
        assert isinstance(term, z3.BoolRef)
        return SBool(term)
    assert isinstance(term, z3.ArithRef)
    if domain.kind is Kind.ENUM:
        return SEnum(domain.names, term)
    return SNum(term)


def to_term(value: SymVal) -> z3.ExprRef:
    if isinstance(value, SBool):
        return value.t
    if isinstance(value, (SNum, SEnum)):
        return value.t
    raise TypeError(value)


def constant(domain: Domain, value: bool | int | str) -> SymVal:
    if domain.kind is Kind.BOOL:
        return SBool(TRUE if value else FALSE)
    if domain.kind is Kind.ENUM:
        return SEnum(domain.names, z3.IntVal(domain.names.index(str(value))))
    return SNum(z3.IntVal(int(value)))


def concrete(domain: Domain, model_value: z3.ExprRef) -> bool | int | str:
    """A model's value of a variable of this domain, as the runtime holds it."""
    if domain.kind is Kind.BOOL:
        return bool(z3.is_true(model_value))
    number = int_value(model_value)
    assert number is not None, model_value
    if domain.kind is Kind.ENUM:
        return domain.names[number]
    return number


class Context(Protocol):
    """What an expression may read and do."""

    def read(self, key: str) -> SymVal | None:
        """The value of a name (entry, world variable, constant), None when unknown."""

    def domain(self, key: str) -> Domain | None:
        """The declared domain of an assignable name."""

    def write(self, key: str, value: SymVal, guard: z3.BoolRef) -> None:
        """Store an already converted, in-domain value."""

    def enum_value(self, name: str) -> int | None:
        """A registered (BT.CPP) enum name's value."""

    def choice(self, count: int, guard: z3.BoolRef, what: str) -> Fin:
        """A fresh nondeterministic choice among ``count`` alternatives (``any_of``)."""

    def error(self, condition: z3.BoolRef, message: str) -> None:
        """BT.CPP would raise where ``condition`` holds."""

    def call(self, call: Call, guard: z3.BoolRef) -> SymVal | None:
        """A carve function other than any_of/min/max/abs (node observables), else None."""


class Translator:
    """Expressions and statements to symbolic values, under a guard (the path condition)."""

    def __init__(self, ctx: Context, where: str) -> None:
        self.ctx = ctx
        self.where = where

    # --- entry points -----------------------------------------------------------

    def run(self, statements: Sequence[Expr], guard: z3.BoolRef) -> SymVal:
        """A program's statements in order; the value of the last one."""
        result: SymVal = SBool(FALSE)
        for statement in statements:
            result = self.value(statement, guard)
        return result

    def condition(self, statements: Sequence[Expr], guard: z3.BoolRef) -> z3.BoolRef:
        """A condition script's result cast to bool (``Any::cast<bool>``)."""
        return self.to_bool(self.run(statements, guard), guard, "the result of a condition")

    # --- values -------------------------------------------------------------------

    def value(self, node: Expr, g: z3.BoolRef) -> SymVal:
        match node:
            case BoolLiteral(value=v):
                return SBool(TRUE if v else FALSE)
            case IntLiteral(value=v):
                return SNum(z3.IntVal(v))
            case FloatLiteral(value=v):
                if float(v).is_integer():
                    return SNum(z3.IntVal(int(v)), True)
                raise Unsupported(f"the non-integer number {v} in {self.where}")
            case StringLiteral(value=v):
                return SStr(v)
            case Name(key=key):
                return self.name(key)
            case Unary():
                return self.unary(node, g)
            case Binary():
                return self.binary(node, g)
            case Logical(op=op, left=left, right=right):
                a = self.to_bool(self.value(left, g), g, f"the left side of '{op}'", logical=True)
                b = self.to_bool(self.value(right, g), g, f"the right side of '{op}'", logical=True)
                return SBool(and_(a, b) if op == "&&" else or_(a, b))
            case Compare():
                return self.compare(node, g)
            case Ternary(condition=condition, then=then, otherwise=otherwise):
                c = self.condition_true(self.value(condition, g), g)
                a = self.value(then, and_(g, c))
                b = self.value(otherwise, and_(g, not_(c)))
                return merge(c, a, b)
            case Assign():
                return self.assign(node, g)
            case Call():
                return self.call(node, g)
        raise Unsupported(f"the expression {node!r} in {self.where}")

    def name(self, key: str) -> SymVal:
        enum = self.ctx.enum_value(key)
        if enum is not None:
            return SNum(z3.IntVal(enum), True)
        value = self.ctx.read(key)
        if value is None:
            raise Unsupported(f"the name '{key}' in {self.where}, which is not a declared world variable or typed "
                              "blackboard entry")
        return value

    def unary(self, node: Unary, g: z3.BoolRef) -> SymVal:
        operand = self.value(node.operand, g)
        if node.op == "!":
            if isinstance(operand, SStr):
                return SBool(self.static(lambda: _text_not(operand.text), g, "'!'"))
            if isinstance(operand, SEnum):
                return SBool(self.per_name(operand, lambda name: _text_not(name), g, "'!'"))
            if isinstance(operand, SBool):
                return SBool(not_(operand.t))
            return SBool(operand.t == 0)
        if node.op == "-":
            if isinstance(operand, (SNum, SBool)):
                return SNum(-as_num(operand).t, True)
            self.ctx.error(g, f"'-' applied to text in {self.where}")
            return SNum(z3.IntVal(0), True)
        raise Unsupported(f"the operator '{node.op}' in {self.where}")

    def binary(self, node: Binary, g: z3.BoolRef) -> SymVal:
        a, b = self.value(node.left, g), self.value(node.right, g)
        op = node.op
        if op in ("+", "-", "*"):
            if isinstance(a, (SNum, SBool)) and isinstance(b, (SNum, SBool)):
                x, y = as_num(a).t, as_num(b).t
                term = x + y if op == "+" else x - y if op == "-" else x * y
                return SNum(term, True)
            if op == "+" and isinstance(a, SStr) and isinstance(b, SStr):
                return SStr(a.text + b.text)
            if isinstance(a, (SStr, SEnum)) or isinstance(b, (SStr, SEnum)):
                if isinstance(a, (SStr, SEnum)) and isinstance(b, (SStr, SEnum)):
                    raise Unsupported(f"text concatenation with '+' in {self.where}")
                self.ctx.error(g, f"operator '{op}' between text and a number in {self.where}")
                return SNum(z3.IntVal(0), True)
        if op == "/":
            raise Unsupported(f"division '/' in {self.where} (BT.CPP divides in doubles)")
        if op == "..":
            if isinstance(a, SStr) and isinstance(b, SStr):
                return SStr(a.text + b.text)
            raise Unsupported(f"text concatenation '..' in {self.where}")
        raise Unsupported(f"the bitwise operator '{op}' in {self.where}")

    def compare(self, node: Compare, g: z3.BoolRef) -> SymVal:
        values = [self.value(operand, g) for operand in node.operands]
        parts = [self.compare_pair(op, values[i], values[i + 1], g) for i, op in enumerate(node.ops)]
        # BT.CPP stops at the first false link; later operands are plain reads (no effects).
        return SBool(and_(*parts))

    def compare_pair(self, op: str, a: SymVal, b: SymVal, g: z3.BoolRef) -> z3.BoolRef:
        if isinstance(a, (SNum, SBool)) and isinstance(b, (SNum, SBool)):
            x, y = as_num(a).t, as_num(b).t
            return _arith_compare(op, x, y)
        if isinstance(a, SStr) and isinstance(b, SStr):
            return self.static(lambda: COMPARE[op](a.text, b.text, self.ctx.enum_value), g, f"'{op}'")  # type: ignore[index]
        if isinstance(a, SStr) and isinstance(b, (SNum, SBool)):
            return self.compare_text_number(op, a.text, as_num(b).t, False, g)
        if isinstance(b, SStr) and isinstance(a, (SNum, SBool)):
            return self.compare_text_number(op, b.text, as_num(a).t, True, g)
        if isinstance(a, SEnum) and isinstance(b, SEnum):
            if a.names == b.names and op in ("==", "!="):
                same = a.t == b.t
                return same if op == "==" else not_(same)
            cases = []
            for i, x in enumerate(a.names):
                for j, y in enumerate(b.names):
                    holds = self.static(lambda: COMPARE[op](x, y, self.ctx.enum_value), and_(g, a.t == i, b.t == j),  # type: ignore[index]
                                        f"'{op}'")
                    cases.append(and_(a.t == i, b.t == j, holds))
            return or_(*cases)
        if isinstance(a, SEnum) or isinstance(b, SEnum):
            enum, other, flipped = (a, b, False) if isinstance(a, SEnum) else (b, a, True)
            assert isinstance(enum, SEnum)
            if isinstance(other, SStr):
                text = other.text
                return self.per_name(enum, lambda name: COMPARE[op](text, name, self.ctx.enum_value) if flipped  # type: ignore[index]
                                     else COMPARE[op](name, text, self.ctx.enum_value), g, f"'{op}'")  # type: ignore[index]
            number = as_num(other).t
            cases = []
            for i, name in enumerate(enum.names):
                at = enum.t == i
                try:
                    converted = string_to_double(name, self.ctx.enum_value)
                except Fault:
                    self.ctx.error(and_(g, at), f"comparing the text '{name}' with a number in {self.where}")
                    continue
                if not converted.is_integer():
                    raise Unsupported(f"the non-integer number {converted} in {self.where}")
                k = z3.IntVal(int(converted))
                cases.append(and_(at, _arith_compare(op, number, k) if flipped else _arith_compare(op, k, number)))
            return or_(*cases)
        raise Unsupported(f"comparing {describe(a)} with {describe(b)} in {self.where}")

    def compare_text_number(self, op: str, text: str, number: z3.ArithRef, text_right: bool,
                            g: z3.BoolRef) -> z3.BoolRef:
        try:
            converted = string_to_double(text, self.ctx.enum_value)
        except Fault:
            self.ctx.error(g, f"comparing the text '{text}' with a number in {self.where}")
            return FALSE
        if not converted.is_integer():
            # x < 2.5 on integers is x <= 2: keep it exact with a real comparison.
            real = z3.RealVal(converted)
            x = z3.ToReal(number)
            return _real_compare(op, x, real) if text_right else _real_compare(op, real, x)
        k = z3.IntVal(int(converted))
        return _arith_compare(op, number, k) if text_right else _arith_compare(op, k, number)

    def per_name(self, enum: SEnum, f: Callable[[str], bool], g: z3.BoolRef, what: str) -> z3.BoolRef:
        cases = []
        for i, name in enumerate(enum.names):
            at = enum.t == i
            holds = self.static(lambda: f(name), and_(g, at), what)
            cases.append(and_(at, holds))
        return or_(*cases)

    def static(self, f: Callable[[], bool], g: z3.BoolRef, what: str) -> z3.BoolRef:
        """A result computed now by the runtime's own operator (an error where it fails)."""
        try:
            return TRUE if f() else FALSE
        except Fault as fault:
            self.ctx.error(g, f"{what} in {self.where}: {fault}")
            return FALSE

    def call(self, node: Call, g: z3.BoolRef) -> SymVal:
        if node.func == "any_of":
            choice = self.ctx.choice(len(node.args), g, f"any_of in {self.where}")
            values = [self.value(arg, and_(g, choice.is_(i))) for i, arg in enumerate(node.args)]
            result = values[-1]
            for i in range(len(values) - 2, -1, -1):
                result = merge(choice.is_(i), values[i], result)
            return result
        if node.func in ("min", "max", "abs") and not node.symbolic:
            args = [self.value(arg, g) for arg in node.args]
            numbers: list[z3.ArithRef] = []
            for arg in args:
                if not isinstance(arg, (SNum, SBool)):
                    self.ctx.error(g, f"'{node.func}' of text in {self.where}")
                    return SNum(z3.IntVal(0), True)
                numbers.append(as_num(arg).t)
            if node.func == "abs":
                x = numbers[0]
                return SNum(ite_int(x < 0, -x, x), True)
            result_t = numbers[0]
            for x in numbers[1:]:
                if node.func == "min":
                    result_t = ite_int(x < result_t, x, result_t)
                else:
                    result_t = ite_int(result_t < x, x, result_t)
            return SNum(result_t, True)
        value = self.ctx.call(node, g)
        if value is None:
            raise Unsupported(f"the function '{node.func}' in {self.where}")
        return value

    # --- casts ----------------------------------------------------------------------

    def to_bool(self, value: SymVal, g: z3.BoolRef, what: str, logical: bool = False) -> z3.BoolRef:
        """``Any::cast<bool>`` (and the operand check of ``&&``/``||``)."""
        if isinstance(value, SBool):
            return value.t
        if isinstance(value, SNum):
            if value.double:
                return value.t != 0
            self.ctx.error(and_(g, value.t != 0, value.t != 1),
                           f"{what} in {self.where} is an integer other than 0 and 1")
            return value.t == 1
        self.ctx.error(g, f"{what} in {self.where} is text, not a boolean")
        return FALSE

    def condition_true(self, value: SymVal, g: z3.BoolRef) -> z3.BoolRef:
        """The test of ``?:`` (a cast to double)."""
        if isinstance(value, SBool):
            return value.t
        if isinstance(value, SNum):
            return value.t != 0
        if isinstance(value, SStr):
            text = value.text
            return self.static(lambda: is_condition_true(text), g, "the condition of '?:'")
        return self.per_name(value, is_condition_true, g, "the condition of '?:'")

    # --- assignment -----------------------------------------------------------------

    def assign(self, node: Assign, g: z3.BoolRef) -> SymVal:
        key, op = node.target.key, node.op
        domain = self.ctx.domain(key)
        if domain is None:
            raise Unsupported(f"the assignment to '{key}' in {self.where}, which is not a declared world variable "
                              "or typed blackboard entry")
        value = self.value(node.value, g)
        if op not in (":=", "="):
            current = self.ctx.read(key)
            assert current is not None
            if op == "/=":
                raise Unsupported(f"'/=' in {self.where} (BT.CPP divides in doubles)")
            if not isinstance(current, (SNum, SBool)) or not isinstance(value, (SNum, SBool)):
                if isinstance(value, SStr) and isinstance(current, SEnum) and op == "+=":
                    raise Unsupported(f"text '+=' in {self.where}")
                self.ctx.error(g, f"'{op}' on text in {self.where}")
                return current
            x, y = as_num(current).t, as_num(value).t
            value = SNum(x + y if op == "+=" else x - y if op == "-=" else x * y, True)
        stored = self.convert(domain, key, value, g)
        if stored is not None:
            self.ctx.write(key, stored, g)
        result = self.ctx.read(key)
        assert result is not None
        return result

    def convert(self, domain: Domain, key: str, value: SymVal, g: z3.BoolRef) -> SymVal | None:
        """What ``convert_assigned`` stores in an entry of ``domain`` (None: nothing, an error)."""
        if domain.kind is Kind.BOOL:
            if isinstance(value, SBool):
                return value
            if isinstance(value, SNum):
                self.ctx.error(and_(g, value.t != 0, value.t != 1), f"assigning a number other than 0 or 1 to the "
                               f"boolean '{key}' in {self.where}")
                return SBool(value.t == 1)
            raise Unsupported(f"assigning text to the boolean entry '{key}' in {self.where} (BT.CPP makes it a double)")
        if domain.kind is Kind.INT:
            if isinstance(value, (SNum, SBool)):
                # the entry holds any integer during the tick; System checks its domain after the tick
                return SNum(as_num(value).t)
            raise Unsupported(f"assigning text to the integer entry '{key}' in {self.where} (BT.CPP makes it a double)")
        names = domain.names
        if isinstance(value, SStr):
            if value.text in names:
                return SEnum(names, z3.IntVal(names.index(value.text)))
            self.ctx.error(g, f"the value '{value.text}' outside {domain} assigned to '{key}' in {self.where}")
            return None
        if isinstance(value, SEnum):
            if value.names == names:
                return value
            current = self.ctx.read(key)
            assert isinstance(current, SEnum)
            term = current.t
            for i, name in enumerate(value.names):
                at = value.t == i
                if name in names:
                    term = ite_int(at, z3.IntVal(names.index(name)), term)
                else:
                    self.ctx.error(and_(g, at), f"the value '{name}' outside {domain} assigned to '{key}' in "
                                   f"{self.where}")
            return SEnum(names, term)
        self.ctx.error(g, f"assigning a number to the text entry '{key}' in {self.where}")
        return None


def _text_not(text: str) -> bool:
    from carve.model.expr.operators import logical_not
    return logical_not(text)


def _arith_compare(op: str, x: z3.ArithRef, y: z3.ArithRef) -> z3.BoolRef:
    xv, yv = int_value(x), int_value(y)
    if xv is not None and yv is not None:
        result = {"==": xv == yv, "!=": xv != yv, "<": xv < yv, ">": xv > yv, "<=": xv <= yv, ">=": xv >= yv}[op]
        return TRUE if result else FALSE
    if op == "==":
        return x == y
    if op == "!=":
        return not_(x == y)
    if op == "<":
        return x < y
    if op == ">":
        return x > y
    if op == "<=":
        return x <= y
    return x >= y


def _real_compare(op: str, x: z3.ArithRef, y: z3.ArithRef) -> z3.BoolRef:
    return _arith_compare(op, x, y)


__all__ = ["Unsupported", "SBool", "SNum", "SEnum", "SStr", "SymVal", "Translator", "Context", "merge", "as_num",
           "from_domain", "to_term", "constant", "concrete", "ite"]
