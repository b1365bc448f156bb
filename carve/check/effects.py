"""Effect induction: an invariant over world variables that every write preserves.

The world changes only by assignments: an environment update's, the effects of a leaf's
outcome, a halted leaf's ``halt_effects``. An invariant that reads only world variables
(not blackboard entries, not node observables), holds in every initial state, and is
kept by each of these writers on its own -- from any in-domain state where it holds and
the writer's guard holds, whatever its ``any_of`` picks -- holds in every state reachable
without a fault, whatever the tree does: a tick applies some writers in some order, and
properties are evaluated between ticks. One small query per writer, so the tree's size
does not matter; when a writer can break the invariant this says nothing (None) and the
other engines decide.

A write outside its variable's domain is a fault (BT.CPP would raise), not a state, so
the queries assume the written values are in their domains.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import z3  # type: ignore[import-untyped]

from carve.check.solver import Answer, Deadline, check, new_solver
from carve.model.contracts import BoundModel
from carve.model.expr import Call, Expr
from carve.model.properties import Property, PropertyKind
from carve.model.world import Assignment, Domain, Kind, Variable
from carve.translate.exprs import SBool, SEnum, SNum, SStr, SymVal, Translator, Unsupported, constant, enum_index, \
    from_domain, merge, to_term
from carve.translate.terms import Fin, and_

#: Writers checked at most: past this many distinct writers the engine does not try.
MAX_WRITERS = 10_000


@dataclass(frozen=True, slots=True)
class Writer:
    """Assignments applied together from one state, where ``guard`` holds."""

    what: str
    guard: Expr | None
    assignments: tuple[Assignment, ...]


class _Context:
    """A writer's view of the world: symbolic values by name, written in place."""

    def __init__(self, variables: dict[str, Variable], values: dict[str, SymVal]) -> None:
        self.variables = variables
        self.values = values
        self.constraints: list[z3.BoolRef] = []  # what a write that is a state (no fault) satisfies

    def read(self, key: str) -> SymVal | None:
        name = key.removeprefix("@")
        if name in self.values:
            return self.values[name]
        for variable in self.variables.values():
            if variable.domain.kind is Kind.ENUM and name in variable.domain.names:
                return SStr(name)
        return None

    def domain(self, key: str) -> Domain | None:
        variable = self.variables.get(key.removeprefix("@"))
        return variable.domain if variable is not None else None

    def write(self, key: str, value: SymVal, guard: z3.BoolRef) -> None:
        name = key.removeprefix("@")
        self.values[name] = merge(guard, value, self.values[name])

    def enum_value(self, name: str) -> int | None:
        return None

    def choice(self, count: int, guard: z3.BoolRef, what: str) -> Fin:
        pick = z3.FreshInt("pick")
        self.constraints.append(z3.And(pick >= 0, pick < count))
        return Fin.of_term(pick, list(range(count)))

    def error(self, condition: z3.BoolRef, message: str) -> None:
        self.constraints.append(z3.Not(condition))  # a fault is not a state

    def call(self, call: Call, guard: z3.BoolRef) -> SymVal | None:
        return None  # node observables are not world values: the translator says Unsupported


def writers(bound: BoundModel) -> Iterator[Writer]:
    """Every writer of the world: environment updates, outcomes' effects, halt effects."""
    for update in bound.world.updates:
        yield Writer(f"environment update '{update.name}'", update.when, update.assignments)
    for _, contract in bound.contracts:
        for outcome in contract.outcomes:
            if outcome.effects:
                yield Writer(f"{contract.leaf_id} {outcome.status}", outcome.when, outcome.effects)
        if contract.halt_effects:
            yield Writer(f"{contract.leaf_id} halt", None, contract.halt_effects)


def prove(bound: BoundModel, prop: Property, deadline: Deadline | None = None) -> str | None:
    """A proof of ``prop`` by effect induction (its description), or None.

    None when the property is not an invariant (or never) over world variables alone, or
    some initial state or writer may break it, or z3 did not answer in time."""
    if prop.kind not in (PropertyKind.INVARIANT, PropertyKind.NEVER) or prop.formula is None:
        return None
    variables = {v.name: v for v in bound.world.variables}
    world = {name: v for name, v in variables.items() if not v.blackboard}  # the tree writes the blackboard
    found = _distinct(writers(bound))
    if found is None:
        return None
    try:
        if not _initially(world, prop, deadline):
            return None
        for writer in found:
            if not _keeps(variables, world, prop, writer, deadline):
                return None
    except Unsupported:
        return None
    return f"every initial state and each of {len(found)} writers of the world keep it (effect induction)"


def _distinct(found: Iterator[Writer]) -> list[Writer] | None:
    """The writers, each once (leaves of one contract share theirs)."""
    seen: dict[tuple[object, ...], Writer] = {}
    for writer in found:
        key = (writer.guard, writer.assignments)
        seen.setdefault(key, writer)
        if len(seen) > MAX_WRITERS:
            return None
    return list(seen.values())


def _state(variables: dict[str, Variable], tag: str) -> tuple[dict[str, SymVal], list[z3.BoolRef]]:
    """Fresh symbolic values of ``variables`` and their domains."""
    values: dict[str, SymVal] = {}
    domains: list[z3.BoolRef] = []
    for name, variable in variables.items():
        domain = variable.domain
        if domain.kind is Kind.BOOL:
            values[name] = SBool(z3.Bool(f"{name}@{tag}"))
            continue
        term = z3.Int(f"{name}@{tag}")
        values[name] = from_domain(domain, term)
        if domain.kind is Kind.INT:
            domains.append(z3.And(term >= domain.min, term <= domain.max))
        else:
            domains.append(z3.And(term >= 0, term < len(domain.names)))
    return values, domains


def _holds(prop: Property, ctx: _Context) -> z3.BoolRef:
    assert prop.formula is not None
    translator = Translator(ctx, f"property '{prop.name}'")
    value = translator.condition([prop.formula], z3.BoolVal(True))
    return value if prop.kind is PropertyKind.INVARIANT else z3.Not(value)


def _initially(world: dict[str, Variable], prop: Property, deadline: Deadline | None) -> bool:
    """Whether every combination of the world variables' initial values satisfies the property."""
    values, domains = _state(world, "initial")
    choices = [z3.Or([to_term(values[name]) == to_term(constant(variable.domain, value))
                      for value in variable.initial]) for name, variable in world.items()]
    solver = new_solver(deadline)
    solver.add(*domains, *choices, z3.Not(_holds(prop, _Context(world, values))))
    return check(solver, deadline=deadline).answer is Answer.UNSAT


def _keeps(variables: dict[str, Variable], world: dict[str, Variable], prop: Property, writer: Writer,
           deadline: Deadline | None) -> bool:
    """Whether ``writer`` keeps the property from every in-domain state where it holds."""
    values, domains = _state(variables, "before")
    ctx = _Context(variables, values)
    premises = domains + [_holds(prop, _Context(world, {name: values[name] for name in world}))]
    translator = Translator(ctx, writer.what)
    if writer.guard is not None:
        premises.append(translator.condition([writer.guard], z3.BoolVal(True)))
    for assignment in writer.assignments:
        variable = variables.get(assignment.target.removeprefix("@"))
        if variable is None:
            raise Unsupported(f"the effect on '{assignment.target}' in {writer.what}")
        value = translator.value(assignment.value, z3.BoolVal(True))
        stored, inside = _coerce(variable.domain, value)
        premises.append(inside)
        ctx.values[variable.name] = stored
    after = _Context(world, {name: ctx.values[name] for name in world})
    solver = new_solver(deadline)
    solver.add(*premises, *ctx.constraints)
    solver.add(z3.Not(_holds(prop, after)), *after.constraints)
    return check(solver, deadline=deadline).answer is Answer.UNSAT


def _coerce(domain: Domain, value: SymVal) -> tuple[SymVal, z3.BoolRef]:
    """The value stored in a variable of ``domain``, and when it is in the domain (else a fault)."""
    if domain.kind is Kind.BOOL:
        if isinstance(value, SBool):
            return value, z3.BoolVal(True)
        if isinstance(value, SNum):
            return SBool(value.t == 1), z3.Or(value.t == 0, value.t == 1)
        raise Unsupported(f"a text stored in a boolean ({value!r})")
    if domain.kind is Kind.INT:
        if isinstance(value, SNum):
            return SNum(value.t), and_(value.t >= domain.min, value.t <= domain.max)
        if isinstance(value, SBool):
            return SNum(z3.If(value.t, z3.IntVal(1), z3.IntVal(0))), z3.BoolVal(False)
        raise Unsupported(f"a text stored in an integer ({value!r})")
    index = enum_index(value, domain.names)
    if index is None:
        if isinstance(value, (SEnum, SStr)):
            raise Unsupported(f"an enum value of other names stored in {domain}")
        return SEnum(domain.names, z3.IntVal(0)), z3.BoolVal(False)
    return SEnum(domain.names, index), z3.BoolVal(True)


__all__ = ["prove", "writers", "Writer", "MAX_WRITERS"]
