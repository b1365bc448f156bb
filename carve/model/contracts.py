"""Skill contracts: what a leaf's skill promises, declared per registration ID.

A contract is written once per leaf ID (``GoTo``) and instantiated per leaf of a tree:
``$port`` or ``${port}`` in its expressions is replaced by the leaf's port value before
parsing (``${target}_found`` on a leaf with ``target="bottle"`` reads ``bottle_found``).

How a leaf with a contract behaves, tick by tick (the semantics every engine follows):

- **Action.** When ticked it returns one of the outcomes that are *possible* now:
  RUNNING if ``can_run`` and it has been RUNNING for fewer than ``max_ticks`` ticks;
  an outcome in ``outcomes`` when its ``when`` guard holds and it has been RUNNING for at
  least ``min_ticks`` ticks. ``min_ticks``/``max_ticks`` count the earlier ticks of the
  same run that answered RUNNING (a synchronous skill has ``can_run: false``). When no
  outcome is possible the leaf returns FAILURE (and ``carve verify`` warns about the
  gap). The chosen outcome's ``effects`` are applied at once, in order, so leaves ticked
  later in the same tick see them.
- **Condition.** With ``returns`` it is SUCCESS exactly when the expression holds, with
  no effects; without, SUCCESS or FAILURE may both happen.
- **Halt.** When a RUNNING leaf is halted, ``halt_effects`` are applied.
- **Start.** A leaf *starts* when it is ticked while IDLE; ``requires`` is checked then
  (the contract-precondition property).
- **Resources.** While a leaf is RUNNING it holds its ``resources`` (the
  resource-exclusion property).
- **No contract.** A leaf without a contract may return anything (actions: RUNNING,
  SUCCESS, FAILURE; conditions: SUCCESS, FAILURE) and changes nothing.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from carve.errors import SourceLocation
from carve.model.expr import Expr
from carve.model.world import Assignment, World


class LeafKind(enum.Enum):
    ACTION = "action"
    CONDITION = "condition"


@dataclass(frozen=True, slots=True)
class Outcome:
    status: str  # "SUCCESS" or "FAILURE"
    when: Expr | None  # None: always possible
    effects: tuple[Assignment, ...]
    location: SourceLocation


@dataclass(frozen=True, slots=True)
class Contract:
    """A contract instantiated for one leaf (ports already substituted)."""

    leaf_id: str
    kind: LeafKind
    resources: tuple[str, ...]
    can_run: bool
    min_ticks: int  # RUNNING answers required before an outcome
    max_ticks: int | None  # RUNNING answers allowed at most; None = unbounded
    requires: Expr | None
    outcomes: tuple[Outcome, ...]
    halt_effects: tuple[Assignment, ...]
    returns: Expr | None  # conditions
    location: SourceLocation
    description: str = ""


@dataclass(frozen=True, slots=True)
class OutcomeTemplate:
    status: str
    when: str | None
    effects: tuple[tuple[str, str, SourceLocation], ...]  # (target, value text, where)
    location: SourceLocation


@dataclass(frozen=True, slots=True)
class ContractTemplate:
    """A contract as written: expression texts still holding ``$port`` references."""

    leaf_id: str
    kind: LeafKind
    resources: tuple[str, ...]  # names, or "$port" texts
    can_run: bool
    min_ticks: int
    max_ticks: int | None
    requires: str | None
    outcomes: tuple[OutcomeTemplate, ...]
    halt_effects: tuple[tuple[str, str, SourceLocation], ...]
    returns: str | None
    location: SourceLocation
    description: str = ""


@dataclass(frozen=True, slots=True)
class ContractSet:
    """A contracts file (and the files it includes): the world, the templates by ID."""

    world: World
    templates: tuple[ContractTemplate, ...]
    files: tuple[str, ...]
    #: variables declared ``optional: true``: dropped from a tree's model that never uses them
    optional: frozenset[str] = frozenset()

    def template(self, leaf_id: str) -> ContractTemplate | None:
        for template in self.templates:
            if template.leaf_id == leaf_id:
                return template
        return None


@dataclass(frozen=True, slots=True)
class BoundModel:
    """A tree with its contracts: what every engine and the runtime monitors read.

    ``contracts`` maps leaf uids to their instantiated contract; ``assumed`` lists the
    external leaves that have none (the "anything may happen" default); ``world``
    includes the typed root-blackboard entries the tree uses (``blackboard=True``).
    """

    world: World
    contracts: tuple[tuple[int, Contract], ...]
    assumed: tuple[int, ...]

    def contract(self, uid: int) -> Contract | None:
        for leaf, contract in self.contracts:
            if leaf == uid:
                return contract
        return None
