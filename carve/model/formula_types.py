"""carve's types of property formulas, checked when a properties file is loaded.

BT.CPP's typing (:func:`~carve.model.expr.infer_type`, which the
:class:`~carve.model.contracts_yaml.ExpressionScope` of a properties file runs first)
converts freely: a bool is a number, an enum value is a double. A property formula is
about the world and the tree, whose values have carve's types, and a formula that mixes
them is a mistake that would yield a made-up verdict (``bottle_held == 3`` is never
true) or fail inside an engine. So on top of BT.CPP's typing a formula is checked with
these types:

- *bool*: a bool variable, ``true``/``false``, ``ticked/halted/running/started/skipped(n)``,
  a comparison, ``&& || !``;
- *int* / *number*: an int variable (with its range), ``tick``, a number literal,
  arithmetic ``+ - * / & | ^ ~`` and ``min max abs`` of numbers;
- *enum*: an enum variable (with its values) or one of its value names;
- *status*: ``root``, ``status(n)`` and the names IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED.

Rules: the formula, the operands of ``&& || !`` and a ``?:`` condition are bools;
arithmetic takes numbers; ``== !=`` compare two bools, two numbers, two statuses, or an
enum with an enum sharing a value (a name that is not among the values of the enum it is
compared with is an error listing them); ``< <= > >=`` order numbers only; both branches
of ``?:`` have one type. Every error points at the offending operand in the YAML file.
"""

from __future__ import annotations

from dataclasses import dataclass

from carve.errors import CarveError
from carve.model.contracts_yaml import ExprText
from carve.model.expr import (Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical, Name,
                              StringLiteral, Ternary, Unary)
from carve.model.observables import OBSERVABLE_NAMES, ROOT, STATUS_VALUES, TICK
from carve.model.world import Kind, World

BOOL, NUMBER, ENUM, STATUS, TEXT = "bool", "number", "enum", "status", "text"
_STATUSES = tuple(STATUS_VALUES)
_ORDERING = ("<", "<=", ">", ">=")
_CONDITION = "a condition, such as bottle_held, tick > 3 or status(n) == SUCCESS"


@dataclass(frozen=True, slots=True)
class FormulaType:
    """The carve type of a (sub-)formula: ``kind`` one of bool, number, enum, status, text.

    ``integer``: a number that is an int (``low``..``high`` when it is a variable's);
    ``names``: an enum's values (a value name alone is an enum of that one name);
    ``constant``: a name or literal, not a variable.
    """

    kind: str
    integer: bool = False
    names: tuple[str, ...] = ()
    constant: bool = False
    low: int | None = None
    high: int | None = None

    def __str__(self) -> str:
        if self.kind == NUMBER and self.low is not None:
            return f"an int from {self.low} to {self.high}"
        if self.kind == NUMBER:
            return "an int" if self.integer else "a number"
        if self.kind == ENUM and self.constant:
            return "an enum value"
        if self.kind == ENUM:
            return "an enum of " + ", ".join(self.names)
        if self.kind == STATUS:
            return "a status name" if self.constant else "a status"
        return "text" if self.kind == TEXT else f"a {self.kind}"


_BOOL = FormulaType(BOOL)
_INT = FormulaType(NUMBER, integer=True)
_DOUBLE = FormulaType(NUMBER)


def check_formula(expr: Expr, text: ExprText, world: World, what: str) -> FormulaType:
    """Check a parsed property formula (a bool) with carve's types over ``world``.

    ``expr`` was parsed from ``text`` and passed BT.CPP's typing; its observables still
    name their node as written. Raises :class:`CarveError` at the offending operand.
    """
    typer = _Typer(text, world)
    found = typer.type(expr)
    if found.kind != BOOL:
        raise text.error(f"{what} must be a condition (true or false), found {typer.show(expr, found)}",
                         expr.span[0], expected=_CONDITION)
    return found


class _Typer:
    def __init__(self, text: ExprText, world: World) -> None:
        self.text = text
        self.variables = {variable.name: variable.domain for variable in world.variables}
        self.enum_values = frozenset(name for domain in self.variables.values() for name in domain.names)

    # --- messages -----------------------------------------------------------------------

    def show(self, expr: Expr, found: FormulaType) -> str:
        """``'bottle_held' (a bool)``: the operand as written, and its type."""
        start, end = expr.span
        written = " ".join(self.text.text[start:end].split()) if end > start else ""
        if isinstance(expr, Name) and expr.key in self.variables:
            return f"the variable '{written}' ({found})"
        return f"'{written}' ({found})" if written else str(found)

    def fail(self, message: str, at: Expr, *, expected: str | None = None,
             choices: tuple[str, ...] | None = None, found: str | None = None) -> CarveError:
        return self.text.error(message, at.span[0], expected=expected, choices=choices, found=found)

    @staticmethod
    def expecting(found: FormulaType) -> str:
        """What ``found`` may be compared with."""
        if found.kind == BOOL:
            return "true, false or another condition"
        if found.kind == NUMBER:
            return "a number, an int variable or tick"
        if found.kind == ENUM:
            return "one of its values"
        if found.kind == STATUS:
            return "a status name, root or status(n)"
        return "text"

    # --- types --------------------------------------------------------------------------

    def type(self, node: Expr) -> FormulaType:
        match node:
            case BoolLiteral():
                return FormulaType(BOOL, constant=True)
            case IntLiteral():
                return FormulaType(NUMBER, integer=True, constant=True)
            case FloatLiteral():
                return FormulaType(NUMBER, constant=True)
            case StringLiteral():
                return FormulaType(TEXT, constant=True)
            case Name(key=key):
                return self.name(key)
            case Unary(op=op, operand=operand):
                found = self.type(operand)
                if op == "!":
                    self.need(BOOL, operand, found, "operator '!' needs a condition", _CONDITION)
                    return _BOOL
                self.need(NUMBER, operand, found, f"operator '{op}' needs a number", "a number, an int variable "
                                                                                     "or tick")
                return _INT if found.integer else _DOUBLE
            case Binary(op=op, left=left, right=right):
                return self.binary(op, left, right)
            case Logical(op=op, left=left, right=right):
                for operand in (left, right):
                    self.need(BOOL, operand, self.type(operand), f"operator '{op}' needs conditions on both sides",
                              _CONDITION)
                return _BOOL
            case Compare():
                return self.compare(node)
            case Ternary(condition=condition, then=then, otherwise=otherwise):
                self.need(BOOL, condition, self.type(condition), "the condition of '?:' must be a condition",
                          _CONDITION)
                return self.join(then, self.type(then), otherwise, self.type(otherwise))
            case Call(func=func, args=args):
                return self.call(func, args)
        return FormulaType(TEXT)  # assignments cannot be parsed in a formula

    def name(self, key: str) -> FormulaType:
        domain = self.variables.get(key)
        if domain is not None:
            if domain.kind is Kind.BOOL:
                return _BOOL
            if domain.kind is Kind.INT:
                return FormulaType(NUMBER, integer=True, low=domain.min, high=domain.max)
            return FormulaType(ENUM, names=domain.names)
        if key == ROOT:
            return FormulaType(STATUS, names=_STATUSES)
        if key == TICK:
            return _INT
        if key in STATUS_VALUES:
            return FormulaType(STATUS, names=(key,), constant=True)
        return FormulaType(ENUM, names=(key,), constant=True)  # an enum value (unknown names were refused)

    def need(self, kind: str, operand: Expr, found: FormulaType, message: str, expected: str) -> None:
        if found.kind != kind:
            raise self.fail(f"{message}, found {self.show(operand, found)}", operand, expected=expected)

    def binary(self, op: str, left: Expr, right: Expr) -> FormulaType:
        types = (self.type(left), self.type(right))
        if op == "..":
            return FormulaType(TEXT)
        for operand, found in zip((left, right), types):
            self.need(NUMBER, operand, found, f"operator '{op}' needs numbers", "a number, an int variable or tick")
        integer = all(t.integer for t in types) and op != "/"
        return _INT if integer else _DOUBLE

    def call(self, func: str, args: tuple[Expr, ...]) -> FormulaType:
        if func == "status":
            return FormulaType(STATUS, names=_STATUSES)
        if func in OBSERVABLE_NAMES:
            return _BOOL
        types = [self.type(arg) for arg in args]
        for arg, found in zip(args, types):
            self.need(NUMBER, arg, found, f"function '{func}' needs numbers", "a number, an int variable or tick")
        return _INT if all(t.integer for t in types) else _DOUBLE

    def compare(self, node: Compare) -> FormulaType:
        types = [self.type(operand) for operand in node.operands]
        for op, (left, right), (left_type, right_type) in zip(node.ops, zip(node.operands, node.operands[1:]),
                                                              zip(types, types[1:])):
            self.comparable(left, left_type, right, right_type)
            if op in _ORDERING:
                for operand, found in ((left, left_type), (right, right_type)):
                    if found.kind != NUMBER:
                        raise self.fail(f"operator '{op}' orders numbers, found {self.show(operand, found)}", operand,
                                        expected="== or != to compare it" if found.kind != TEXT else "a number")
        return _BOOL

    def comparable(self, left: Expr, left_type: FormulaType, right: Expr, right_type: FormulaType) -> None:
        """Raise unless ``left == right`` compares values of one type."""
        if left_type.kind != right_type.kind:
            # point at the side that does not fit the other: the constant, else the right one
            flip = left_type.constant and not right_type.constant
            first, first_type, second, second_type = (right, right_type, left, left_type) if flip \
                else (left, left_type, right, right_type)
            choices = first_type.names if first_type.kind in (ENUM, STATUS) and not first_type.constant else None
            raise self.fail(f"{self.show(first, first_type)} is compared with {self.show(second, second_type)}",
                            second, expected=self.expecting(first_type), choices=choices)
        if left_type.kind not in (ENUM, STATUS) or (left_type.constant and right_type.constant):
            return  # two names are always equal or never, but of one type
        if left_type.constant or right_type.constant:
            named, name_type, subject, subject_type = (left, left_type, right, right_type) if left_type.constant \
                else (right, right_type, left, left_type)
            for name in name_type.names:  # a name, or the names of a '?:' of names
                if name not in subject_type.names:
                    raise self.fail(f"'{name}' is not a value of {self.show(subject, subject_type)}",
                                    self.named(named, name), found=name, choices=subject_type.names)
            return
        if set(left_type.names) & set(right_type.names):
            return
        raise self.fail(f"{self.show(left, left_type)} and {self.show(right, right_type)} have no value in common, "
                        "so they are never equal", right, expected="an enum with the same values")

    @staticmethod
    def named(expr: Expr, name: str) -> Expr:
        """Where ``name`` is written in ``expr`` (a name, or a branch of a '?:' of names)."""
        found = _Typer.find(expr, name)
        return found if found is not None else expr

    @staticmethod
    def find(expr: Expr, name: str) -> Expr | None:
        if isinstance(expr, Name):
            return expr if expr.key == name else None
        if isinstance(expr, Ternary):
            return _Typer.find(expr.then, name) or _Typer.find(expr.otherwise, name)
        return None

    def join(self, then: Expr, then_type: FormulaType, otherwise: Expr, otherwise_type: FormulaType) -> FormulaType:
        """The type of ``c ? then : otherwise``: both branches of one type."""
        if then_type.kind != otherwise_type.kind:
            raise self.fail(f"the branches of '?:' differ: {self.show(then, then_type)} and "
                            f"{self.show(otherwise, otherwise_type)}", otherwise,
                            expected=f"{self.expecting(then_type)}, as the first branch")
        if then_type.kind == NUMBER:
            return _INT if then_type.integer and otherwise_type.integer else _DOUBLE
        if then_type.kind in (ENUM, STATUS):
            names = tuple(dict.fromkeys((*then_type.names, *otherwise_type.names)))
            return FormulaType(then_type.kind, names=names, constant=then_type.constant and otherwise_type.constant)
        return FormulaType(then_type.kind)
