"""Substitution, done with arrays built once and in one pass over many terms, gives the
terms ``z3.substitute`` gives, and refuses what it refuses."""

from __future__ import annotations

import pytest
import z3  # type: ignore[import-untyped]

from carve.translate.terms import Substitution
from carve.translate.ts import rewrite_all

x, y, b = z3.Int("x"), z3.Int("y"), z3.Bool("b")


def _same(a: z3.ExprRef, c: z3.ExprRef) -> bool:
    solver = z3.Solver()
    solver.add(a != c)
    return bool(solver.check() == z3.unsat)


def test_a_substitution_replaces_every_source_by_its_target_as_z3_substitute_does() -> None:
    pairs = [(x, y + 1), (b, x > 2)]
    term = z3.If(b, x * 2, y)
    assert _same(Substitution(pairs)(term), z3.substitute(term, *pairs))
    assert Substitution(pairs)(term).eq(z3.substitute(term, *pairs))


def test_a_substitution_of_nothing_leaves_the_term_and_one_of_another_sort_is_refused() -> None:
    term = x + y
    assert Substitution([])(term).eq(term)
    with pytest.raises(z3.Z3Exception):
        Substitution([(x, b)])(term)


def test_many_terms_rewritten_in_one_pass_are_the_terms_rewritten_one_by_one() -> None:
    pairs = [(x, z3.IntVal(3)), (b, z3.BoolVal(True))]
    terms = [z3.If(b, x + y, y), z3.And(b, x > y), x * x, z3.Not(b), y]
    together = rewrite_all(terms, pairs)
    assert len(together) == len(terms)
    for alone, packed in zip(terms, together):
        assert _same(z3.simplify(z3.substitute(alone, *pairs)), packed)
    assert rewrite_all([], pairs) == []
