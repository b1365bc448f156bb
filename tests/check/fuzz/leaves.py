"""Leaves that answer as their contracts allow, and the environment between ticks.

:class:`ContractLeaves` is a :class:`carve.runtime.machine.Leaves` written from the
docstring of :mod:`carve.model.contracts`, not from :mod:`carve.check.system`:

- an action answers RUNNING while ``can_run`` and fewer than ``max_ticks`` RUNNING
  answers of the same run came before; an outcome whose ``when`` holds once at least
  ``min_ticks`` did; FAILURE when nothing is possible. A run's count goes on only when
  the leaf is ticked while RUNNING (any other tick starts from 0);
- the chosen outcome's effects are applied at once, in order, each ``any_of`` a choice;
- a condition with ``returns`` answers it; one without answers SUCCESS or FAILURE;
- a leaf without a contract answers anything its category allows and changes nothing;
- ``requires`` is checked when a leaf is ticked while IDLE; a RUNNING leaf that is
  halted applies ``on_halt``.

Every answer is one of the options at that moment; a :class:`Policy` picks which, and
records it as the :class:`~carve.runtime.trace.LeafChoice` a trace holds, so a run can
be written as a trace and replayed on carve's model.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import Hashable, MutableMapping, Protocol, Sequence

from carve.model.contracts import BoundModel, Contract, LeafKind, Outcome
from carve.model.ir import Category, Tree
from carve.model.world import Assignment, EnvironmentUpdate
from carve.runtime.machine import LeafContext, Machine
from carve.runtime.state import Value
from carve.runtime.status import IDLE, RUNNING, Status
from carve.runtime.trace import EnvironmentChoice, LeafChoice
from tests.check.fuzz.expressions import Evaluator, Names, ScopeEnv, assign_into

_STATUS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}


@dataclass(frozen=True)
class Option:
    """One answer a leaf may give now: a letter (S F R), the contract outcome taken (if any)."""

    letter: str
    index: int | None = None
    outcome: Outcome | None = None


class NotAllowed(Exception):
    """A scripted choice that is not among the options (the trace leaves the contracts)."""


class Policy(Protocol):
    """Chooses among the options; ``situation`` identifies the moment (for sticky choices)."""

    def leaf(self, uid: int, options: Sequence[Option], situation: Hashable) -> int: ...

    def fire(self, update: EnvironmentUpdate) -> bool: ...

    def pick(self, values: Sequence[Value]) -> int: ...

    def new_tick(self) -> None: ...


class RandomPolicy:
    """Random answers with per-run biases: some leaves mostly run on, some mostly finish.

    With ``sticky`` a leaf gives the same answer in the same situation within one tick,
    so a tickOnce whose passes can repeat does repeat (an endless tick shows).
    """

    RUNNING_BIAS = (0.05, 0.3, 0.6, 0.9, 0.97)

    def __init__(self, rng: random.Random, sticky: bool = False) -> None:
        self.rng = rng
        self.sticky = sticky
        self._running: dict[int, float] = {}
        self._weights: dict[tuple[int, int | None, str], float] = {}
        self._fire: dict[str, float] = {}
        self._memo: dict[Hashable, int] = {}

    def leaf(self, uid: int, options: Sequence[Option], situation: Hashable) -> int:
        if len(options) == 1:
            return 0
        key = (uid, situation)
        if self.sticky and key in self._memo and self._memo[key] < len(options):
            return self._memo[key]
        rng = self.rng
        p_running = self._running.setdefault(uid, rng.choice(self.RUNNING_BIAS))
        finishing = [i for i, o in enumerate(options) if o.letter != "R"]
        running = [i for i, o in enumerate(options) if o.letter == "R"]
        if running and (not finishing or rng.random() < p_running):
            choice = running[0]
        else:
            weights = [self._weights.setdefault((uid, options[i].index, options[i].letter), rng.choice((0.2, 1, 5)))
                       for i in finishing]
            choice = rng.choices(finishing, weights)[0]
        if self.sticky:
            self._memo[key] = choice
        return choice

    def fire(self, update: EnvironmentUpdate) -> bool:
        return self.rng.random() < self._fire.setdefault(update.name, self.rng.choice((0.1, 0.5, 0.9)))

    def pick(self, values: Sequence[Value]) -> int:
        return self.rng.randrange(len(values))

    def new_tick(self) -> None:
        self._memo.clear()


class ScriptedPolicy:
    """Follows recorded choices (a counterexample's), rejecting any the options do not offer."""

    def __init__(self) -> None:
        self.leaves: list[LeafChoice] = []
        self.environment: list[EnvironmentChoice] = []
        self._picks: list[Value] = []

    def load(self, environment: Sequence[EnvironmentChoice], leaves: Sequence[LeafChoice]) -> None:
        self.environment = list(environment)
        self.leaves = list(leaves)

    def leaf(self, uid: int, options: Sequence[Option], situation: Hashable) -> int:
        if not self.leaves:
            raise NotAllowed(f"leaf {uid} is ticked, but the recorded choices of the tick are used up")
        wanted = self.leaves.pop(0)
        if wanted.uid != uid or wanted.outcome == "H":
            raise NotAllowed(f"leaf {uid} is ticked, the record says {wanted}")
        for i, option in enumerate(options):
            if option.letter == wanted.outcome and option.index == wanted.index:
                self._picks = list(wanted.picks)
                return i
        raise NotAllowed(f"leaf {uid} may answer {[(o.letter, o.index) for o in options]}, the record says "
                         f"{(wanted.outcome, wanted.index)}")

    def halted(self, uid: int) -> None:
        if not self.leaves or self.leaves[0].uid != uid or self.leaves[0].outcome != "H":
            raise NotAllowed(f"leaf {uid} is halted, the record says {self.leaves[0] if self.leaves else 'nothing'}")
        self._picks = list(self.leaves.pop(0).picks)

    def fire(self, update: EnvironmentUpdate) -> bool:
        if not self.environment or self.environment[0].update != update.name:
            raise NotAllowed(f"update {update.name} is considered, the record says "
                             f"{self.environment[0] if self.environment else 'nothing'}")
        choice = self.environment.pop(0)
        self._picks = list(choice.picks)
        return choice.fired

    def pick(self, values: Sequence[Value]) -> int:
        if not self._picks:
            raise NotAllowed(f"an any_of among {list(values)} has no recorded value")
        wanted = self._picks.pop(0)
        for i, value in enumerate(values):
            if value == wanted and type(value) is type(wanted):
                return i
        raise NotAllowed(f"any_of among {list(values)} cannot give the recorded {wanted!r}")

    def new_tick(self) -> None:
        pass


def _distinct(values: Sequence[Value]) -> list[Value]:
    seen: list[Value] = []
    for value in values:
        if not any(value == s and type(value) is type(s) for s in seen):
            seen.append(value)
    return seen


class Effects:
    """Applies assignments in order; each ``any_of`` is a choice of the policy (recorded)."""

    def __init__(self, names: Names, evaluator: Evaluator, policy: Policy) -> None:
        self.names = names
        self.evaluator = evaluator
        self.policy = policy

    def apply(self, assignments: Sequence[Assignment], world: MutableMapping[str, Value],
              board: MutableMapping[str, Value]) -> tuple[Value, ...]:
        picks: list[Value] = []

        def picker(values: Sequence[Value]) -> Value:
            options = _distinct(values)
            chosen = options[self.policy.pick(options)]
            picks.append(chosen)
            return chosen

        for assignment in assignments:
            env = ScopeEnv(self.names, world, board, None, picker)
            value = self.evaluator.value(assignment.value, env)
            assign_into(self.names, assignment.target, value, world, board)
        return tuple(picks)


class ContractLeaves:
    """The external leaves of one root tick, answering within their contracts."""

    def __init__(self, tree: Tree, bound: BoundModel, names: Names, evaluator: Evaluator, policy: Policy,
                 machine: Machine, world: dict[str, Value], counts: dict[int, int]) -> None:
        self.tree = tree
        self.contracts: dict[int, Contract] = dict(bound.contracts)
        self.names = names
        self.evaluator = evaluator
        self.policy = policy
        self.machine = machine
        self.world = world
        self.counts = counts
        self.effects = Effects(names, evaluator, policy)
        self.records: list[LeafChoice] = []
        self.violations: list[int] = []

    def env(self) -> ScopeEnv:
        return ScopeEnv(self.names, self.world, self.machine.blackboard)

    def options(self, uid: int, category: Category, count: int) -> list[Option]:
        contract = self.contracts.get(uid)
        if contract is None:
            letters = "SF" if category is Category.CONDITION else "SFR"
            return [Option(letter) for letter in letters]
        if contract.kind is LeafKind.CONDITION and contract.returns is not None:
            return [Option("S" if self.evaluator.truth(contract.returns, self.env()) else "F")]
        if contract.kind is LeafKind.CONDITION and not contract.outcomes:
            return [Option("S"), Option("F")]
        options: list[Option] = []
        if count >= contract.min_ticks:
            for index, outcome in enumerate(contract.outcomes):
                if outcome.when is None or self.evaluator.truth(outcome.when, self.env()):
                    options.append(Option(outcome.status[0], index, outcome))
        if contract.can_run and (contract.max_ticks is None or count < contract.max_ticks):
            options.append(Option("R"))
        return options or [Option("F")]

    def tick(self, context: LeafContext) -> Status:
        node = context.node
        uid = node.uid
        before = self.machine.status[uid]
        count = self.counts.get(uid, 0) if before == RUNNING else 0
        contract = self.contracts.get(uid)
        if contract is not None and contract.requires is not None and before == IDLE:
            if not self.evaluator.truth(contract.requires, self.env()):
                self.violations.append(uid)
        options = self.options(uid, node.category, count)
        situation: Hashable = None
        if getattr(self.policy, "sticky", False):  # only sticky choices need to know the moment
            situation = (before, count, tuple(sorted(self.world.items())),
                         tuple(sorted(self.machine.blackboard.items())), tuple(self.machine.status),
                         tuple(self.machine.memory))
        option = options[self.policy.leaf(uid, options, situation)]
        picks: tuple[Value, ...] = ()
        if option.outcome is not None:
            picks = self.effects.apply(option.outcome.effects, self.world, self.machine.blackboard)
        self.records.append(LeafChoice(uid, option.letter, option.index, picks))
        if contract is not None and option.letter == "R":
            self.counts[uid] = count + 1
        else:
            self.counts.pop(uid, None)
        return _STATUS[option.letter]

    def halt(self, context: LeafContext) -> None:
        uid = context.node.uid
        if isinstance(self.policy, ScriptedPolicy):
            self.policy.halted(uid)
        contract = self.contracts.get(uid)
        picks: tuple[Value, ...] = ()
        if contract is not None:
            picks = self.effects.apply(contract.halt_effects, self.world, self.machine.blackboard)
        self.records.append(LeafChoice(uid, "H", None, picks))
        self.counts.pop(uid, None)


def act_environment(updates: Sequence[EnvironmentUpdate], names: Names, evaluator: Evaluator, policy: Policy,
                    world: dict[str, Value], board: dict[str, Value]) -> tuple[EnvironmentChoice, ...]:
    """The environment's updates before a root tick, in order, each on the world the earlier ones left."""
    effects = Effects(names, evaluator, policy)
    choices = []
    for update in updates:
        enabled = update.when is None or evaluator.truth(update.when, ScopeEnv(names, world, board))
        if isinstance(policy, ScriptedPolicy):  # the record says for every update whether it fired
            fired = policy.fire(update)
            if (fired and not enabled) or (enabled and update.always and not fired):
                raise NotAllowed(f"update {update.name}: the record says fired={fired}, but it is "
                                 f"{'enabled' if enabled else 'disabled'}{' and always' if update.always else ''}")
        else:
            fired = enabled and (update.always or policy.fire(update))
        picks = effects.apply(update.assignments, world, board) if fired else ()
        choices.append(EnvironmentChoice(update.name, fired, picks))
    return tuple(choices)
