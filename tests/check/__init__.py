"""Tests of carve.check: the closed system, the explicit-state engine, traces and replay.

The helpers below build worlds, contracts, bound models and properties directly (the
YAML loaders are tested on their own), with expressions parsed by the expression
language so that every test reads like the YAML it stands for.
"""

from __future__ import annotations

from typing import Sequence

from carve.check.system import EFFECT_FUNCTIONS
from carve.errors import SourceLocation
from carve.model.contracts import BoundModel, Contract, LeafKind, Outcome
from carve.model.expr import Expr, parse_expression
from carve.model.ir import Tree
from carve.model.observables import PROPERTY_FUNCTIONS
from carve.model.properties import Fairness, Property, PropertyKind
from carve.model.world import Assignment, Domain, EnvironmentUpdate, Kind, Value, Variable, World

HERE = SourceLocation("contracts.yaml", 1)

OutcomeSpec = tuple[str, str | None, Sequence[tuple[str, str]]]  # (status, when, [(target, value)])


def expr(text: str) -> Expr:
    return parse_expression(text, functions=EFFECT_FUNCTIONS)


def formula(text: str) -> Expr:
    return parse_expression(text, functions=PROPERTY_FUNCTIONS)


def boolean(name: str, *initial: bool, blackboard: bool = False) -> Variable:
    return Variable(name, Domain(Kind.BOOL), tuple(initial) or (False,), HERE, blackboard)


def integer(name: str, low: int, high: int, *initial: int, blackboard: bool = False) -> Variable:
    return Variable(name, Domain(Kind.INT, min=low, max=high), tuple(initial) or (low,), HERE, blackboard)


def enum(name: str, names: Sequence[str], *initial: str) -> Variable:
    return Variable(name, Domain(Kind.ENUM, names=tuple(names)), tuple(initial) or (names[0],), HERE)


def assignments(effects: Sequence[tuple[str, str]], line: int = 1) -> tuple[Assignment, ...]:
    return tuple(Assignment(target, expr(value), SourceLocation("contracts.yaml", line)) for target, value in effects)


def update(name: str, when: str | None, effects: Sequence[tuple[str, str]], always: bool = False) -> EnvironmentUpdate:
    return EnvironmentUpdate(name, expr(when) if when else None, assignments(effects), always, HERE)


def contract(leaf_id: str, *, kind: LeafKind = LeafKind.ACTION, resources: Sequence[str] = (), can_run: bool = True,
             min_ticks: int = 0, max_ticks: int | None = None, requires: str | None = None,
             outcomes: Sequence[OutcomeSpec] = (("SUCCESS", None, ()),), halt_effects: Sequence[tuple[str, str]] = (),
             returns: str | None = None, line: int = 1) -> Contract:
    where = SourceLocation("contracts.yaml", line)
    return Contract(leaf_id, kind, tuple(resources), can_run, min_ticks, max_ticks,
                    expr(requires) if requires else None,
                    tuple(Outcome(status, expr(when) if when else None, assignments(effects, line), where)
                          for status, when, effects in outcomes),
                    assignments(halt_effects, line), expr(returns) if returns else None, where)


def bind(tree: Tree, contracts: dict[str, Contract], variables: Sequence[Variable] = (),
         updates: Sequence[EnvironmentUpdate] = ()) -> BoundModel:
    """Instantiate the contracts per leaf by the leaf's instance name, else its ID."""
    bound: list[tuple[int, Contract]] = []
    assumed: list[int] = []
    for leaf in tree.leaves:
        chosen = contracts.get(leaf.name) or contracts.get(leaf.id)
        if chosen is not None:
            bound.append((leaf.uid, chosen))
        elif leaf.id not in ("AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard",
                             "UnsetBlackboard", "Sleep"):
            assumed.append(leaf.uid)
    return BoundModel(World(tuple(variables), tuple(updates)), tuple(bound), tuple(assumed))


def prop(kind: PropertyKind, name: str = "p", *, formula_text: str | None = None, trigger: str | None = None,
         response: str | None = None, within: int | None = None,
         fairness: Sequence[tuple[str, str]] = ()) -> Property:
    fair = tuple(Fairness(k, v if k == "eventually_succeeds" else None,
                          formula(v) if k == "infinitely_often" else None, SourceLocation("properties.yaml", 3))
                 for k, v in fairness)
    return Property(name, kind, "", formula(formula_text) if formula_text else None,
                    formula(trigger) if trigger else None, formula(response) if response else None, within, fair,
                    SourceLocation("properties.yaml", 2))


__all__ = ["HERE", "Value", "assignments", "bind", "boolean", "contract", "enum", "expr", "formula", "integer", "prop",
           "update"]
