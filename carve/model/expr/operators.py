"""What each operator does to values, as BT.CPP 4.10's ``operators.hpp`` evaluates them.

- Arithmetic ``+ - * /`` on two numbers always yields a double (``5 / 2`` is 2.5,
  ``1 + 2`` is 3.0, division by zero gives inf/nan). ``+`` on two texts concatenates;
  any other mix of text and number is "Operation not permitted".
- ``..`` concatenates when at least one side is text (numbers are printed with
  ``std::to_string``); two numbers give BT.CPP's uninitialized value, an error here.
- ``& | ^`` cast both numbers to int64 (a fractional double is an error) and yield a
  double. ``~x`` truncates ``x`` to int64 and yields a double; ``-x`` yields a double.
- ``&&`` and ``||`` evaluate both sides (no short-circuit), cast each to bool (an
  integer must be 0 or 1) and yield a bool (BT.CPP: the double 1.0 or 0.0).
- ``!`` on a number is ``x == 0``; on text only ``true True TRUE 1`` and
  ``false False FALSE 0`` are accepted.
- Comparisons: numbers compare as doubles, ``==``/``!=`` within float epsilon; texts
  compare lexicographically; text against a number is converted with
  ``StringToDouble`` (``'3' == 3`` holds, ``'abc' == 3`` is an error).

Where BT.CPP yields the double 1.0/0.0 (comparisons, logic, ``!``, ``true``), carve
yields a bool; the only visible difference is text concatenation (``'x' .. (1 < 2)``
is ``x1.000000`` in BT.CPP and ``x1`` here).
"""

from __future__ import annotations

import math
import operator
from typing import TYPE_CHECKING, Callable, Sequence

from carve.model.expr.ast import AssignOp, BinaryOp, CompareOp, LogicalOp, UnaryOp
from carve.model.expr.errors import Fault
from carve.model.expr.functions import FunctionSpec
from carve.model.expr.values import FLT_EPSILON, EnumLookup, Value, describe, string_to_double, to_bool, to_int64, \
    to_text

if TYPE_CHECKING:
    from carve.model.expr.environment import Environment

Number = bool | int | float


def _kind(value: Value) -> str:
    return f"text {describe(value)}" if isinstance(value, str) else f"number {describe(value)}"


def _not_permitted(op: str, a: Value, b: Value) -> Fault:
    return Fault(f"operator '{op}' is not permitted between {_kind(a)} and {_kind(b)}")


def _numbers(op: str, a: Value, b: Value) -> tuple[Number, Number]:
    if isinstance(a, str) or isinstance(b, str):
        raise _not_permitted(op, a, b)
    return a, b


# --- unary ---------------------------------------------------------------------------

def negate(value: Value) -> float:
    if isinstance(value, str):
        raise Fault(f"operator '-' cannot be applied to text {describe(value)}")
    return -float(value)


def complement(value: Value) -> float:
    if isinstance(value, str):
        raise Fault(f"operator '~' cannot be applied to text {describe(value)}")
    number = float(value)
    if not -2.0 ** 63 <= number < 2.0 ** 63:
        raise Fault(f"the number {value!r} is out of range for '~'")
    return float(~int(number))


_TRUE_TEXT = frozenset({"true", "True", "TRUE", "1"})
_FALSE_TEXT = frozenset({"false", "False", "FALSE", "0"})


def logical_not(value: Value) -> bool:
    if isinstance(value, str):
        if value in _TRUE_TEXT:
            return False
        if value in _FALSE_TEXT:
            return True
        raise Fault(f"operator '!' cannot be applied to text {describe(value)}")
    return float(value) == 0.0


UNARY: dict[UnaryOp, Callable[[Value], Value]] = {"-": negate, "~": complement, "!": logical_not}


# --- binary --------------------------------------------------------------------------

def add(a: Value, b: Value) -> Value:
    if a.__class__ is not str and b.__class__ is not str:
        return float(a) + float(b)
    if isinstance(a, str) and isinstance(b, str):
        return a + b
    raise _not_permitted("+", a, b)


def subtract(a: Value, b: Value) -> float:
    if a.__class__ is not str and b.__class__ is not str:
        return float(a) - float(b)
    raise _not_permitted("-", a, b)


def multiply(a: Value, b: Value) -> float:
    if a.__class__ is not str and b.__class__ is not str:
        return float(a) * float(b)
    raise _not_permitted("*", a, b)


def divide(a: Value, b: Value) -> float:
    if a.__class__ is not str and b.__class__ is not str:
        return ieee_divide(float(a), float(b))
    raise _not_permitted("/", a, b)


def ieee_divide(x: float, y: float) -> float:
    """``x / y`` as C++ doubles: division by zero is inf or nan, not an exception."""
    if y != 0.0:
        return x / y
    if x == 0.0 or math.isnan(x):
        return math.nan
    return math.copysign(math.inf, x) * math.copysign(1.0, y)


def concat(a: Value, b: Value) -> str:
    if not isinstance(a, str) and not isinstance(b, str):
        raise Fault(f"operator '..' needs text on one side, found {_kind(a)} and {_kind(b)}")
    return to_text(a) + to_text(b)


def _bitwise(op: str, a: Value, b: Value) -> tuple[int, int]:
    x, y = _numbers(op, a, b)
    try:
        return to_int64(x), to_int64(y)
    except Fault:
        raise Fault(f"operator '{op}' needs integers, found {_kind(a)} and {_kind(b)}") from None


def bit_and(a: Value, b: Value) -> float:
    x, y = _bitwise("&", a, b)
    return float(x & y)


def bit_or(a: Value, b: Value) -> float:
    x, y = _bitwise("|", a, b)
    return float(x | y)


def bit_xor(a: Value, b: Value) -> float:
    x, y = _bitwise("^", a, b)
    return float(x ^ y)


BINARY: dict[BinaryOp, Callable[[Value, Value], Value]] = {
    "+": add, "-": subtract, "*": multiply, "/": divide, "..": concat, "&": bit_and, "|": bit_or, "^": bit_xor,
}


# --- logical -------------------------------------------------------------------------

def _bools(op: str, a: Value, b: Value) -> tuple[bool, bool]:
    x, y = _numbers(op, a, b)
    try:
        return to_bool(x), to_bool(y)
    except Fault:
        raise Fault(f"operator '{op}' needs booleans, found {_kind(a)} and {_kind(b)}") from None


def logical_and(a: Value, b: Value) -> bool:
    if a.__class__ is bool and b.__class__ is bool:
        return bool(a and b)
    x, y = _bools("&&", a, b)
    return x and y


def logical_or(a: Value, b: Value) -> bool:
    if a.__class__ is bool and b.__class__ is bool:
        return bool(a or b)
    x, y = _bools("||", a, b)
    return x or y


LOGICAL: dict[LogicalOp, Callable[[Value, Value], bool]] = {"&&": logical_and, "||": logical_or}


# --- comparison ----------------------------------------------------------------------

def _comparable(op: str, a: Value, b: Value, enums: EnumLookup) -> tuple[float, float] | tuple[str, str]:
    a_text, b_text = isinstance(a, str), isinstance(b, str)
    if not a_text and not b_text:
        return float(a), float(b)
    if a_text and b_text:
        return str(a), str(b)
    try:
        if isinstance(a, str):
            return string_to_double(a, enums), float(b)
        return float(a), string_to_double(str(b), enums)
    except Fault:
        raise Fault(f"cannot compare {_kind(a)} with {_kind(b)} using '{op}'") from None


def _same(x: float | str, y: float | str) -> bool:
    if isinstance(x, float) and isinstance(y, float):
        return abs(x - y) <= FLT_EPSILON
    return x == y


def _close(x: float, y: float) -> bool:
    return abs(x - y) <= FLT_EPSILON


def _apart(x: float, y: float) -> bool:
    return not abs(x - y) <= FLT_EPSILON


def equal(a: Value, b: Value, enums: EnumLookup) -> bool:
    x, y = _comparable("==", a, b, enums)
    return _same(x, y)


def not_equal(a: Value, b: Value, enums: EnumLookup) -> bool:
    x, y = _comparable("!=", a, b, enums)
    return not _same(x, y)


def less(a: Value, b: Value, enums: EnumLookup) -> bool:
    x, y = _comparable("<", a, b, enums)
    return x < y  # type: ignore[operator]


def greater(a: Value, b: Value, enums: EnumLookup) -> bool:
    x, y = _comparable(">", a, b, enums)
    return x > y  # type: ignore[operator]


def less_equal(a: Value, b: Value, enums: EnumLookup) -> bool:
    x, y = _comparable("<=", a, b, enums)
    return x <= y  # type: ignore[operator]


def greater_equal(a: Value, b: Value, enums: EnumLookup) -> bool:
    x, y = _comparable(">=", a, b, enums)
    return x >= y  # type: ignore[operator]


COMPARE: dict[CompareOp, Callable[[Value, Value, EnumLookup], bool]] = {
    "==": equal, "!=": not_equal, "<": less, ">": greater, "<=": less_equal, ">=": greater_equal,
}
NUMERIC_COMPARE: dict[CompareOp, Callable[[float, float], bool]] = {
    "==": _close, "!=": _apart, "<": operator.lt, ">": operator.gt, "<=": operator.le, ">=": operator.ge,
}
"""The comparisons of two doubles, for callers that checked both sides are numbers."""


# --- compound assignment -------------------------------------------------------------

def compound(op: str, current: Value, value: Value) -> Value:
    """The new value of an entry after ``+= -= *= /=`` (before conversion to its type)."""
    if isinstance(value, str):
        if op != "+=":
            raise Fault(f"operator '{op}' cannot be used with text")
        if not isinstance(current, str):
            raise Fault(f"'+=' with text cannot be stored in an entry holding the number {describe(current)}")
        return current + value
    if isinstance(current, str):
        raise Fault(f"operator '{op}' needs a numeric entry, found text {describe(current)}")
    x, y = float(current), float(value)
    if op == "+=":
        return x + y
    if op == "-=":
        return x - y
    if op == "*=":
        return x * y
    return ieee_divide(x, y)


# --- blackboard access ---------------------------------------------------------------

def not_set(key: str) -> Fault:
    return Fault(f"the blackboard entry '{key}' is not set")


def read(env: Environment, key: str) -> Value:
    """A name's value: BT.CPP looks in the enum table before the blackboard."""
    enum_value = env.enum_value(key)
    if enum_value is not None:
        return float(enum_value)  # BT.CPP stores enum values as doubles
    try:
        return env.get(key)
    except KeyError:
        raise not_set(key) from None


def missing(op: AssignOp, key: str) -> Fault:
    if op == "=":
        return Fault(f"the blackboard entry '{key}' does not exist; use ':=' to create it")
    return Fault(f"the blackboard entry '{key}' does not exist, so '{op}' cannot update it")


def cannot_store(key: str, value: Value, reason: Exception) -> Fault:
    return Fault(f"cannot store {describe(value)} in '{key}': {reason}")


def assign(env: Environment, op: AssignOp, key: str, value: Value) -> Value:
    """Run ``key op value``; the result is what the entry holds afterwards.

    ``:=`` creates a missing entry, every other operator requires it to exist. The
    entry keeps its type: the environment converts what is stored.
    """
    if op not in (":=", "="):
        try:
            current = env.get(key)
        except KeyError:
            raise missing(op, key) from None
        value = compound(op, current, value)
    try:
        env.set(key, value, op == ":=")
    except KeyError:
        raise missing(op, key) from None
    except ValueError as exc:
        raise cannot_store(key, value, exc) from None
    return env.get(key)


def apply(spec: FunctionSpec, env: Environment, args: Sequence[Value]) -> Value:
    if spec.implementation is None:
        raise Fault(f"function '{spec.name}' has no value at run time; it only has a meaning in verification")
    return spec.implementation(env, args)
