"""Contract monitors: every skill leaf checked against its contract, call by call.

One monitor per leaf with a contract, named ``contract:<leaf>``. For each call of the
leaf in a tick, in the order of the tick (the semantics of :mod:`carve.model.contracts`):

- **start** (ticked while IDLE): ``requires`` must hold in the world at the start of the
  tick, as the earlier leaves of the tick changed it, and on the blackboard as the leaf
  found it (as the nodes before it in the tick wrote it: a Script, a SetBlackboard, an
  output port), where the explicit engine evaluates it;
- **RUNNING**: allowed while the leaf may run (``running: true``) and has answered
  RUNNING fewer than ``max_ticks`` times in this run; the monitor is ``pending`` while
  the leaf runs. With the wall clock the skill's promise is one of time: RUNNING only
  until ``max_ticks`` periods [ms] have passed since it started, from the moment its
  first tick was sent to the moment this one was (the leaf's own calls, not the root
  tick's start: a leaf ticked late in a slow tick is not blamed for the leaves before
  it). More RUNNING answers than ``max_ticks`` within that time are the executor's
  doing, not the skill's: the leaf's ticks came closer than a period (its first one
  late in a slow tick, the next at once after it). The run then left the model the
  proofs assume, and the ``period`` monitor says so;
- **SUCCESS / FAILURE**: after at least ``min_ticks`` RUNNING answers, one of the
  contract's outcomes with that status must have happened (with the wall clock, fewer
  RUNNING answers in as long as ``min_ticks`` ticks take at the least are the
  executor's doing, reported by the ``period`` monitor): its ``when`` guard held
  before the tick (in the previous tick's world or at the start of this one, as the
  earlier leaves of the tick changed it) or after it, and each of its ``effects`` is
  observed after the tick (an ``any_of`` allows any of its values; an effect that a
  later leaf of the same tick assigns again is not checked). A FAILURE that no outcome
  allows is allowed only when neither an outcome nor RUNNING was possible. A condition with ``returns``
  must answer SUCCESS exactly when the expression holds (before or after the tick);
  effects on variables the observers could not read after the tick are not checked.
  Whatever the world, guards, ``returns`` and effect values read the blackboard as the
  call found it, and an effect on an entry is observed as the call left it: the
  blackboard is the tree's, known exactly at every call, and nodes before or after the
  leaf in the tick may write it;
- **halt** (halted while RUNNING): the ``on_halt`` effects are observed after it, and
  the skill acknowledged the halt within ``halt_bound_s`` [s].

A call that got no answer from its skill (a fault: the leaf's FAILURE is the client's,
not the skill's) is left to the tick-propagation monitor. A call whose checks read what
the run does not observe (a world variable no observer reports, as with scripted
leaves) is not decided: the monitor stays ``pending`` with the first such reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

from carve.model.contracts import BoundModel, Contract, LeafKind, Outcome
from carve.model.expr import Call, Expr, to_source
from carve.model.expr.ast import children
from carve.model.ir import Tree
from carve.model.world import Assignment
from carve.runtime.monitoring.expressions import EvaluationError, Evaluator, World, same_value, show_values
from carve.runtime.monitoring.facts import LeafCall, TickFacts
from carve.runtime.clock import WallClock
from carve.runtime.monitoring.verdicts import PENDING, PERIOD, SATISFIED, Board
from carve.runtime.state import Value
from carve.runtime.trace import LeafChoice

_STATUS = {"S": "SUCCESS", "F": "FAILURE"}


@dataclass(frozen=True)
class Worlds:
    """The observed worlds of a tick: after the previous tick, at the start of this one, after it."""

    previous: World
    start: World
    after: World
    stale: frozenset[str] = frozenset()  # variables the observers could not read after the tick


@dataclass
class ContractReport:
    """What the contract monitors learnt from a tick."""

    choices: list[LeafChoice] = field(default_factory=list)  # per leaf call, for the trace
    precondition_violations: list[int] = field(default_factory=list)  # leaves started while `requires` was false
    assigned: set[str] = field(default_factory=set)  # world variables the tick's outcomes and halts may set


@dataclass
class _Run:
    """A leaf's current run: RUNNING answers so far, and when its first tick was sent
    (``LeafCall.at_s``, [s])."""

    count: int = 0
    start_s: float = 0.0


def monitor_names(tree: Tree, uids: Sequence[int]) -> dict[int, str]:
    """``contract:<instance name>``, or ``contract:<path>`` for names shared by several leaves."""
    names = [tree.node(uid).name for uid in uids]
    return {uid: f"contract:{tree.node(uid).name if names.count(tree.node(uid).name) == 1 else tree.node(uid).path}"
            for uid in uids}


class ContractMonitors:
    """The contract monitors of every leaf of ``bound`` (see the module's docstring).

    ``period_ms`` [ms] and ``wall_clock`` set the time bound of RUNNING; ``halt_bound_s``
    [s] how long a halt may take to be acknowledged.
    """

    def __init__(self, tree: Tree, bound: BoundModel, evaluator: Evaluator, board: Board, *, period_ms: int,
                 wall_clock: bool = False, halt_bound_s: float = 0.5) -> None:
        self.tree = tree
        self.contracts: dict[int, Contract] = dict(bound.contracts)
        self.evaluator = evaluator
        self.board = board
        self.period_ms = period_ms
        self.wall_clock = wall_clock
        self.halt_bound_s = halt_bound_s
        self.names = monitor_names(tree, sorted(self.contracts))
        self._runs: dict[int, _Run] = {}
        self.undecided: dict[int, str] = {}  # uid -> why a call of it could not be checked (the first)
        for uid in sorted(self.contracts):
            board.add(self.names[uid])

    # -- one tick ---------------------------------------------------------------------------

    def on_tick(self, facts: TickFacts, worlds: Worlds, faulted: frozenset[int] = frozenset(),
                failed_halts: frozenset[int] = frozenset()) -> ContractReport:
        """Checks every call of ``facts`` (a root tick or the halt of the tree); ``faulted`` are the
        leaves whose tick got no answer from their skill, ``failed_halts`` those whose halt did not."""
        report = ContractReport()
        # the worlds at the start of the tick, as the earlier calls of the tick change them
        previous, start = dict(worlds.previous), dict(worlds.start)
        calls = facts.calls
        later = _later_targets(calls, self.contracts)
        for i, call in enumerate(calls):
            contract = self.contracts.get(call.uid)
            if contract is None:
                report.choices.append(LeafChoice(call.uid, call.outcome))
                continue
            context = _Call(self, facts, call, contract, (previous, start), worlds.after, later[i] | worlds.stale,
                            call.uid in (failed_halts if call.outcome == "H" else faulted), report)
            assigned = context.check()
            for target in assigned:
                if target in worlds.after:
                    previous[target] = start[target] = worlds.after[target]
        for uid in sorted(self.contracts):
            name = self.names[uid]
            if facts.after.status[uid] == 1:
                run = self._runs.get(uid, _Run())
                bound = self.contracts[uid].max_ticks
                most = f" of at most {bound}" if bound is not None else ""
                self.board.set(name, PENDING, facts.tick, f"running: {run.count}{most} RUNNING answers")
            elif uid in self.undecided:
                self.board.set(name, PENDING, facts.tick, self.undecided[uid])
            else:
                self.board.set(name, SATISFIED, facts.tick)
        return report

    def run_of(self, uid: int) -> _Run:
        return self._runs.setdefault(uid, _Run())

    def end_run(self, uid: int) -> None:
        self._runs.pop(uid, None)


def _targets(contract: Contract, outcome: str) -> list[Assignment]:
    if outcome == "H":
        return list(contract.halt_effects)
    status = _STATUS.get(outcome)
    return [a for o in contract.outcomes if o.status == status for a in o.effects]


def _later_targets(calls: Sequence[LeafCall], contracts: Mapping[int, Contract]) -> list[frozenset[str]]:
    """Per call, the world variables that later calls of the same tick may assign."""
    later: list[frozenset[str]] = [frozenset()] * len(calls)
    seen: set[str] = set()
    for i in range(len(calls) - 1, -1, -1):
        later[i] = frozenset(seen)
        contract = contracts.get(calls[i].uid)
        if contract is not None:
            seen.update(a.target for a in _targets(contract, calls[i].outcome))
    return later


class _Call:
    """The checks of one call of a leaf with a contract."""

    def __init__(self, monitors: ContractMonitors, facts: TickFacts, call: LeafCall, contract: Contract,
                 before: tuple[dict[str, Value], dict[str, Value]], after: World, later: frozenset[str],
                 faulted: bool, report: ContractReport) -> None:
        self.m = monitors
        self.facts = facts
        self.call = call
        self.contract = contract
        self.before = before
        self.after = after
        self.board = call.board  # what the engine reads at the call, world aside
        self.later = later
        self.faulted = faulted
        self.report = report
        self.node = monitors.tree.node(call.uid)

    def violate(self, detail: str) -> None:
        self.m.board.violate(self.m.names[self.call.uid], self.facts.tick, f"{self.node.name} {detail}", self.call.uid)

    def holds_before(self, expr: Expr) -> bool:
        return any(self.m.evaluator.holds(expr, world, self.board) for world in self.before)

    def undecided(self, error: EvaluationError) -> None:
        """A check read what the run does not observe: the monitor cannot decide it."""
        self.m.undecided.setdefault(self.call.uid, f"{self.node.name} could not be checked at tick "
                                                   f"{self.facts.tick}: {error.message}")

    def check(self) -> list[str]:
        """Runs the checks; returns the world variables the call's outcome (or halt) assigns."""
        call, contract, m = self.call, self.contract, self.m
        uid = call.uid
        if call.outcome == "H":
            m.end_run(uid)
            return self._halted()
        run = m.run_of(uid)
        if call.started:
            run.count, run.start_s = 0, call.at_s
            try:
                self._precondition()
            except EvaluationError as exc:
                self.undecided(exc)
        if self.faulted:  # no answer from the skill: the propagation monitor reports it
            m.end_run(uid)
            self.report.choices.append(LeafChoice(uid, call.outcome))
            return []
        if call.outcome == "R":
            self._running(run)
            run.count += 1
            self.report.choices.append(LeafChoice(uid, "R"))
            return []
        m.end_run(uid)
        if contract.kind is LeafKind.CONDITION and contract.returns is not None:
            try:
                self._returns(contract)
            except EvaluationError as exc:
                self.undecided(exc)
            self.report.choices.append(LeafChoice(uid, call.outcome))
            return []
        try:
            index, picks = self._outcome(run)
        except EvaluationError as exc:
            self.undecided(exc)
            index, picks = None, ()
        self.report.choices.append(LeafChoice(uid, call.outcome, index, picks))
        assigned = [a.target for a in _targets(contract, call.outcome)]
        self.report.assigned.update(assigned)
        return assigned

    def _precondition(self) -> None:
        requires = self.contract.requires
        if requires is None:
            return
        start = self.before[1]
        if not self.m.evaluator.holds(requires, start, self.board):
            self.report.precondition_violations.append(self.call.uid)
            shown = show_values(requires, start, self.m.evaluator)
            self.violate(f"started while its precondition '{to_source(requires)}' was false"
                         + (f" ({shown})" if shown else ""))

    def _running(self, run: _Run) -> None:
        contract = self.contract
        if not contract.can_run:
            self.violate("answered RUNNING; its contract says it never runs (running: false)")
            return
        if contract.max_ticks is None:
            return
        times = f"RUNNING {run.count + 1} times in a row"
        if not self.m.wall_clock:
            if run.count >= contract.max_ticks:
                self.violate(f"answered {times}; its contract allows at most {contract.max_ticks}")
            return
        elapsed_s = self.call.at_s - run.start_s
        bound_s = contract.max_ticks * self.m.period_ms / 1000
        if elapsed_s >= bound_s:
            self.violate(f"is still RUNNING {elapsed_s:.3f} s after its first tick; its contract allows "
                         f"{contract.max_ticks} periods ({bound_s:.3f} s)")
        elif run.count >= contract.max_ticks:
            self.executor_timing(f"answered {times}, more than the {contract.max_ticks} its contract allows, "
                                 f"within {elapsed_s:.3f} s of its first tick ({contract.max_ticks} periods are "
                                 f"{bound_s:.3f} s)")

    def executor_timing(self, what: str) -> None:
        """The leaf kept its contract in time, but its ticks were not a period apart (``period`` monitor)."""
        self.m.board.add(PERIOD)  # a run's monitors have it already; added for monitors used alone
        self.m.board.violate(PERIOD, self.facts.tick, f"{self.node.name} {what}: the executor did not tick it once "
                                                      f"a period (the skill kept its contract in time), so this "
                                                      f"run left the model that proofs assume", self.call.uid)

    def _returns(self, contract: Contract) -> None:
        assert contract.returns is not None
        expected = self.holds_before(contract.returns), self.m.evaluator.holds(contract.returns, self.after, self.board)
        answered = self.call.outcome == "S"
        if answered not in expected:
            shown = show_values(contract.returns, self.before[1], self.m.evaluator)
            self.violate(f"answered {_STATUS[self.call.outcome]} while '{to_source(contract.returns)}' was "
                         f"{str(not answered).lower()}" + (f" ({shown})" if shown else ""))

    def _outcome(self, run: _Run) -> tuple[int | None, tuple[Value, ...]]:
        """The position of the outcome that happened (and its picks); a violation if none did."""
        contract, letter = self.contract, self.call.outcome
        status, count = _STATUS[letter], run.count
        if count < contract.min_ticks:
            elapsed_s = self.call.at_s - run.start_s
            floor_s = contract.min_ticks * (1 - WallClock.TOLERANCE) * self.m.period_ms / 1000
            if self.m.wall_clock and elapsed_s >= floor_s:
                self.executor_timing(f"answered {status} after {count} RUNNING answer{'s' if count != 1 else ''}, "
                                     f"fewer than the {contract.min_ticks} its contract needs, {elapsed_s:.3f} s "
                                     f"after its first tick")
                return None, ()
            self.violate(f"answered {status} after {count} RUNNING answer{'s' if count != 1 else ''}; its contract "
                         f"needs at least {contract.min_ticks}")
            return None, ()
        candidates = [(i, o) for i, o in enumerate(contract.outcomes) if o.status == status]
        if contract.kind is LeafKind.CONDITION and not contract.outcomes:
            return None, ()  # a condition without `returns` nor outcomes may answer either
        if not candidates:
            if letter == "F" and self._fails_by_default(run):
                return None, ()
            self.violate(f"answered {status}, which its contract allows only when neither an outcome nor RUNNING is possible"
                         if letter == "F" else f"answered {status}; its contract has no {status} outcome")
            return None, ()
        problems: list[str] = []
        for index, outcome in candidates:
            problem, picks = self._happened(outcome)
            if problem is None:
                return index, picks
            problems.append(problem)
        if letter == "F" and self._fails_by_default(run):
            return None, ()
        self.violate(f"answered {status}, but {' / '.join(problems)}")
        return None, ()

    def _fails_by_default(self, run: _Run) -> bool:
        """The contract's default, as the engine has it: FAILURE when neither an outcome (declared
        FAILURE ones included) nor one more RUNNING answer is possible."""
        contract = self.contract
        if contract.can_run and (contract.max_ticks is None or run.count < contract.max_ticks):
            return False
        return not any(o.when is None or self.holds_before(o.when) for o in contract.outcomes)

    def _happened(self, outcome: Outcome) -> tuple[str | None, tuple[Value, ...]]:
        evaluator = self.m.evaluator
        if outcome.when is not None and not self.holds_before(outcome.when) and \
                not evaluator.holds(outcome.when, self.after, self.board):
            shown = show_values(outcome.when, self.after, evaluator)
            return f"its guard '{to_source(outcome.when)}' was false" + (f" ({shown})" if shown else ""), ()
        return self._effects(outcome.effects)

    def _effects(self, effects: Sequence[Assignment]) -> tuple[str | None, tuple[Value, ...]]:
        """Whether every checked effect is observed after the tick; the observed values of any_of choices."""
        picks: list[Value] = []
        for assignment in effects:
            target = assignment.target
            if target in self.later:
                continue
            options: list[Value] = []
            for world in self.before:
                for option in self.m.evaluator.options(assignment.value, world, self.board):
                    if not any(same_value(option, o) for o in options):
                        options.append(option)
            observed = self.after.get(target)
            if observed is None:
                board_key = self.m.evaluator.board_keys.get(target)
                observed = self.call.board_after.get(board_key) if board_key is not None else None
            if observed is None:
                raise EvaluationError(f"the effect on {target} cannot be seen: {target} is not observed in this run")
            if not any(same_value(observed, option) for option in options):
                wanted = " or ".join(_show(o) for o in options)
                return f"{target} is {_show(observed)}, not {wanted} (effect {target} := " \
                       f"{to_source(assignment.value)})", ()
            if _chooses(assignment.value):
                picks.append(observed)
        return None, tuple(picks)

    def _halted(self) -> list[str]:
        call, contract = self.call, self.contract
        if call.seconds > self.m.halt_bound_s:
            self.violate(f"took {call.seconds * 1000:.0f} ms to acknowledge its halt; the bound is "
                         f"{self.m.halt_bound_s * 1000:.0f} ms")
        problem: str | None = None
        picks: tuple[Value, ...] = ()
        if not self.faulted:
            try:
                problem, picks = self._effects(contract.halt_effects)
            except EvaluationError as exc:
                self.undecided(exc)
        if problem is not None:
            self.violate(f"was halted, but {problem}")
        self.report.choices.append(LeafChoice(call.uid, "H", None, picks))
        assigned = [a.target for a in contract.halt_effects]
        self.report.assigned.update(assigned)
        return assigned


def _chooses(expr: Expr) -> bool:
    """Whether ``expr`` contains an ``any_of(...)`` choice."""
    return (isinstance(expr, Call) and expr.func == "any_of") or any(_chooses(child) for child in children(expr))


def _show(value: Value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)
