"""Contract and property expressions, evaluated on what a run observed.

An observed state is the world variables the observers reported, the tree's blackboard
and, for property formulas, the facts of the last tick (node observables, ``root``,
``tick``). Names are read as ``carve verify`` reads them: a world variable, else a typed
blackboard entry of the tree, else an enum member of a world variable (``kitchen``), else
a root-blackboard entry. ``any_of(a, b, ...)`` in an effect is a choice:
:meth:`Evaluator.options` gives every value it allows.
"""

from __future__ import annotations

import re
from typing import Callable, Mapping, Sequence

from carve.errors import CarveError
from carve.model.contracts import BoundModel
from carve.model.expr import (BUILTIN_FUNCTIONS, Compiled, Expr, FunctionSpec, Name, ScriptError, common_type,
                              compile_expression, to_source)
from carve.model.expr import Environment as ExprEnvironment
from carve.model.expr.ast import children
from carve.model.expr.errors import Fault
from carve.model.expr.values import describe, to_bool
from carve.model.ir import Tree
from carve.model.observables import NODE_OBSERVABLES, ROOT, STATUS_VALUES, TICK, resolve_node
from carve.model.world import Kind
from carve.runtime.monitoring.facts import TickFacts
from carve.runtime.state import Value

World = Mapping[str, Value]


class EvaluationError(CarveError):
    """An expression that cannot be evaluated on the observed state."""


class _Choices:
    """Follows a prefix of ``any_of`` choice indices, then the first option; records sizes."""

    def __init__(self, prefix: Sequence[int]) -> None:
        self.prefix = prefix
        self.taken: list[int] = []
        self.sizes: list[int] = []

    def pick(self, options: Sequence[Value]) -> Value:
        i = len(self.taken)
        k = self.prefix[i] if i < len(self.prefix) else 0
        self.taken.append(k)
        self.sizes.append(len(options))
        return options[k]


class _Env:
    __slots__ = ("evaluator", "world", "board", "facts", "choices")

    def __init__(self, evaluator: Evaluator, world: World, board: Mapping[str, Value], facts: TickFacts | None,
                 choices: _Choices | None) -> None:
        self.evaluator = evaluator
        self.world = world
        self.board = board
        self.facts = facts
        self.choices = choices

    def get(self, key: str) -> Value:
        facts = self.facts
        if facts is not None:
            if key == ROOT:
                return facts.root
            if key == TICK:
                return facts.tick
        if key in self.world:
            return self.world[key]
        evaluator = self.evaluator
        storage = evaluator.board_keys.get(key)
        if storage is not None:
            return self.board[storage]
        if key in evaluator.world_names:
            raise _Unobserved(key)
        if key in evaluator.enum_members:
            return key
        return self.board[evaluator.storage_key(key)]

    def set(self, key: str, value: Value, create: bool) -> None:
        raise ValueError("expressions of contracts and properties cannot assign")

    def enum_value(self, name: str) -> int | None:
        return self.evaluator.enums.get(name)


class _Unobserved(Exception):
    """A declared world variable that the run's observed world does not have."""


def _env(env: ExprEnvironment) -> _Env:
    if not isinstance(env, _Env):
        raise Fault("this function is only available on a run's observed states")
    return env


def _any_of(env: ExprEnvironment, args: Sequence[Value]) -> Value:
    choices = _env(env).choices
    if choices is None:
        raise Fault("any_of(...) is a choice; it is only allowed in an assigned value")
    return choices.pick(args)


def _observable(name: str) -> Callable[[ExprEnvironment, Sequence[Value]], Value]:
    def run(env: ExprEnvironment, args: Sequence[Value]) -> Value:
        e = _env(env)
        if e.facts is None:
            raise Fault(f"{name}(...) observes the tree; it is only allowed in property formulas")
        return e.evaluator.observable(name, e.evaluator.uid(str(args[0])), e.facts)
    return run


_FUNCTIONS = BUILTIN_FUNCTIONS.with_functions(
    FunctionSpec("any_of", 1, None, common_type, _any_of),
    *(FunctionSpec(spec.name, spec.min_args, spec.max_args, spec.result, _observable(spec.name), symbolic=True)
      for spec in NODE_OBSERVABLES))


class Evaluator:
    """Evaluates the expressions of ``bound`` (contracts) and of properties for ``tree``.

    ``storage_key(name)`` is where the root-blackboard entry ``name`` is stored.
    """

    def __init__(self, tree: Tree, bound: BoundModel, storage_key: Callable[[str], str]) -> None:
        self.tree = tree
        self.storage_key = storage_key
        variables = bound.world.variables
        self.board_keys = {v.name: storage_key(v.name) for v in variables if v.blackboard}
        self.world_names = frozenset(v.name for v in variables if not v.blackboard)
        self.enum_members = frozenset(name for v in variables if v.domain.kind is Kind.ENUM for name in v.domain.names)
        self.enums: dict[str, int] = dict(tree.enums) | STATUS_VALUES
        self._compiled: dict[Expr, Compiled] = {}
        self._uids: dict[str, int] = {}

    def uid(self, name: str) -> int:
        uid = self._uids.get(name)
        if uid is None:
            uid = self._uids[name] = resolve_node(self.tree, name)
        return uid

    @staticmethod
    def observable(name: str, uid: int, facts: TickFacts) -> Value:
        if name == "status":
            return facts.status(uid)
        if name == "ticked":
            return uid in facts.ticked
        if name == "halted":
            return uid in facts.halted
        if name == "running":
            return facts.running(uid)
        if name == "started":
            return uid in facts.started
        if name == "skipped":
            return uid in facts.skipped
        raise KeyError(name)

    def _compile(self, expr: Expr) -> Compiled:
        code = self._compiled.get(expr)
        if code is None:
            code = self._compiled[expr] = compile_expression(expr, functions=_FUNCTIONS)
        return code

    def value(self, expr: Expr, world: World, board: Mapping[str, Value], facts: TickFacts | None = None,
              choices: _Choices | None = None) -> Value:
        try:
            return self._compile(expr)(_Env(self, world, board, facts, choices))
        except ScriptError as exc:
            raise EvaluationError(f"cannot evaluate '{to_source(expr)}': {exc.message}") from None
        except _Unobserved as exc:
            raise EvaluationError(f"cannot evaluate '{to_source(expr)}': {exc} is not observed in this run "
                                  "(no observer reports it)") from None
        except KeyError as exc:
            raise EvaluationError(f"cannot evaluate '{to_source(expr)}': {exc} is not observed in this run "
                                  "(no observer reports it and the tree's blackboard does not have it)") from None

    def holds(self, expr: Expr, world: World, board: Mapping[str, Value], facts: TickFacts | None = None) -> bool:
        value = self.value(expr, world, board, facts)
        if value is True or value is False:
            return value
        try:
            return to_bool(value)
        except Fault as fault:
            raise EvaluationError(f"'{to_source(expr)}' is not a condition: {fault}") from None

    def options(self, expr: Expr, world: World, board: Mapping[str, Value]) -> list[Value]:
        """Every value ``expr`` may take, its ``any_of`` choices enumerated (in order, no repeats)."""
        found: list[Value] = []
        stack: list[tuple[int, ...]] = [()]
        while stack:
            prefix = stack.pop()
            choices = _Choices(prefix)
            value = self.value(expr, world, board, None, choices)
            if not any(same_value(value, other) for other in found):
                found.append(value)
            for i in range(len(prefix), len(choices.sizes)):
                for alternative in range(choices.sizes[i] - 1, 0, -1):
                    stack.append(tuple(choices.taken[:i]) + (alternative,))
        return found


def same_value(a: Value, b: Value) -> bool:
    """Equal values of the same kind (``True`` is not ``1``; ``1`` is ``1.0``)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if isinstance(a, str) or isinstance(b, str):
        return isinstance(a, str) and isinstance(b, str) and a == b
    return a == b


def names_in(expr: Expr) -> list[str]:
    """The names an expression reads, in order of first appearance."""
    seen: list[str] = []

    def walk(e: Expr) -> None:
        if isinstance(e, Name) and e.key not in seen:
            seen.append(e.key)
        for child in children(e):
            walk(child)

    walk(expr)
    return seen


def show_values(expr: Expr, world: World, evaluator: Evaluator) -> str:
    """``robot_at=home, bottle_found=false``: the observed values of the world names ``expr`` reads."""
    parts = [f"{name}={_show(world[name])}" for name in names_in(expr)
             if name in world and name not in evaluator.enum_members]
    return ", ".join(parts)


def _show(value: Value) -> str:
    return describe(value).strip("'")


_OBSERVED_CALL = re.compile(r"\b(status|ticked|halted|running|started|skipped)\((\d+)\)")


def formula_text(expr: Expr, tree: Tree) -> str:
    """``expr`` as written, with observed nodes by instance name (loaded formulas name them by uid)."""
    def name(match: re.Match[str]) -> str:
        uid = int(match.group(2))
        return f"{match.group(1)}({tree.node(uid).name})" if 1 <= uid <= len(tree.nodes) else match.group(0)

    return _OBSERVED_CALL.sub(name, to_source(expr))
