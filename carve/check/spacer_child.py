"""Spacer in a process of its own: ``python -m carve.check.spacer_child`` reads one query
as JSON on stdin and writes its answer as JSON on stdout.

Spacer's search depends on the history of the process it runs in: the same clauses,
proved in 1.3 s from their text in a new process every time, timed out after 20 s in one
run in three in a forked child of a process that had checked other properties first.
A new interpreter that reads the clauses as text gives the same answer to the same
query. Only z3 and :mod:`carve.check.solver` are imported here: the process starts in
about 0.1 s.

Request: ``{"clauses": SMT-LIB text over the relations Inv and Err, "variables":
[[name, "bool"|"int"], ...] (Inv's arguments), "until": the deadline on
time.monotonic() (the system's monotonic clock) | null}``. Answer:
``{"answer": "SAT"|"UNSAT"|"UNKNOWN", "reason": str, "states": [{name: value}, ...]
(SAT: the derivation's Inv facts from the initial state on), "invariant": SMT-LIB text
over the variables (UNSAT), "lemmas": int}``.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

import z3  # type: ignore[import-untyped]

from carve.check.solver import Answer, Deadline, new_fixedpoint, query

Variables = list[tuple[str, str]]


def _sort(kind: str, context: z3.Context) -> z3.SortRef:
    return z3.BoolSort(context) if kind == "bool" else z3.IntSort(context)


def solve(clauses: str, variables: Variables, until: float | None) -> dict[str, Any]:
    """Spacer's answer to ``Err`` under ``clauses`` by ``until`` (``time.monotonic()``), in plain values."""
    deadline = Deadline(max(until - time.monotonic(), 0.0)) if until is not None else None
    context = z3.Context()
    fp = new_fixedpoint(deadline, context)
    fp.parse_string(clauses)
    inv = z3.Function("Inv", *[_sort(kind, context) for _, kind in variables], z3.BoolSort(context))
    result = query(fp, z3.Bool("Err", context), deadline)
    if result.answer is Answer.UNKNOWN:
        return {"answer": "UNKNOWN", "reason": f"Spacer: {result.reason}"}
    if result.answer is Answer.SAT:
        try:
            states = derivation(fp.get_answer(), variables)
        except (z3.Z3Exception, ValueError) as exc:
            return {"answer": "UNKNOWN", "reason": f"Spacer found a counterexample that could not be read: {exc}"}
        if not states:
            return {"answer": "UNKNOWN", "reason": "Spacer's counterexample has no states"}
        return {"answer": "SAT", "states": states}
    body = fp.get_cover_delta(-1, inv)
    now = [z3.Const(name, _sort(kind, context)) for name, kind in variables]
    return {"answer": "UNSAT", "invariant": z3.substitute_vars(body, *now).sexpr(),
            "lemmas": len(body.children()) if z3.is_and(body) else 1}


def derivation(answer: z3.ExprRef, variables: Variables) -> list[dict[str, bool | int]]:
    """The ground ``Inv`` facts of Spacer's derivation, from the initial state on."""
    facts: list[z3.ExprRef] = []
    stack = [answer]
    visited: set[int] = set()
    while stack:  # the derivation is a chain of hyper-resolutions; walk down to the initial fact
        term = stack.pop()
        if term.get_id() in visited:
            continue
        visited.add(term.get_id())
        if z3.is_app(term) and term.decl().name() == "hyper-res":
            conclusion = term.arg(term.num_args() - 1)
            if z3.is_app(conclusion) and conclusion.decl().name() == "Inv":
                facts.append(conclusion)
            stack.extend(term.arg(i) for i in range(term.num_args() - 1))
        elif z3.is_app(term):
            stack.extend(term.children())
    chain: list[dict[str, bool | int]] = []
    for fact in reversed(facts):
        values: dict[str, bool | int] = {}
        for (name, kind), arg in zip(variables, fact.children()):
            if kind == "bool":
                if not (z3.is_true(arg) or z3.is_false(arg)):
                    raise ValueError(f"a non-ground fact {fact}")
                values[name] = bool(z3.is_true(arg))
            else:
                if not z3.is_int_value(arg):
                    raise ValueError(f"a non-ground fact {fact}")
                values[name] = int(arg.as_long())
        chain.append(values)
    return chain


def main() -> None:
    request = json.load(sys.stdin)
    variables = [(str(name), str(kind)) for name, kind in request["variables"]]
    json.dump(solve(request["clauses"], variables, request["until"]), sys.stdout)


if __name__ == "__main__":
    main()
