"""carve's function calls: an open registry, with ``min``, ``max`` and ``abs`` built in.

Calls are a carve extension for contract guards, effects and property formulas; BT.CPP
scripts never contain them. A :class:`FunctionSpec` says how many arguments a function
takes, how its result type follows from the argument types, and how to compute it.
A function without an implementation (e.g. ``any_of``, a nondeterministic choice) can
be type-checked and verified but not evaluated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Iterable, Iterator, Sequence

from carve.model.expr.errors import Fault
from carve.model.expr.values import Value, ValueType, describe

if TYPE_CHECKING:
    from carve.model.expr.environment import Environment


class TypeMismatch(Exception):
    """Raised by a result rule when the argument types do not fit."""


ResultRule = Callable[[Sequence[ValueType]], ValueType]
Implementation = Callable[["Environment", Sequence[Value]], Value]


@dataclass(frozen=True, slots=True)
class FunctionSpec:
    """``max_args=None`` means any number from ``min_args`` on. With ``symbolic`` the
    arguments must be bare names; the implementation receives them as text."""

    name: str
    min_args: int
    max_args: int | None
    result: ResultRule
    implementation: Implementation | None = None
    symbolic: bool = False

    def accepts(self, count: int) -> bool:
        return count >= self.min_args and (self.max_args is None or count <= self.max_args)

    def arity(self) -> str:
        if self.max_args == self.min_args:
            return f"{self.min_args} argument{'s' if self.min_args != 1 else ''}"
        if self.max_args is None:
            return f"at least {self.min_args} arguments"
        return f"{self.min_args} to {self.max_args} arguments"


@dataclass(frozen=True, slots=True, eq=False)
class FunctionRegistry:
    """An immutable set of functions; :meth:`with_functions` makes an extended copy."""

    specs: dict[str, FunctionSpec] = field(default_factory=dict)

    def with_functions(self, *specs: FunctionSpec) -> FunctionRegistry:
        return FunctionRegistry({**self.specs, **{spec.name: spec for spec in specs}})

    def get(self, name: str) -> FunctionSpec | None:
        return self.specs.get(name)

    def __iter__(self) -> Iterator[str]:
        return iter(self.specs)


def numeric_result(arg_types: Sequence[ValueType]) -> ValueType:
    """All arguments numeric; the result is a double."""
    for arg in arg_types:
        if arg is ValueType.STRING:
            raise TypeMismatch("expects numbers, found text")
    return ValueType.DOUBLE


def common_type(types: Iterable[ValueType]) -> ValueType:
    """The type covering all ``types``: equal types stay, numbers widen to double.

    Also a result rule, e.g. for ``any_of``."""
    distinct = set(types)
    if len(distinct) == 1:
        return distinct.pop()
    if distinct and all(t.numeric for t in distinct):
        return ValueType.DOUBLE
    return ValueType.ANY


def _numbers(name: str, args: Sequence[Value]) -> list[float]:
    for arg in args:
        if isinstance(arg, str):
            raise Fault(f"function '{name}' expects numbers, found text {describe(arg)}")
    return [float(arg) for arg in args]


def _min(_env: Environment, args: Sequence[Value]) -> Value:
    first, *rest = _numbers("min", args)
    for x in rest:  # std::min: the left one unless the right one is smaller
        first = x if x < first else first
    return first


def _max(_env: Environment, args: Sequence[Value]) -> Value:
    first, *rest = _numbers("max", args)
    for x in rest:
        first = x if first < x else first
    return first


def _abs(_env: Environment, args: Sequence[Value]) -> Value:
    return abs(_numbers("abs", args)[0])


BUILTIN_FUNCTIONS = FunctionRegistry().with_functions(
    FunctionSpec("min", 2, None, numeric_result, _min),
    FunctionSpec("max", 2, None, numeric_result, _max),
    FunctionSpec("abs", 1, 1, numeric_result, _abs),
)
