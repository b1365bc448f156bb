"""k-induction with simple-path constraints: unbounded proofs of invariants.

P (no bad state, no fault) is proved when, for some k, no path of the transition system
from an initial state reaches ¬P within k ticks (the base case, BMC) and no simple path
of k+1 P-states (pairwise distinct, each within the variables' domains) has a ¬P
successor (the inductive step). On a finite system the simple-path constraint makes this
complete: k never needs to exceed the longest simple path. A proof is re-checked by a
fresh solver before it is reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import z3  # type: ignore[import-untyped]

from carve.check.bmc import End, Outcome, Unroller, classify, goal_of
from carve.check.solver import Answer, Deadline, check, new_solver
from carve.translate.terms import Substitution
from carve.translate.ts import TransitionSystem


@dataclass
class _Step:
    solver: z3.Solver
    unroller: Unroller
    length: int  # states asserted so far (u_0 .. u_{length-1})


def _good(ts: TransitionSystem, v: dict[str, z3.ExprRef], target: bool) -> z3.BoolRef:
    return z3.Not(z3.Or(goal_of(ts, v, target), ts.fault(v)))


def _distinct(ts: TransitionSystem, a: dict[str, z3.ExprRef], b: dict[str, z3.ExprRef]) -> z3.BoolRef:
    return z3.Or([a[var.name] != b[var.name] for var in ts.state])


def _step_query(ts: TransitionSystem, k: int, target: bool, deadline: Deadline | None, tag: str,
                strengthening: z3.BoolRef, distinct: bool = True) -> Answer:
    """Whether k+1 good states (``distinct`` ones) in a row can be followed by a bad one (SAT: yes)."""
    solver = new_solver(deadline)
    unroller = Unroller(ts, tag)
    for j in range(k + 2):
        solver.add(ts.domain(unroller.state(j)))
        solver.add(ts.at(strengthening, unroller.state(j)))
    for j in range(k + 1):
        solver.add(unroller.trans(j))
        solver.add(_good(ts, unroller.state(j), target))
        for i in range(j if distinct else 0):
            solver.add(_distinct(ts, unroller.state(i), unroller.state(j)))
    solver.add(z3.Not(_good(ts, unroller.state(k + 1), target)))
    return check(solver, deadline=deadline).answer


def local_induction(ts: TransitionSystem, *, max_k: int, checked_ticks: int, deadline: Deadline | None = None,
                    max_share: float = 0.5, from_k: int = 0) -> tuple[int, int] | None:
    """A proof of the invariant on abstractions (:meth:`TransitionSystem.localized`).

    The first abstraction keeps the variables the property reads; each next one also
    those their next values read, while it keeps at most ``max_share`` of the state. On
    each, the inductive step "k+1 good states in a row, then a bad one" is asked for
    k <= min(``max_k``, ``checked_ticks``) -- without the distinct-states constraint,
    which is sound only on the system itself. ``checked_ticks`` is how many ticks a
    bounded search found free of violations and faults on the full system: the base
    case. ``from_k``: the smaller k were asked already. Returns (k, variables kept) of the
    proof, or None."""
    if ts.bad_formula is None:
        return None
    keep = ts.state_names(ts.bad_formula)
    while len(keep) <= max_share * len(ts.state):
        local = ts.localized(keep)
        for k in range(from_k, min(max_k, checked_ticks) + 1):
            answer = _step_query(local, k, False, deadline, "l", z3.BoolVal(True), distinct=False)
            if answer is Answer.UNSAT:
                return k, len(keep)
            if answer is Answer.UNKNOWN:
                return None
        wider = ts.depends_on(keep)
        if wider == keep:
            return None
        keep = wider
    return None


def houdini(ts: TransitionSystem, candidates: Sequence[z3.BoolRef], deadline: Deadline | None = None,
            cap_s: float | None = None, assume: Sequence[z3.BoolRef] = ()) -> list[z3.BoolRef]:
    """The largest subset of ``candidates`` that is an inductive invariant (Houdini).

    Candidates false in some initial state are dropped, then, while some transition from
    a (non-fault, in-domain) state satisfying all of them leads to a state violating
    some, those are dropped. What remains holds initially and is preserved: an invariant.
    ``assume`` are invariants already proven (they restrict the states considered).
    An unknown answer gives up (nothing is kept).
    """
    kept = list(candidates)
    if not kept:
        return []
    known = z3.And(*assume) if assume else z3.BoolVal(True)
    cur, nxt = ts.current(), ts.primed()
    pairs = [(cur[var.name], nxt[var.name]) for var in ts.state]
    initial = new_solver(deadline, cap_s=cap_s)
    initial.add(ts.init_formula, ts.domain(cur))
    while kept:
        result = check(initial, z3.Not(z3.And(*kept)), deadline=deadline)
        if result.answer is Answer.UNSAT:
            break
        if result.answer is Answer.UNKNOWN:
            return []
        model = initial.model()
        kept = [c for c in kept if z3.is_true(model.eval(c, model_completion=True))]
    step = new_solver(deadline, cap_s=cap_s)
    step.add(ts.domain(cur), z3.Not(ts.fault(cur)), known, ts.trans_formula)
    # one flag per candidate for its value after the transition (a single substitution)
    flags = [z3.Bool(f"houdini!{i}") for i in range(len(kept))]
    step.add(Substitution(pairs)(z3.And(*[f == c for f, c in zip(flags, kept)])))
    alive = list(range(len(kept)))
    while alive:
        result = check(step, z3.And(*[kept[i] for i in alive]), z3.Not(z3.And(*[flags[i] for i in alive])),
                       deadline=deadline)
        if result.answer is Answer.UNSAT:
            break
        if result.answer is Answer.UNKNOWN:
            return []
        model = step.model()
        alive = [i for i in alive if z3.is_true(model.eval(flags[i], model_completion=True))]
    return [kept[i] for i in alive]


def kinduction(ts: TransitionSystem, *, max_k: int, deadline: Deadline | None = None,
               target: bool = False, lemmas: Sequence[z3.BoolRef] | None = None) -> Outcome:
    """PROVED (``complete``), a shortest path to ¬P, or nothing within ``max_k``.

    ``lemmas`` (default: the Houdini-filtered structural candidates of the TS) are
    proven invariants assumed in every state of the inductive step."""
    if lemmas is None:
        lemmas = houdini(ts, ts.candidates, deadline)
    strengthening = z3.And(*lemmas) if lemmas else z3.BoolVal(True)
    base = new_solver(deadline)
    base_unroller = Unroller(ts, "b")
    base.add(ts.init(base_unroller.state(0)))
    base.add(ts.domain(base_unroller.state(0)))
    step = _Step(new_solver(deadline), Unroller(ts, "s"), 0)
    step.solver.add(ts.domain(step.unroller.state(0)))
    step.solver.add(ts.at(strengthening, step.unroller.state(0)))
    for k in range(max_k + 1):
        if deadline is not None and deadline.expired():  # before unrolling more
            return Outcome(Answer.UNKNOWN, None, max(k - 1, 0), "timeout")
        # base case: no path of k ticks to ¬P
        v = base_unroller.state(k)
        bad = z3.Not(_good(ts, v, target))
        result = check(base, bad, deadline=deadline)
        if result.answer is Answer.SAT:
            model = base.model()
            return Outcome(Answer.SAT, base_unroller.path(model, k, classify(ts, model, v)), k)
        if result.answer is Answer.UNKNOWN:
            return Outcome(Answer.UNKNOWN, None, max(k - 1, 0), result.reason)
        base.add(z3.Not(bad))
        base.add(base_unroller.trans(k))
        # inductive step: k+1 distinct good states, then a bad one
        solver, unroller = step.solver, step.unroller
        u_k = unroller.state(k)
        solver.add(_good(ts, u_k, target))
        solver.add(unroller.trans(k))
        solver.add(ts.domain(unroller.state(k + 1)))
        solver.add(ts.at(strengthening, unroller.state(k + 1)))
        for i in range(k):
            solver.add(_distinct(ts, unroller.state(i), u_k))
        result = check(solver, z3.Not(_good(ts, unroller.state(k + 1), target)), deadline=deadline)
        if result.answer is Answer.UNSAT:
            # an independent re-check of the inductive step by a fresh solver
            again = _step_query(ts, k, target, deadline, "r", strengthening)
            if again is Answer.UNSAT:
                return Outcome(Answer.UNSAT, None, k, f"{k + 1}-inductive", complete=True)
            return Outcome(Answer.UNKNOWN, None, k, f"the inductive step at k={k} did not re-check ({again.value})")
        if result.answer is Answer.UNKNOWN:
            return Outcome(Answer.UNKNOWN, None, k, result.reason)
    return Outcome(Answer.UNSAT, None, max_k, f"not {max_k + 1}-inductive")


__all__ = ["kinduction", "houdini", "local_induction", "End"]
