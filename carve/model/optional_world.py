"""Dropping a library's optional world variables that a tree never uses.

A node library (``carve:contracts/nav2.yaml``) declares a variable for every condition
it knows, each changed freely by an environment update. A tree that uses two of those
conditions would otherwise be checked with every other variable too: each one doubles
the initial states and the environment's choices per tick without changing what the
tree can do. A variable declared ``optional: true`` is kept only when something bound
to the tree touches it: a bound contract, a property (fairness included), or an
environment update that sets a kept variable (its guard and values are then kept
too, to a fixpoint). Updates that set only dropped variables are dropped with them.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Iterable, Iterator

from carve.model.contracts import BoundModel, Contract
from carve.model.expr import Expr, Name
from carve.model.expr.ast import children
from carve.model.properties import PropertySet
from carve.model.world import Assignment, EnvironmentUpdate


def drop_unused(bound: BoundModel, properties: PropertySet, optional: frozenset[str]) -> BoundModel:
    """``bound`` without the optional variables (and updates) nothing bound to the tree uses."""
    if not optional:
        return bound
    kept = set(_contract_names(contract for _, contract in bound.contracts)) | set(_property_names(properties))
    kept |= {variable.name for variable in bound.world.variables if variable.name not in optional}
    updates = bound.world.updates
    changed = True
    while changed:
        changed = False
        for update in updates:
            targets = {assignment.target for assignment in update.assignments}
            if targets & kept:
                touched = targets | set(_update_names(update))
                if not touched <= kept:
                    kept |= touched
                    changed = True
    variables = tuple(variable for variable in bound.world.variables if variable.name in kept)
    if len(variables) == len(bound.world.variables):
        return bound
    kept_updates = tuple(update for update in updates
                         if {assignment.target for assignment in update.assignments} & kept)
    return replace(bound, world=replace(bound.world, variables=variables, updates=kept_updates))


def _names(expr: Expr | None) -> Iterator[str]:
    if expr is None:
        return
    if isinstance(expr, Name):
        yield expr.key
    for child in children(expr):
        yield from _names(child)


def _assignment_names(assignments: Iterable[Assignment]) -> Iterator[str]:
    for assignment in assignments:
        yield assignment.target
        yield from _names(assignment.value)


def _contract_names(contracts: Iterable[Contract]) -> Iterator[str]:
    for contract in contracts:
        yield from _names(contract.requires)
        yield from _names(contract.returns)
        yield from _assignment_names(contract.halt_effects)
        for outcome in contract.outcomes:
            yield from _names(outcome.when)
            yield from _assignment_names(outcome.effects)


def _property_names(properties: PropertySet) -> Iterator[str]:
    for prop in properties.properties:
        for expr in (prop.formula, prop.trigger, prop.response):
            yield from _names(expr)
        for fairness in prop.fairness:
            yield from _names(fairness.formula)


def _update_names(update: EnvironmentUpdate) -> Iterator[str]:
    yield from _names(update.when)
    yield from _assignment_names(update.assignments)
