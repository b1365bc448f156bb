"""PDR: Z3's Spacer on constrained Horn clauses of the transition system.

    Inv(v)  <-  init(v) ∧ dom(v)
    Inv(v') <-  Inv(v) ∧ ¬fault(v) ∧ T(v, i, v')
    Err     <-  Inv(v) ∧ (goal(v) ∨ fault(v))

``Err`` not derivable (UNSAT) means Spacer found an inductive invariant; it is *not*
trusted: the interpretation of ``Inv`` is checked by fresh plain solvers (initiation,
consecution, safety) before a proof is reported, and a failed check is an UNKNOWN with
the reason. ``Err`` derivable (SAT) comes with a derivation, from which the states of
the counterexample are read; the caller replays them on the concrete system before
reporting a violation. Spacer's inlining transformations are off (see
:mod:`carve.check.solver`). Spacer runs in a new process killed at the deadline (:mod:`carve.check.spacer_child`:
it does not always heed z3's interrupt, and in a process with a history its search
depends on that history), which reads the clauses as SMT-LIB text and answers in plain
values: the counterexample's states, or the invariant as SMT-LIB text.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Sequence

import z3  # type: ignore[import-untyped]

from carve.check.bmc import End, Outcome, Path, StateValues, decode_values
from carve.check.kinduction import houdini
from carve.check.solver import CHILD_GRACE_S, Answer, ChildFailed, Deadline, is_valid
from carve.translate.terms import Substitution
from carve.translate.ts import TransitionSystem


@dataclass
class Proof:
    """An inductive invariant of the TS (over its canonical current constants), checked."""

    invariant: z3.BoolRef
    lemmas: int


def _sort(kind: str) -> z3.SortRef:
    return z3.BoolSort() if kind == "bool" else z3.IntSort()


def pdr(ts: TransitionSystem, *, deadline: Deadline | None = None, target: bool = False,
        lemmas: Sequence[z3.BoolRef] | None = None) -> tuple[Outcome, Proof | None]:
    """Spacer on the TS: a checked proof, a counterexample path, or UNKNOWN.

    ``lemmas`` (default: the Houdini-filtered structural candidates) are proven
    invariants that restrict the transition rule."""
    if lemmas is None:
        lemmas = houdini(ts, ts.candidates, deadline)
    strengthening = z3.And(*lemmas) if lemmas else z3.BoolVal(True)
    try:
        answer = _spacer(ts, strengthening, target, deadline)
    except ChildFailed as failed:
        return Outcome(Answer.UNKNOWN, None, 0, f"Spacer failed: {failed}"), None
    if answer is None:
        return Outcome(Answer.UNKNOWN, None, 0, "Spacer: timeout"), None
    if answer.answer is Answer.UNKNOWN:
        return Outcome(Answer.UNKNOWN, None, 0, answer.reason), None
    if answer.answer is Answer.SAT:
        states = list(answer.states)
        end = _classify(ts, states[-1])
        path = Path(states, [], end, None, "", [decode_values(ts, s) for s in states])
        return Outcome(Answer.SAT, path, len(states) - 1), None
    # UNSAT: an invariant. Check it independently before trusting it.
    cur = ts.current()
    try:
        found = z3.parse_smt2_string(f"(assert {answer.invariant})", decls={str(c): c for c in cur.values()})
    except z3.Z3Exception as exc:
        return Outcome(Answer.UNKNOWN, None, 0, f"Spacer's invariant could not be read: {exc}"), None
    invariant = z3.And(*found, strengthening)
    checked, why = check_invariant(ts, invariant, deadline, target)
    if not checked:
        return Outcome(Answer.UNKNOWN, None, 0, f"Spacer's invariant did not check: {why}"), None
    return Outcome(Answer.UNSAT, None, 0, f"inductive invariant of {answer.lemmas} lemma(s), checked",
                   complete=True), Proof(invariant, answer.lemmas)


@dataclass(frozen=True)
class _SpacerAnswer:
    """Spacer's answer in plain values (it may come from a child process): the states of
    a counterexample (SAT), the invariant over the current-state constants as SMT-LIB
    text and its number of lemmas (UNSAT), or why not (UNKNOWN)."""

    answer: Answer
    reason: str = ""
    states: tuple[StateValues, ...] = ()
    invariant: str = ""
    lemmas: int = 0


def child_deadline(remaining_s: float | None) -> float | None:
    """When the Spacer process is told to stop, on ``time.monotonic()`` (the system's
    clock, the same in every process; it is killed a little after anyway)."""
    return time.monotonic() + remaining_s if remaining_s is not None else None


def _spacer(ts: TransitionSystem, strengthening: z3.BoolRef, target: bool, deadline: Deadline | None
            ) -> _SpacerAnswer | None:
    """Spacer on the Horn clauses of ``ts``, in a new process (:mod:`carve.check.spacer_child`)
    killed at the deadline (None: no answer by then)."""
    clauses = z3.Fixedpoint()  # only to write the clauses down
    sorts = [_sort(var.kind) for var in ts.state]
    inv = z3.Function("Inv", *sorts, z3.BoolSort())
    err = z3.Bool("Err")
    clauses.register_relation(inv)
    clauses.register_relation(err.decl())
    cur, nxt, inp = ts.current(), ts.primed(), ts.input_consts()
    clauses.declare_var(*cur.values(), *nxt.values(), *inp.values())
    now = [cur[var.name] for var in ts.state]
    after = [nxt[var.name] for var in ts.state]
    goal = ts.target_formula if target else ts.bad_formula
    assert goal is not None
    fault = z3.Or(ts.error_formula, ts.overflow_formula)
    clauses.rule(inv(*now), z3.And(ts.init_formula, ts.domain(cur)))
    clauses.rule(inv(*after), z3.And(inv(*now), strengthening, z3.Not(fault), ts.trans_formula))
    clauses.rule(err, z3.And(inv(*now), z3.Or(goal, fault)))
    remaining = deadline.remaining() if deadline is not None else None
    if remaining is not None and remaining <= 0.0:
        return None
    request = json.dumps({"clauses": clauses.sexpr(), "variables": [[var.name, var.kind] for var in ts.state],
                          "until": child_deadline(remaining)})
    try:
        done = subprocess.run([sys.executable, "-m", "carve.check.spacer_child"], input=request, text=True,
                              capture_output=True,
                              timeout=remaining + CHILD_GRACE_S if remaining is not None else None)
    except subprocess.TimeoutExpired:  # killed: Spacer heeds neither its timeout nor an interrupt
        return None
    if done.returncode != 0:
        last = done.stderr.strip().splitlines()[-1:] or [f"exit code {done.returncode}"]
        raise ChildFailed(f"the Spacer process failed: {last[0]}")
    answer = json.loads(done.stdout)
    return _SpacerAnswer(Answer[answer["answer"]], answer.get("reason", ""), tuple(answer.get("states", ())),
                         answer.get("invariant", ""), answer.get("lemmas", 0))


def check_invariant(ts: TransitionSystem, invariant: z3.ExprRef, deadline: Deadline | None,
                    target: bool = False) -> tuple[bool, str]:
    """Initiation, consecution and safety of ``invariant`` ∧ dom, each by a fresh solver."""
    cur, nxt, inp = ts.current(), ts.primed(), ts.input_consts()
    goal = ts.target_formula if target else ts.bad_formula
    assert goal is not None
    j = z3.And(invariant, ts.domain(cur))
    j_next = Substitution([(cur[v.name], nxt[v.name]) for v in ts.state])(j)
    fault = z3.Or(ts.error_formula, ts.overflow_formula)
    del inp
    for name, formula in (("initiation", z3.Implies(ts.init_formula, j)),
                          ("safety", z3.Implies(j, z3.Not(z3.Or(goal, fault)))),
                          ("consecution", z3.Implies(z3.And(j, ts.trans_formula), j_next))):
        result = is_valid(formula, deadline)
        if not result.unsat:
            return False, f"{name} {'fails' if result.sat else 'is unknown (' + result.reason + ')'}"
    return True, ""


def _classify(ts: TransitionSystem, state: StateValues) -> End:
    if state.get("err"):
        return End.ERROR
    if state.get("ovf"):
        return End.OVERFLOW
    return End.BAD


__all__ = ["pdr", "Proof", "check_invariant"]
