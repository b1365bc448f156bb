"""Where scripts read and write blackboard entries and look up enum names."""

from __future__ import annotations

from typing import Mapping, MutableMapping, Protocol

from carve.model.expr.values import Value, convert_assigned


class Environment(Protocol):
    """A blackboard scope as a script sees it.

    ``get`` raises ``KeyError`` for a missing (or never written) entry. ``set`` raises
    ``KeyError`` when ``create`` is false and the entry does not exist, and
    ``ValueError`` when the value cannot be converted to the entry's type.
    ``enum_value`` is the value of a registered enum name, or None.
    """

    def get(self, key: str) -> Value: ...

    def set(self, key: str, value: Value, create: bool) -> None: ...

    def enum_value(self, name: str) -> int | None: ...


class MappingEnvironment:
    """An environment over a mutable mapping (changed in place), for tests and tools.

    An entry's type is the type of the value it holds; assignments convert to it as
    BT.CPP does (:func:`~carve.model.expr.values.convert_assigned`).
    """

    __slots__ = ("values", "enums")

    def __init__(self, values: MutableMapping[str, Value] | None = None,
                 enums: Mapping[str, int] | None = None) -> None:
        self.values: MutableMapping[str, Value] = {} if values is None else values
        self.enums: Mapping[str, int] = {} if enums is None else enums

    def get(self, key: str) -> Value:
        return self.values[key]

    def set(self, key: str, value: Value, create: bool) -> None:
        values = self.values
        if key in values:
            current = values[key]
            values[key] = value if current.__class__ is value.__class__ else \
                convert_assigned(current, value, self.enum_value)
        elif create:
            self.values[key] = value
        else:
            raise KeyError(key)

    def enum_value(self, name: str) -> int | None:
        return self.enums.get(name)
