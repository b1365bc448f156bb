"""The fuzzer's own reading of contract guards, effects and property formulas.

Written from the docstrings of :mod:`carve.model.contracts`, :mod:`carve.model.world`
and :mod:`carve.model.properties`, not from :mod:`carve.check.system`: a name is a world
variable, a typed blackboard entry (by name), an enum value (its name), else an entry of
the root blackboard; ``root`` and ``tick`` and the node observables read the state a
formula is evaluated in (:class:`Snapshot`). Only the expression language itself (parser
and compiled closures) is shared with carve.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, MutableMapping, Sequence

from carve.model.expr import (BUILTIN_FUNCTIONS, Compiled, Expr, FunctionRegistry, FunctionSpec, ScriptError,
                              common_type, compile_expression, to_bool)
from carve.model.expr.environment import Environment
from carve.model.expr.errors import Fault
from carve.model.observables import NODE_OBSERVABLES, ROOT, STATUS_VALUES, TICK
from carve.model.world import Domain, Kind, Variable
from carve.runtime.state import Value
from carve.runtime.status import IDLE, RUNNING


class NotEvaluable(Exception):
    """An expression the fuzzer cannot evaluate here (an unset entry, a type error)."""


class OutOfDomain(Exception):
    """A value written to a variable lies outside its domain (carve rejects such systems)."""


@dataclass(frozen=True)
class Snapshot:
    """What a property formula may observe after a root tick (tick 0: before any tick)."""

    tick: int
    root: int
    returned: Mapping[int, int]  # uid -> the last status it returned in this tick
    ticked: frozenset[int]  # its own tick ran in this tick (no pre-condition decided it)
    halted: frozenset[int]  # halted while RUNNING in this tick
    started: frozenset[int]  # ticked while IDLE in this tick
    succeeded: frozenset[int]  # returned SUCCESS at least once in this tick
    skipped: frozenset[int]  # returned SKIPPED at least once in this tick
    statuses: tuple[int, ...]  # stored statuses after the tick, by uid
    world: Mapping[str, Value]
    board: Mapping[str, Value]  # by storage key
    violations: tuple[int, ...]  # leaves started while their `requires` was false
    conflicts: tuple[tuple[str, int, int], ...]  # (resource, uid, uid) held by two RUNNING leaves

    def observe(self, name: str, uid: int) -> Value:
        if name == "status":
            last = self.returned.get(uid)
            if last is not None:
                return last
            return RUNNING if self.statuses[uid] == RUNNING else IDLE
        if name == "ticked":
            return uid in self.ticked
        if name == "skipped":
            return uid in self.skipped
        if name == "halted":
            return uid in self.halted
        if name == "running":
            return self.statuses[uid] == RUNNING
        if name == "started":
            return uid in self.started
        raise KeyError(name)


class Names:
    """How names resolve in a system: its variables, enum members and blackboard keys."""

    def __init__(self, variables: Sequence[Variable], board_key: Callable[[str], str], enums: Mapping[str, int]) -> None:
        self.variables = {v.name: v for v in variables}
        self.board_keys = {v.name: board_key(v.name) for v in variables if v.blackboard}
        self.enum_members = frozenset(name for v in variables if v.domain.kind is Kind.ENUM for name in v.domain.names)
        self.enums = dict(enums) | STATUS_VALUES
        self.board_key = board_key


class ScopeEnv:
    """A read-only environment over the world and the blackboard (and a snapshot for formulas)."""

    __slots__ = ("names", "world", "board", "snapshot", "picker")

    def __init__(self, names: Names, world: Mapping[str, Value], board: Mapping[str, Value],
                 snapshot: Snapshot | None = None, picker: Callable[[Sequence[Value]], Value] | None = None) -> None:
        self.names = names
        self.world = world
        self.board = board
        self.snapshot = snapshot
        self.picker = picker

    def get(self, key: str) -> Value:
        snapshot = self.snapshot
        if snapshot is not None:
            if key == ROOT:
                return snapshot.root
            if key == TICK:
                return snapshot.tick
        if key in self.world:
            return self.world[key]
        storage = self.names.board_keys.get(key)
        if storage is not None:
            return self.board[storage]
        if key in self.names.enum_members:
            return key
        return self.board[self.names.board_key(key)]

    def set(self, key: str, value: Value, create: bool) -> None:
        raise ValueError("contracts and properties do not assign")

    def enum_value(self, name: str) -> int | None:
        return self.names.enums.get(name)


def _scope(env: Environment) -> ScopeEnv:
    assert isinstance(env, ScopeEnv)
    return env


def _any_of(env: Environment, args: Sequence[Value]) -> Value:
    picker = _scope(env).picker
    if picker is None:
        raise Fault("any_of(...) is only a choice in an assigned value")
    return picker(args)


def _observable(name: str) -> Callable[[Environment, Sequence[Value]], Value]:
    def observe(env: Environment, args: Sequence[Value]) -> Value:
        snapshot = _scope(env).snapshot
        if snapshot is None:
            raise Fault(f"{name}(...) is only defined in property formulas")
        return snapshot.observe(name, int(str(args[0])))
    return observe


FUNCTIONS: FunctionRegistry = BUILTIN_FUNCTIONS.with_functions(
    FunctionSpec("any_of", 1, None, common_type, _any_of),
    *(FunctionSpec(spec.name, spec.min_args, spec.max_args, spec.result, _observable(spec.name), symbolic=True)
      for spec in NODE_OBSERVABLES))


class Evaluator:
    """Compiles each expression once and evaluates it in a :class:`ScopeEnv`."""

    def __init__(self) -> None:
        self._compiled: dict[int, tuple[Expr, Compiled]] = {}

    def value(self, expr: Expr, env: ScopeEnv) -> Value:
        entry = self._compiled.get(id(expr))
        if entry is None or entry[0] is not expr:
            entry = (expr, compile_expression(expr, functions=FUNCTIONS))
            self._compiled[id(expr)] = entry
        try:
            return entry[1](env)
        except (ScriptError, Fault, KeyError) as error:
            raise NotEvaluable(str(error)) from None

    def truth(self, expr: Expr, env: ScopeEnv) -> bool:
        value = self.value(expr, env)
        if isinstance(value, bool):
            return value
        try:
            return to_bool(value)
        except Fault as fault:
            raise NotEvaluable(str(fault)) from None


def coerce(domain: Domain, value: Value) -> Value:
    """The value of ``domain`` equal to ``value`` (numbers of the right kind); OutOfDomain if none."""
    if domain.kind is Kind.BOOL:
        if isinstance(value, bool):
            return value
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        if value in ("true", "false"):
            return value == "true"
    elif domain.kind is Kind.ENUM:
        if isinstance(value, str) and value in domain.names:
            return value
    elif not isinstance(value, bool):
        number: int | None = None
        if isinstance(value, int):
            number = value
        elif isinstance(value, float) and value.is_integer():
            number = int(value)
        elif isinstance(value, str):
            try:
                number = int(value.strip())
            except ValueError:
                number = None
        if number is not None and domain.min <= number <= domain.max:
            return number
    raise OutOfDomain(f"{value!r} is outside {domain}")


def assign_into(names: Names, target: str, value: Value, world: MutableMapping[str, Value],
                board: MutableMapping[str, Value]) -> None:
    """Store an effect's value: a world variable, or a typed blackboard entry."""
    variable = names.variables.get(target)
    if variable is None:
        raise NotEvaluable(f"'{target}' is not a variable")
    coerced = coerce(variable.domain, value)
    if variable.blackboard:
        board[names.board_keys[target]] = coerced
    else:
        world[target] = coerced
