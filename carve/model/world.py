"""The world a tree acts in: typed variables and the environment's own updates.

World variables are what skills change and conditions observe ("the bottle is found",
"the robot is in the kitchen", "the right arm holds the bottle"). Their domains are
finite so that every engine can enumerate or encode them: ``bool``, ``enum`` (a list
of names) or ``int`` bounded by ``[min, max]``.

Between two root ticks the environment acts: each :class:`EnvironmentUpdate` whose
``when`` holds is applied (``always``) or may be applied (a nondeterministic choice,
``always: false``), in the order written; ``any_of(a, b, ...)`` in an assigned value is
a nondeterministic choice among values.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from carve.errors import SourceLocation
from carve.model.expr import Expr

Value = bool | int | str


class Kind(enum.Enum):
    BOOL = "bool"
    ENUM = "enum"
    INT = "int"


@dataclass(frozen=True, slots=True)
class Domain:
    """A finite set of values: bool, an enum's names, or the integers min..max."""

    kind: Kind
    names: tuple[str, ...] = ()  # ENUM
    min: int = 0  # INT, inclusive
    max: int = 1  # INT, inclusive

    def values(self) -> tuple[Value, ...]:
        if self.kind is Kind.BOOL:
            return (False, True)
        if self.kind is Kind.ENUM:
            return self.names
        return tuple(range(self.min, self.max + 1))

    def contains(self, value: object) -> bool:
        if self.kind is Kind.BOOL:
            return isinstance(value, bool)
        if self.kind is Kind.ENUM:
            return isinstance(value, str) and value in self.names
        return isinstance(value, int) and not isinstance(value, bool) and self.min <= value <= self.max

    def __str__(self) -> str:
        if self.kind is Kind.BOOL:
            return "bool"
        if self.kind is Kind.ENUM:
            return "enum {" + ", ".join(self.names) + "}"
        return f"int [{self.min}, {self.max}]"


@dataclass(frozen=True, slots=True)
class Variable:
    """A world variable or a typed blackboard entry, with its possible initial values."""

    name: str
    domain: Domain
    initial: tuple[Value, ...]  # "any of": one initial state per value
    location: SourceLocation
    blackboard: bool = False  # True for a root-blackboard entry of the tree
    description: str = ""


@dataclass(frozen=True, slots=True)
class Assignment:
    """``target := value``; ``value`` may contain ``any_of(...)`` choices."""

    target: str
    value: Expr
    location: SourceLocation


@dataclass(frozen=True, slots=True)
class EnvironmentUpdate:
    """An update the environment makes between root ticks."""

    name: str
    when: Expr | None  # None = always enabled
    assignments: tuple[Assignment, ...]
    always: bool  # True: applied whenever enabled; False: may or may not happen
    location: SourceLocation
    description: str = ""


@dataclass(frozen=True, slots=True)
class World:
    variables: tuple[Variable, ...]
    updates: tuple[EnvironmentUpdate, ...] = ()

    def variable(self, name: str) -> Variable | None:
        for variable in self.variables:
            if variable.name == name:
                return variable
        return None
