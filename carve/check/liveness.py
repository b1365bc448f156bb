"""Liveness under fairness: lasso counterexamples and liveness-to-safety proofs.

A liveness property is encoded by :mod:`carve.translate.props` as a *persistence*
obligation: a counterexample is a fair path on which ``persist`` holds from some point
on forever (``eventually f``: f has never held; ``response``: a trigger is pending;
``termination``: the root never returned SUCCESS/FAILURE). Fairness assumptions are
Streett pairs (request, grant): a fair loop that contains a request state contains a
grant state (``eventually_succeeds: leaf`` - ticked -> succeeded; ``infinitely_often:
f`` - true -> f). The loop of a lasso is the states its ticks enter (``l+1..k``).

- :func:`lasso`: BMC for a lasso ``v_0 .. v_k`` with ``v_l == v_k`` on the *core*
  variables (the last tick's observables are functions of the transition, so equal
  cores repeat the same loop forever), ``persist`` in ``v_l .. v_k`` and every fairness
  pair met inside the loop; no fault on the path.
- :func:`liveness_to_safety`: the Biere-Artho-Schuppan reduction. A copy of the state
  is saved at a nondeterministic point; ``bad`` = the current state equals the saved one
  while ``persist`` held and every fairness pair was met since. The result is a safety
  problem for PDR (or k-induction): no such "loop closed" state is reachable iff no fair
  lasso exists, which on a finite system means the property holds on every fair path.
"""

from __future__ import annotations

from dataclasses import replace

import z3  # type: ignore[import-untyped]

from carve.check.bmc import End, Outcome, Unroller
from carve.check.solver import Answer, Deadline, check, new_solver
from carve.translate.terms import Substitution, and_, or_
from carve.translate.ts import Liveness, TransitionSystem, Var


def _at(ts: TransitionSystem, term: z3.BoolRef, v: dict[str, z3.ExprRef]) -> z3.BoolRef:
    return ts.at(term, v)


def lasso(ts: TransitionSystem, *, max_depth: int, deadline: Deadline | None = None) -> Outcome:
    """The shortest fair lasso (at most ``max_depth`` ticks) keeping the property pending."""
    live = ts.liveness
    assert live is not None
    solver = new_solver(deadline)
    unroller = Unroller(ts, "l")
    v0 = unroller.state(0)
    solver.add(ts.init(v0), ts.domain(v0), z3.Not(ts.fault(v0)))
    persist: list[z3.BoolRef] = [_at(ts, live.persist, v0)]
    requests: list[list[z3.BoolRef]] = [[_at(ts, r, v0) for r, _, _ in live.fairness]]
    grants: list[list[z3.BoolRef]] = [[_at(ts, g, v0) for _, g, _ in live.fairness]]
    for k in range(1, max_depth + 1):
        solver.add(unroller.trans(k - 1))
        vk = unroller.state(k)
        solver.add(z3.Not(ts.fault(vk)))
        persist.append(_at(ts, live.persist, vk))
        requests.append([_at(ts, r, vk) for r, _, _ in live.fairness])
        grants.append([_at(ts, g, vk) for _, g, _ in live.fairness])
        loops = []
        for start in range(k):
            vl = unroller.state(start)
            same = and_(*[vl[var.name] == vk[var.name] for var in ts.core])
            pending = and_(*persist[start:k + 1])
            fair = []
            for p in range(len(live.fairness)):
                inside = range(start + 1, k + 1)
                fair.append(or_(and_(*[z3.Not(requests[j][p]) for j in inside]),
                                or_(*[grants[j][p] for j in inside])))
            loops.append((start, and_(same, pending, *fair)))
        selectors = [z3.Bool(f"loop@{k}@{start}") for start, _ in loops]
        for selector, (_, condition) in zip(selectors, loops):
            solver.add(z3.Implies(selector, condition))
        result = check(solver, or_(*selectors), deadline=deadline)
        if result.answer is Answer.SAT:
            model = solver.model()
            start = next(s for s, sel in zip(range(k), selectors) if z3.is_true(model.eval(sel, model_completion=True)))
            return Outcome(Answer.SAT, unroller.path(model, k, End.LOOP, start), k)
        if result.answer is Answer.UNKNOWN:
            return Outcome(Answer.UNKNOWN, None, k - 1, result.reason)
    return Outcome(Answer.UNSAT, None, max_depth)


def liveness_to_safety(ts: TransitionSystem) -> TransitionSystem:
    """The safety TS whose bad states close a fair pending loop of ``ts`` (see module doc)."""
    live = ts.liveness
    assert live is not None
    cur = ts.current()
    base = [(cur[var.name], ts.next_terms[var.name]) for var in ts.state]

    to_next = Substitution(base)

    def after(term: z3.BoolRef) -> z3.BoolRef:
        return to_next(term)

    core = ts.core
    shadow = [Var("sh:" + var.name, var.kind, var.lo, var.hi, var.values) for var in core]
    saved, ok = Var("l2s.saved", "bool"), Var("l2s.ok", "bool")
    requested = [Var(f"l2s.req{p}", "bool") for p in range(len(live.fairness))]
    granted = [Var(f"l2s.grant{p}", "bool") for p in range(len(live.fairness))]
    save = Var("in:l2s.save", "int", 0, 1)
    s_saved, s_ok, s_save = saved.const(), ok.const(), save.const()
    saving = z3.And(z3.Not(s_saved), s_save == 1)
    next_terms = dict(ts.next_terms)
    for var, copy in zip(core, shadow):
        next_terms[copy.name] = z3.If(saving, cur[var.name], copy.const())
    next_terms[saved.name] = z3.Or(s_saved, saving)
    persist_after = after(live.persist)
    next_terms[ok.name] = z3.If(saving, z3.And(live.persist, persist_after), z3.And(s_ok, persist_after))
    for p, (request, grant, _) in enumerate(live.fairness):
        r_after, g_after = after(request), after(grant)
        next_terms[requested[p].name] = z3.If(saving, r_after, z3.Or(requested[p].const(), r_after))
        next_terms[granted[p].name] = z3.If(saving, g_after, z3.Or(granted[p].const(), g_after))
    init = [ts.init_formula, z3.Not(s_saved), s_ok]
    init += [copy.const() == (False if copy.kind == "bool" else copy.lo) for copy in shadow]
    init += [z3.Not(v.const()) for v in requested + granted]
    closed = and_(s_saved, s_ok,
                  *[cur[var.name] == copy.const() for var, copy in zip(core, shadow)],
                  *[z3.Or(z3.Not(r.const()), g.const()) for r, g in zip(requested, granted)])
    # the structural candidates also hold of the saved copy
    core_names = {var.name for var in core}
    renaming = Substitution([(cur[var.name], copy.const()) for var, copy in zip(core, shadow)])
    shadowed = [z3.Or(z3.Not(s_saved), renaming(c)) for c in ts.candidates
                if all(str(x) in core_names for x in _constants(c))]
    # transitions that cannot lead to a closed loop are cut: after the save while ¬ok, a
    # save where persist fails, and (monotone persist) any state where it already failed
    useful = [z3.Or(z3.Not(s_saved), s_ok), z3.Or(z3.Not(saving), live.persist)]
    if live.monotone:
        useful.append(live.persist)
    constraint = z3.And(ts.input_constraint, *useful)
    return replace(ts, state=ts.state + tuple(shadow) + (saved, ok) + tuple(requested) + tuple(granted),
                   inputs=ts.inputs + (save,), init_formula=z3.And(*init), next_terms=next_terms,
                   input_constraint=constraint,
                   bad_formula=closed, target_formula=None, liveness=None,
                   notes=ts.notes + ("liveness-to-safety",), candidates=ts.candidates + tuple(shadowed))


def _constants(term: z3.ExprRef) -> set[z3.ExprRef]:
    found: set[z3.ExprRef] = set()
    seen: set[int] = set()
    stack = [term]
    while stack:
        t = stack.pop()
        if t.get_id() in seen:
            continue
        seen.add(t.get_id())
        if z3.is_const(t) and t.decl().kind() == z3.Z3_OP_UNINTERPRETED:
            found.add(t)
        stack.extend(t.children())
    return found


def loop_start(states: list[dict[str, bool | int]]) -> int | None:
    """Where the saved copy was taken on a path of the liveness-to-safety TS."""
    for k in range(1, len(states)):
        if states[k].get("l2s.saved") and not states[k - 1].get("l2s.saved"):
            return k - 1
    return None


__all__ = ["lasso", "liveness_to_safety", "loop_start", "Liveness"]
