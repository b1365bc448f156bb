"""Script values and BT.CPP's conversions between them (``BT::Any`` casts).

carve's values are Python ``bool | int | float | str``: ``int`` stands for BT.CPP's
``int64_t`` (and every other integer type of a port), ``float`` for ``double``,
``bool`` for a ``bool`` entry. BT.CPP stores all of these as numbers, so a bool is a
number everywhere. The conversions below follow BT.CPP 4.10:

- number -> text (``..``, ``+=`` on text) is ``std::to_string``: integers in decimal,
  doubles with six decimals (``1.5`` -> ``"1.500000"``).
- text -> number is ``std::from_chars``: the longest numeric prefix, no leading blank
  or ``+`` (``"3abc"`` -> 3, ``"abc"`` fails). Comparisons first map ``"true"``/``"false"``
  and enum names (``StringToDouble``).
- number -> bool (``&&``, ``||`` and the result of a condition script): a double is
  true when non-zero, an integer must be 0 or 1 ("implicit casting to bool is not
  allowed"); text cannot be cast.
- double -> integer (bitwise operators, assigning to an integer entry) must be whole
  and inside int64.
"""

from __future__ import annotations

import enum
import re
from typing import Callable

from carve.model.expr.errors import Fault

Value = bool | int | float | str
EnumLookup = Callable[[str], "int | None"]

FLT_EPSILON = 1.1920928955078125e-07
"""BT.CPP compares doubles for (in)equality within ``numeric_limits<float>::epsilon()``."""

_INT64_MIN, _INT64_LIMIT = -(2 ** 63), 2 ** 63
_DOUBLE_PREFIX = re.compile(r"-?(?:inf(?:inity)?|nan(?:\([0-9A-Za-z_]*\))?|(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)",
                            re.IGNORECASE)


class ValueType(enum.Enum):
    """The static type of a script value; ANY is unknown (checked at run time)."""

    BOOL = "bool"
    INT = "int"
    DOUBLE = "double"
    STRING = "string"
    ANY = "any"

    @property
    def numeric(self) -> bool:
        return self in (ValueType.BOOL, ValueType.INT, ValueType.DOUBLE)


def describe(value: Value) -> str:
    """A value as shown in messages: text quoted as in a script."""
    return f"'{value}'" if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else repr(value)


def to_text(value: Value) -> str:
    """``Any::cast<std::string>``."""
    if isinstance(value, str):
        return value
    if isinstance(value, float):
        return "%f" % value
    return str(int(value))


def parse_double(text: str) -> float:
    """``Any::cast<double>`` of text: ``std::from_chars`` on the longest numeric prefix."""
    match = _DOUBLE_PREFIX.match(text)
    if match is None:
        raise Fault(f"the text {describe(text)} is not a number")
    return float(match.group().split("(", 1)[0])


def string_to_double(text: str, enums: EnumLookup) -> float:
    """BT.CPP's ``StringToDouble``: booleans and enum names first, then a number."""
    if text == "true":
        return 1.0
    if text == "false":
        return 0.0
    enum_value = enums(text)
    if enum_value is not None:
        return float(enum_value)
    return parse_double(text)


def to_bool(value: Value) -> bool:
    """``Any::cast<bool>``: how BT.CPP reads a condition script's result."""
    if isinstance(value, bool):
        return value
    if isinstance(value, float):
        return value != 0.0
    if isinstance(value, int):
        if value in (0, 1):
            return bool(value)
        raise Fault(f"the integer {value} is not a boolean (BT.CPP casts only 0 and 1 to bool)")
    raise Fault(f"the text {describe(value)} is not a boolean")


def to_int64(value: bool | int | float) -> int:
    """``Any::cast<int64_t>`` of a number."""
    if isinstance(value, float):
        if not (_INT64_MIN <= value < _INT64_LIMIT) or not value.is_integer():
            raise Fault(f"the number {value!r} is not a 64-bit integer")
        return int(value)
    return int(value)


def is_condition_true(value: Value) -> bool:
    """The test of ``?:``: BT.CPP casts the condition to double (text is parsed)."""
    if not isinstance(value, str):
        return float(value) != 0.0
    try:
        return parse_double(value) != 0.0
    except Fault:
        raise Fault(f"the condition of '?:' is the text {describe(value)}, which is not a number") from None


def convert_assigned(current: Value | None, value: Value, enums: EnumLookup) -> Value:
    """What ``=``/``:=`` stores in an entry holding ``current`` (None: new or empty).

    BT.CPP keeps the entry's type: text assigned to a numeric entry is read with
    ``StringToDouble`` (the entry becomes a double); a number assigned to a numeric
    entry is converted with the checks of ``Any::copyInto``; anything else must match.
    carve models an untyped entry by its current value's type.
    """
    if current is None or type(current) is type(value):
        return value
    if isinstance(current, str):
        raise Fault(f"cannot assign the number {describe(value)} to an entry holding text")
    if isinstance(value, str):
        return string_to_double(value, enums)
    if isinstance(current, float):
        if isinstance(value, int) and not isinstance(value, bool) and float(value) != value:
            raise Fault(f"the integer {value} loses precision as a double")
        return float(value)
    number = to_int64(value)
    if isinstance(current, bool):
        if number not in (0, 1):
            raise Fault(f"cannot assign {describe(value)} to a boolean entry")
        return bool(number)
    return number
