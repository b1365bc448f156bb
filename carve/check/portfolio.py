"""``check(tree, bound, prop, engine=...)``: one property decided by the chosen engine.

Engines: ``explicit`` (:mod:`carve.check.explicit`, the reference), ``bmc`` (bounded
search for the shortest counterexample; a lasso for liveness), ``kind`` (k-induction;
liveness through liveness-to-safety), ``pdr`` (Spacer; liveness through
liveness-to-safety), and ``auto``:

1. the explicit engine when the model is small (it finishes within a small state and
   time budget);
2. for an invariant over world variables: effect induction (:mod:`carve.check.effects`:
   every initial state and every write of the world keep it, whatever the tree does);
3. for an invariant: induction on abstractions that keep only the variables the property
   depends on, with the initial states checked by BMC as the base case;
4. a short BMC run for a quick counterexample (a lasso for liveness), then the localized
   induction again with BMC's ticks as the base case, and plain k-induction;
5. then PDR for a proof (or a deep counterexample), k-induction if PDR gives up;
6. otherwise HOLDS_UP_TO the depth BMC reached.

Every symbolic verdict is backed by the concrete :class:`~carve.check.system.System`:
a counterexample (or witness) is replayed with :func:`~carve.check.replay.guided_replay`
and reported only when the replay confirms it; a proof comes from a checked invariant
(PDR), a re-checked inductive step (k-induction), one query per writer of the world
(effect induction), or an exhausted bound. A path that
ends where BT.CPP would raise is reported as UNKNOWN with the reason; one that needs
more tickOnce passes than unrolled makes the portfolio translate again with twice the
passes (up to :data:`MAX_PASSES`). A property whose formulas over ``tick`` cannot be
bounded (:mod:`carve.check.tick_bound`) is UNKNOWN with the reason, whatever the engine.
"""

from __future__ import annotations

import time
from typing import Callable, Sequence

from carve.check import effects
from carve.check.bmc import End, Outcome, Path, bmc
from carve.check.explicit import check_explicit
import z3  # type: ignore[import-untyped]

from carve.check.kinduction import houdini, kinduction, local_induction
from carve.check.liveness import lasso, liveness_to_safety, loop_start
from carve.check.pdr import pdr
from carve.check.replay import guided_replay
from carve.check.solver import Answer, Deadline, new_solver
from carve.check.solver import check as check_sat
from carve.check.system import System
from carve.check.tick_bound import model_tick_cap, refusal
from carve.check.verdict import ENGINES, CheckResult, Verdict
from carve.errors import CarveError
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property, PropertyKind
from carve.runtime.machine import TickMode
from carve.translate import TransitionSystem, Unsupported, translate
from carve.translate.budget import TranslationTimeout, translating_until
from carve.translate.terms import is_false

#: The most tickOnce passes the portfolio unrolls before it reports UNKNOWN.
MAX_PASSES = 64
#: ``auto``: the explicit engine's share of the budget, and its state limit.
AUTO_EXPLICIT_SHARE = 0.25
AUTO_EXPLICIT_STATES = 20_000
#: ``auto``: the quick BMC run's share of the budget and depth.
AUTO_BMC_SHARE = 0.25
AUTO_BMC_DEPTH = 25
#: ``auto``: plain k-induction (no lemmas) up to this k, on this share of what is left.
AUTO_PLAIN_K = 2
AUTO_PLAIN_SHARE = 0.2
#: ``auto``: induction on localized abstractions, on this share of what is left.
AUTO_LOCAL_SHARE = 0.2
#: Houdini's share of what is left of a property's budget.
HOUDINI_SHARE = 0.3
#: The most a pass of the symbolic engines waits to learn whether a tick may never return [s]
#: (within the property's time; unknown counts as "it may").
DIVERGENCE_CHECK_S = 2.0
#: Depth limits when an engine runs until its budget is spent.
DEFAULT_MAX_DEPTH = 10_000


def is_liveness(prop: Property) -> bool:
    return prop.kind in (PropertyKind.EVENTUALLY, PropertyKind.RESPONSE, PropertyKind.TERMINATION) and \
        prop.within is None


class TranslationTimedOut(Unsupported):
    """The translation ran past the property's deadline: UNKNOWN, as for what is unsupported."""

    def __init__(self, seconds: float | None) -> None:
        shown = f"{seconds or 0:.2f}".rstrip("0").rstrip(".")
        Exception.__init__(self, f"timed out after {shown} s (translating)")
        self.construct = "translating"


class _Check:
    """One property on one tree: translation, engines, replay, verdicts."""

    def __init__(self, tree: Tree, bound: BoundModel, prop: Property, mode: TickMode | None, period_ms: int,
                 deadline: Deadline, started: float) -> None:
        self.tree = tree
        self.bound = bound
        self.prop = prop
        self.mode = TickMode.for_semantics(tree.semantics, mode)
        self.period_ms = period_ms
        self.deadline = deadline
        self.started = started
        self.liveness = is_liveness(prop)
        self.reachable = prop.kind is PropertyKind.REACHABLE
        self.passes: int | None = None
        self._ts: TransitionSystem | None = None
        self._system: System | None = None
        self._prepared: dict[tuple[int, bool], tuple[TransitionSystem, list[z3.BoolRef]]] = {}

    # --- parts ------------------------------------------------------------------------

    def ts(self) -> TransitionSystem:
        """The transition system, translated within the property's deadline (past it:
        :class:`TranslationTimedOut`, an UNKNOWN)."""
        if self._ts is None:
            try:
                with translating_until(self.deadline.end):
                    self._ts = translate(self.tree, self.bound, self.prop, mode=self.mode, period_ms=self.period_ms,
                                         passes=self.passes, max_passes=MAX_PASSES)
            except TranslationTimeout:
                raise TranslationTimedOut(self.deadline.seconds) from None
        return self._ts

    def system(self) -> System:
        if self._system is None:
            self._system = System(self.tree, self.bound, self.mode, self.period_ms,
                                  tick_cap=model_tick_cap(self.tree, self.bound, [self.prop]))
        return self._system

    def result(self, verdict: Verdict, engine: str, reason: str, *, trace: object = None,
               bound: int | None = None) -> CheckResult:
        return CheckResult(self.prop, verdict, engine, trace, bound, reason,  # type: ignore[arg-type]
                           time.monotonic() - self.started, None)

    def more_passes(self) -> bool:
        """After an overflow: translate again with twice the passes (False at the limit)."""
        current = self.ts().passes
        if current >= MAX_PASSES:
            return False
        self.passes = min(current * 2, MAX_PASSES)
        self._ts = None
        return True

    def unless_diverging(self, result: CheckResult) -> CheckResult:
        """``result``, or UNKNOWN when it is a pass of the symbolic engines for a property a
        tick that never returns violates (liveness, and termination or response ``within``
        N) while the translation has such ticks: the symbolic engines cut them off as steps
        without a next state (which keeps safety verdicts exact), and only the explicit
        engine follows them."""
        prop = self.prop
        owed = self.liveness or (prop.kind in (PropertyKind.TERMINATION, PropertyKind.RESPONSE)
                                 and prop.within is not None)
        if not owed or result.verdict not in (Verdict.PROVED, Verdict.HOLDS_UP_TO) or \
                result.engine == "auto:explicit" or self._ts is None:
            return result
        ts = self._ts
        if is_false(ts.divergence_formula):
            return result
        left_s = self.deadline.remaining()
        budget = Deadline(DIVERGENCE_CHECK_S if left_s is None else min(DIVERGENCE_CHECK_S, max(left_s, 0.0)))
        solver = new_solver()
        cur, inputs = ts.current(), ts.input_consts()
        solver.add(ts.domain(cur), ts.input_domain(inputs), z3.Not(ts.fault(cur)), ts.divergence_formula)
        if check_sat(solver, deadline=budget).unsat:
            return result
        return self.result(Verdict.UNKNOWN, result.engine,
                           f"{result.reason}, but a tick of this tree may never return (the wake-up passes of a "
                           "tickOnce, or a BT.CPP 3.8 loop, can repeat forever), which the symbolic engines do not "
                           "follow: the explicit engine does",
                           bound=result.bound)

    # --- from paths to verdicts -------------------------------------------------------------

    def from_path(self, path: Path, engine: str) -> CheckResult | None:
        """The verdict a path shows (None: an overflow, translate with more passes)."""
        if path.end is End.OVERFLOW:
            if self.more_passes():
                return None
            if self.mode is TickMode.ROOT:
                return self.result(Verdict.UNKNOWN, engine, f"a BT.CPP 3.8 Repeat or RetryUntilSuccessful can go "
                                                            f"round more than {MAX_PASSES} times in one tick (tick "
                                                            f"{path.ticks}); the symbolic engines do not unroll more")
            return self.result(Verdict.UNKNOWN, engine, f"tickOnce can need more than {MAX_PASSES} wake-up passes "
                                                        f"(tick {path.ticks}); the symbolic engines do not unroll more")
        if path.end is End.ERROR:
            why = f": {path.reason}" if path.reason else ""
            return self.result(Verdict.UNKNOWN, engine, f"the tree reaches a step where BT.CPP raises, at tick "
                                                        f"{path.ticks}{why}")
        observations = [{k: v for k, v in obs.items() if k != "tick"} for obs in path.observations]
        events = path.events
        start = path.loop_start
        if start is not None:
            # the TS loop closes on the core state; one more round closes it on whole states
            observations = observations + observations[start + 1:]
            events = events + events[start:] if events else events
            start = path.ticks
        try:
            trace = None
            if events:  # steered by the leaf events: no search over the tick's branches
                trace = guided_replay(self.system(), observations, self.prop,  # type: ignore[arg-type]
                                      loop_start=start, events=events)
            if trace is None:
                trace = guided_replay(self.system(), observations, self.prop,  # type: ignore[arg-type]
                                      loop_start=start)
        except CarveError as error:
            return self.result(Verdict.UNKNOWN, engine, f"the counterexample could not be replayed: {error.message}")
        wanted = "proved" if self.reachable else "violated"
        if trace is None or trace.verdict != wanted:
            what = "witness" if self.reachable else "counterexample"
            return self.result(Verdict.UNKNOWN, engine, f"the symbolic {what} ({path.ticks} ticks) does not replay on "
                                                        "the concrete system")
        if self.reachable:
            return self.result(Verdict.PROVED, engine, f"reachable at tick {path.ticks} (witness trace)", trace=trace)
        if start is not None:
            return self.result(Verdict.VIOLATED, engine, f"a fair loop from tick {start} to tick "
                                                         f"{len(observations) - 1} keeps it pending", trace=trace)
        record = trace.steps[-1].monitor(self.prop.name) if trace.steps else None
        detail = f": {record.detail}" if record is not None and record.detail else ""
        return self.result(Verdict.VIOLATED, engine, f"violated at tick {path.ticks}{detail}", trace=trace)

    def none_found(self, outcome: Outcome, engine: str) -> CheckResult:
        """No path: a proof (complete), or a bound."""
        if outcome.complete:
            if self.reachable:
                return self.result(Verdict.VIOLATED, engine, f"no reachable state satisfies the formula "
                                                             f"({outcome.reason})")
            return self.result(Verdict.PROVED, engine, f"holds on every {'fair path' if self.liveness else 'path'} "
                                                       f"({outcome.reason})")
        if self.reachable:
            return self.result(Verdict.UNKNOWN, engine, f"not reached within the first {outcome.bound} ticks",
                               bound=outcome.bound)
        what = "no fair lasso" if self.liveness else "no violation"
        return self.result(Verdict.HOLDS_UP_TO, engine, f"{what} within the first {outcome.bound} ticks",
                           bound=outcome.bound)

    def unknown(self, outcome: Outcome, engine: str) -> CheckResult:
        bound = outcome.bound if outcome.bound > 0 else None
        detail = f"; no violation within the first {bound} ticks" if bound and not self.reachable else ""
        return self.result(Verdict.UNKNOWN, engine, f"{outcome.reason or 'unknown'}{detail}", bound=bound)

    def decide(self, run: Callable[[], Outcome], engine: str, *, path_states: Callable[[Path], Path] | None = None
               ) -> CheckResult:
        """Run an engine (again after an overflow) and turn its outcome into a verdict."""
        while True:
            if self.deadline.expired():  # an engine started after the deadline does nothing
                return self.result(Verdict.UNKNOWN, engine, "timeout")
            try:
                outcome = run()
            except TranslationTimedOut as timed_out:  # translating again, with more passes
                return self.result(Verdict.UNKNOWN, engine, str(timed_out))
            if outcome.answer is Answer.SAT:
                assert outcome.path is not None
                path = path_states(outcome.path) if path_states is not None else outcome.path
                verdict = self.from_path(path, engine)
                if verdict is None:
                    continue
                return verdict
            if outcome.answer is Answer.UNSAT:
                return self.none_found(outcome, engine)
            return self.unknown(outcome, engine)

    # --- engines ----------------------------------------------------------------------------

    def bmc(self, max_depth: int = DEFAULT_MAX_DEPTH, deadline: Deadline | None = None) -> CheckResult:
        budget = deadline or self.deadline
        if self.liveness:
            result = self.decide(lambda: lasso(self.ts(), max_depth=max_depth, deadline=budget), "bmc")
        else:
            result = self.decide(lambda: bmc(self.ts(), max_depth=max_depth, deadline=budget,
                                             target=self.reachable), "bmc")
        if result.verdict is Verdict.UNKNOWN and result.bound is not None and not self.reachable and \
                budget.expired() and "replay" not in result.reason and "raises" not in result.reason:
            what = "no fair lasso" if self.liveness else "no violation"
            return self.result(Verdict.HOLDS_UP_TO, "bmc", f"{what} within the first {result.bound} ticks "
                                                            "(the time budget was spent)", bound=result.bound)
        return result

    def safety_ts(self) -> tuple[TransitionSystem, list[z3.BoolRef]]:
        """The safety problem (liveness through liveness-to-safety), specialised on the
        structural invariants Houdini proves, and the proven invariants that remain."""
        ts = self.ts()
        key = (id(ts), self.liveness)
        cached = self._prepared.get(key)
        if cached is None:
            problem = liveness_to_safety(ts) if self.liveness else ts
            # Houdini drops one counterexample's worth of candidates per query: on a big
            # tree it can eat the whole budget, so it gets a share (past it: no lemmas)
            remaining = self.deadline.remaining()
            budget = Deadline(None if remaining is None else remaining * HOUDINI_SHARE)
            lemmas = houdini(problem, problem.candidates, budget)
            specialised, _, rest = problem.specialize(lemmas)
            cached = (specialised, rest)
            self._prepared[key] = cached
        return cached

    def plain_induction(self) -> CheckResult:
        """k-induction for k <= :data:`AUTO_PLAIN_K` without lemmas, on a share of the
        budget: quick for a property that is (nearly) inductive on its own."""
        remaining = self.deadline.remaining()
        if remaining is not None and remaining <= 0.0:
            return self.result(Verdict.UNKNOWN, "kind", "timeout")
        budget = Deadline(None if remaining is None else remaining * AUTO_PLAIN_SHARE)
        problem = liveness_to_safety(self.ts()) if self.liveness else self.ts()
        return self.decide(lambda: kinduction(problem, max_k=AUTO_PLAIN_K, deadline=budget, target=self.reachable,
                                              lemmas=[]),
                           "kind", path_states=self.l2s_path if self.liveness else None)

    def local_induction(self, checked_ticks: int, from_k: int = 0) -> CheckResult | None:
        """PROVED by induction on an abstraction (:func:`local_induction`), on a share of the budget;
        ``checked_ticks`` ticks from the start were found free of violations and faults."""
        remaining = self.deadline.remaining()
        if remaining is not None and remaining <= 0.0:
            return None
        budget = Deadline(None if remaining is None else remaining * AUTO_LOCAL_SHARE)
        ts = self.ts()
        proof = local_induction(ts, max_k=AUTO_PLAIN_K, checked_ticks=checked_ticks, deadline=budget, from_k=from_k)
        if proof is None:
            return None
        k, kept = proof
        return self.result(Verdict.PROVED, "kind", f"holds on every path ({k + 1}-inductive on an abstraction that "
                                                   f"keeps {kept} of {len(ts.state)} state variables)")

    def kind(self, max_k: int = DEFAULT_MAX_DEPTH) -> CheckResult:
        def run() -> Outcome:
            problem, lemmas = self.safety_ts()
            return kinduction(problem, max_k=max_k, deadline=self.deadline, target=self.reachable, lemmas=lemmas)
        return self.decide(run, "kind", path_states=self.l2s_path if self.liveness else None)

    def pdr(self) -> CheckResult:
        def run() -> Outcome:
            problem, lemmas = self.safety_ts()
            return pdr(problem, deadline=self.deadline, target=self.reachable, lemmas=lemmas)[0]
        return self.decide(run, "pdr", path_states=self.l2s_path if self.liveness else None)

    @staticmethod
    def l2s_path(path: Path) -> Path:
        """A path of the liveness-to-safety TS as a lasso of the TS (its observations are
        the TS's observables already)."""
        if path.end is not End.BAD:
            return path
        start = loop_start(path.states)
        return Path(path.states, path.inputs, End.LOOP, start, path.reason, path.observations, path.events)

    def explicit(self, timeout_s: float | None = None, max_states: int | None = None) -> CheckResult:
        remaining = self.deadline.remaining()
        budget = timeout_s if timeout_s is not None else (remaining if remaining is not None else 60.0)
        kwargs = {"max_states": max_states} if max_states is not None else {}
        result = check_explicit(self.system(), self.prop, timeout_s=max(budget, 0.01), **kwargs)  # type: ignore[arg-type]
        return result

    def auto(self, timeout_s: float | None, explicit: bool = True) -> CheckResult:
        try:
            return self.portfolio(timeout_s, explicit)
        except TranslationTimedOut as timed_out:  # an engine translated again, with more passes
            return self.result(Verdict.UNKNOWN, "auto", str(timed_out))

    def portfolio(self, timeout_s: float | None, explicit: bool) -> CheckResult:
        if explicit:
            share = (timeout_s or 60.0) * AUTO_EXPLICIT_SHARE
            try:
                first = self.explicit(timeout_s=share, max_states=AUTO_EXPLICIT_STATES)
            except CarveError as error:  # e.g. the System raises where BT.CPP would
                first = self.result(Verdict.UNKNOWN, "explicit", error.message)
            if first.verdict is not Verdict.UNKNOWN:
                return renamed(first, "auto:explicit")
        if not self.reachable and not self.liveness:
            proof = effects.prove(self.bound, self.prop, self.deadline)
            if proof is not None:
                return self.result(Verdict.PROVED, "auto:effects", f"holds on every path ({proof})")
        try:
            self.ts()
        except Unsupported as unsupported:
            if explicit:
                return renamed(first, "auto:explicit", f"{first.reason}; {unsupported}")
            return self.result(Verdict.UNKNOWN, "auto", str(unsupported))
        asked_k = 0  # the localized induction's k asked so far
        if not self.reachable and not self.liveness:
            # an invariant 1-inductive on an abstraction needs only its initial states checked
            initial = self.bmc(max_depth=0)
            if initial.verdict is Verdict.HOLDS_UP_TO and initial.bound == 0:
                local = self.local_induction(0)
                if local is not None:
                    return renamed(local, "auto:kind")
                asked_k = 1
        remaining = self.deadline.remaining()  # 0.0 once spent: the quick run gets no more
        quick = Deadline(min((timeout_s or 60.0) * AUTO_BMC_SHARE, 1e9 if remaining is None else remaining))
        found = self.bmc(max_depth=AUTO_BMC_DEPTH, deadline=quick)
        if found.verdict in (Verdict.VIOLATED,) or (self.reachable and found.verdict is Verdict.PROVED):
            return renamed(found, "auto:bmc")
        if found.verdict is Verdict.HOLDS_UP_TO and found.bound and not self.liveness:
            local = self.local_induction(found.bound, from_k=asked_k)
            if local is not None:
                return renamed(local, "auto:kind")
        if not self.reachable:
            plain = self.plain_induction()
            if plain.verdict in (Verdict.PROVED, Verdict.VIOLATED):
                return renamed(plain, "auto:kind")
        proved = self.pdr()
        if proved.verdict is not Verdict.UNKNOWN:
            return renamed(proved, "auto:pdr")
        if not self.deadline.expired():
            induced = self.kind()
            if induced.verdict in (Verdict.PROVED, Verdict.VIOLATED):
                return renamed(induced, "auto:kind")
        if found.verdict is Verdict.HOLDS_UP_TO:
            return renamed(found, "auto:bmc", f"{found.reason}; PDR: {proved.reason}")
        return renamed(proved, "auto:pdr")


def renamed(result: CheckResult, engine: str, reason: str | None = None, *, seconds: float | None = None
            ) -> CheckResult:
    """``result`` credited to ``engine`` (with another reason or time, when given)."""
    return CheckResult(result.property, result.verdict, engine, result.trace, result.bound,
                       result.reason if reason is None else reason,
                       result.seconds if seconds is None else seconds, result.states)


def check(tree: Tree, bound: BoundModel, prop: Property, engine: str = "auto", timeout_s: float | None = 30.0,
          mode: TickMode | None = None, *, period_ms: int = 100, max_depth: int | None = None,
          explicit: bool = True) -> CheckResult:
    """Decide one property with ``engine`` within ``timeout_s`` seconds (None: no limit);
    ``explicit=False`` keeps ``auto`` from trying the explicit engine (it was tried)."""
    if engine not in ENGINES:
        raise CarveError(f"unknown engine '{engine}'", choices=ENGINES)
    started = time.monotonic()
    try:
        return _decide(tree, bound, prop, engine, timeout_s, mode, period_ms, max_depth, explicit, started)
    except (z3.Z3Exception, MemoryError, RecursionError) as error:
        # a solver or a translation that ran out of memory has decided nothing: UNKNOWN, never a crash
        # whose exit code reads as a verdict
        value = getattr(error, "value", None)  # z3's message, as bytes
        detail = value.decode(errors="replace") if isinstance(value, bytes) else str(error) or type(error).__name__
        return CheckResult(prop, Verdict.UNKNOWN, engine, None, None, f"the engines failed: {detail}",
                           time.monotonic() - started, None)


def _decide(tree: Tree, bound: BoundModel, prop: Property, engine: str, timeout_s: float | None,
            mode: TickMode | None, period_ms: int, max_depth: int | None, explicit: bool,
            started: float) -> CheckResult:
    work = _Check(tree, bound, prop, mode, period_ms, Deadline(timeout_s), started)
    unbounded = refusal(tree, bound, prop)  # no engine can saturate `tick` for it
    if unbounded is not None:
        return work.result(Verdict.UNKNOWN, engine, unbounded)
    if engine == "explicit":
        return work.explicit(timeout_s)
    if engine == "auto":
        # the time of the whole portfolio, not only of the engine whose answer is reported
        result = work.auto(timeout_s, explicit)
        return renamed(work.unless_diverging(result), result.engine, seconds=time.monotonic() - started)
    try:
        work.ts()
    except Unsupported as unsupported:
        return work.result(Verdict.UNKNOWN, engine, str(unsupported))
    if engine == "bmc":
        return work.unless_diverging(work.bmc(max_depth if max_depth is not None else DEFAULT_MAX_DEPTH))
    if engine == "kind":
        return work.unless_diverging(work.kind(max_depth if max_depth is not None else DEFAULT_MAX_DEPTH))
    return work.unless_diverging(work.pdr())


def check_properties(tree: Tree, bound: BoundModel, props: Sequence[Property], *, engine: str = "auto",
                     timeout_s: float = 30.0, mode: TickMode | None = None,
                     period_ms: int = 100) -> list[CheckResult]:
    """One result per property, in order; ``timeout_s`` [s] applies to each property."""
    return [check(tree, bound, prop, engine, timeout_s, mode, period_ms=period_ms) for prop in props]


__all__ = ["check", "check_properties", "renamed", "ENGINES", "MAX_PASSES", "AUTO_EXPLICIT_SHARE",
           "AUTO_EXPLICIT_STATES", "is_liveness"]
