"""Small z3 term builders that fold constants, and finite symbolic values.

The symbolic executor builds one term per state write; folding ``True``/``False`` at
construction keeps the terms of statically dead code (a node after an AlwaysSuccess in
a Fallback, a status that can never be SKIPPED) out of the transition relation.

:class:`Fin` is a value of a small finite domain (a node status, a child index, a
counter) kept as the condition under which it takes each of its possible values: "the
child returned RUNNING" is then the condition itself, with no comparison to simplify.
"""

from __future__ import annotations

from typing import Callable, Hashable, Iterable, Sequence, TypeVar

import z3  # type: ignore[import-untyped]
from z3.z3 import _to_expr_ref  # type: ignore[import-untyped]

TRUE: z3.BoolRef = z3.BoolVal(True)
FALSE: z3.BoolRef = z3.BoolVal(False)

K = TypeVar("K", bound=Hashable)


_CTX = z3.main_ctx()
_TRUE_ID = TRUE.get_id()
_FALSE_ID = FALSE.get_id()


def is_true(term: z3.ExprRef) -> bool:
    return bool(term.get_id() == _TRUE_ID)


def is_false(term: z3.ExprRef) -> bool:
    return bool(term.get_id() == _FALSE_ID)


def _array(terms: list[z3.BoolRef]) -> object:
    array = (z3.Ast * len(terms))()
    for i, term in enumerate(terms):
        array[i] = term.as_ast()
    return array


class Substitution:
    """Replaces each ``source`` constant by its ``target`` term, in term after term.

    ``z3.substitute`` checks the sorts of every pair in Python and builds its arrays
    again on every call: with the hundreds of state variables of a big tree that was
    most of the time a proof took (17 s of 22 for a 200-node checklist). Here the arrays
    are built once, and Z3 checks the sorts itself (a Z3Exception on a mismatch)."""

    __slots__ = ("_count", "_sources", "_targets", "_keep")

    def __init__(self, pairs: Sequence[tuple[z3.ExprRef, z3.ExprRef]]) -> None:
        self._count = len(pairs)
        self._sources = (z3.Ast * self._count)()
        self._targets = (z3.Ast * self._count)()
        for k, (source, target) in enumerate(pairs):
            self._sources[k] = source.as_ast()
            self._targets[k] = target.as_ast()
        self._keep = list(pairs)  # the terms must outlive the arrays that point at them

    def __call__(self, term: z3.ExprRef) -> z3.ExprRef:
        if not self._count:
            return term
        return _to_expr_ref(z3.Z3_substitute(_CTX.ref(), term.as_ast(), self._count, self._sources,
                                                self._targets), _CTX)


def _kept(terms: tuple[z3.BoolRef, ...], absorbing: int, neutral: int) -> list[z3.BoolRef] | None:
    """The terms without ``neutral`` ones and duplicates; None if one is ``absorbing``."""
    kept: list[z3.BoolRef] = []
    seen: set[int] = set()
    for term in terms:
        ident = term.get_id()
        if ident == absorbing:
            return None
        if ident == neutral or ident in seen:
            continue
        seen.add(ident)
        kept.append(term)
    return kept


def and_(*terms: z3.BoolRef) -> z3.BoolRef:
    kept = _kept(terms, _FALSE_ID, _TRUE_ID)
    if kept is None:
        return FALSE
    if not kept:
        return TRUE
    if len(kept) == 1:
        return kept[0]
    return z3.BoolRef(z3.Z3_mk_and(_CTX.ref(), len(kept), _array(kept)), _CTX)


def or_(*terms: z3.BoolRef) -> z3.BoolRef:
    kept = _kept(terms, _TRUE_ID, _FALSE_ID)
    if kept is None:
        return TRUE
    if not kept:
        return FALSE
    if len(kept) == 1:
        return kept[0]
    return z3.BoolRef(z3.Z3_mk_or(_CTX.ref(), len(kept), _array(kept)), _CTX)


def not_(term: z3.BoolRef) -> z3.BoolRef:
    ident = term.get_id()
    if ident == _TRUE_ID:
        return FALSE
    if ident == _FALSE_ID:
        return TRUE
    if z3.is_not(term):
        return term.arg(0)
    return z3.BoolRef(z3.Z3_mk_not(_CTX.ref(), term.as_ast()), _CTX)


def implies(a: z3.BoolRef, b: z3.BoolRef) -> z3.BoolRef:
    return or_(not_(a), b)


def ite(c: z3.BoolRef, a: z3.ExprRef, b: z3.ExprRef) -> z3.ExprRef:
    """``If(c, a, b)``, folded; on booleans it becomes and/or."""
    if is_true(c):
        return a
    if is_false(c):
        return b
    if a.get_id() == b.get_id():
        return a
    if isinstance(a, z3.BoolRef):
        if is_true(a):
            return or_(c, b)
        if is_false(a):
            return and_(not_(c), b)
        if is_true(b):
            return or_(not_(c), a)
        if is_false(b):
            return and_(c, a)
    ast = z3.Z3_mk_ite(_CTX.ref(), c.as_ast(), a.as_ast(), b.as_ast())
    if isinstance(a, z3.BoolRef):
        return z3.BoolRef(ast, _CTX)
    if isinstance(a, z3.ArithRef):
        return z3.ArithRef(ast, _CTX)
    return z3.ExprRef(ast, _CTX)


def ite_bool(c: z3.BoolRef, a: z3.BoolRef, b: z3.BoolRef) -> z3.BoolRef:
    result = ite(c, a, b)
    assert isinstance(result, z3.BoolRef)
    return result


def ite_int(c: z3.BoolRef, a: z3.ArithRef, b: z3.ArithRef) -> z3.ArithRef:
    result = ite(c, a, b)
    assert isinstance(result, z3.ArithRef)
    return result


def int_value(term: z3.ExprRef) -> int | None:
    """The value of an integer literal, else None."""
    if z3.is_int_value(term):
        return int(term.as_long())
    return None


def eq_int(term: z3.ArithRef, value: int) -> z3.BoolRef:
    known = int_value(term)
    if known is not None:
        return TRUE if known == value else FALSE
    return term == value


class Fin:
    """A value of a finite domain: ``cases`` pairs each possible value with the
    condition under which the value is taken. The conditions are disjoint and, on the
    paths where the value is used, one of them holds."""

    __slots__ = ("cases",)

    def __init__(self, cases: Iterable[tuple[Hashable, z3.BoolRef]]) -> None:
        merged: dict[Hashable, list[z3.BoolRef]] = {}
        for value, condition in cases:
            if is_false(condition):
                continue
            merged.setdefault(value, []).append(condition)
        self.cases: tuple[tuple[Hashable, z3.BoolRef], ...] = tuple(
            (value, conditions[0] if len(conditions) == 1 else or_(*conditions)) for value, conditions in merged.items())

    @staticmethod
    def const(value: Hashable) -> Fin:
        return Fin(((value, TRUE),))

    @staticmethod
    def of_term(term: z3.ArithRef, values: Sequence[int]) -> Fin:
        known = int_value(term)
        if known is not None:
            return Fin.const(known)
        if len(values) == 1:
            return Fin.const(values[0])
        return Fin([(v, term == v) for v in values])

    @staticmethod
    def of_bool(term: z3.BoolRef) -> Fin:
        return Fin(((True, term), (False, not_(term))))

    def is_(self, value: Hashable) -> z3.BoolRef:
        for v, condition in self.cases:
            if v == value and type(v) is type(value):
                return condition
        return FALSE

    def in_(self, values: Iterable[Hashable]) -> z3.BoolRef:
        wanted = list(values)
        return or_(*[condition for v, condition in self.cases if any(v == w and type(v) is type(w) for w in wanted)])

    def values(self) -> list[Hashable]:
        return [v for v, _ in self.cases]

    @property
    def constant(self) -> Hashable | None:
        """The value when there is only one, else None."""
        if len(self.cases) == 1:
            return self.cases[0][0]
        return None

    def map(self, f: Callable[[Hashable], Hashable]) -> Fin:
        return Fin([(f(v), c) for v, c in self.cases])

    def restrict(self, guard: z3.BoolRef) -> Fin:
        """The same value on the paths of ``guard`` (conditions conjoined with it)."""
        return Fin([(v, and_(guard, c)) for v, c in self.cases])

    @staticmethod
    def ite(c: z3.BoolRef, a: Fin, b: Fin) -> Fin:
        if is_true(c):
            return a
        if is_false(c):
            return b
        if a.constant is not None and b.constant is not None and a.constant == b.constant \
                and type(a.constant) is type(b.constant):
            return a
        nc = not_(c)
        values: list[Hashable] = []
        for v in a.values() + b.values():
            if not any(v == w and type(v) is type(w) for w in values):
                values.append(v)
        return Fin([(v, or_(and_(c, a.is_(v)), and_(nc, b.is_(v)))) for v in values])

    @staticmethod
    def combine(f: Callable[[Hashable, Hashable], Hashable], a: Fin, b: Fin) -> Fin:
        return Fin([(f(x, y), and_(cx, cy)) for x, cx in a.cases for y, cy in b.cases])

    def term(self) -> z3.ArithRef:
        """An integer term (for integer-valued Fins)."""
        cases = self.cases
        if not cases:
            return z3.IntVal(0)
        result: z3.ArithRef = z3.IntVal(int(cases[-1][0]))  # type: ignore[call-overload]
        for value, condition in reversed(cases[:-1]):
            result = ite_int(condition, z3.IntVal(int(value)), result)
        return result

    def bool_term(self) -> z3.BoolRef:
        return self.is_(True)

    def __repr__(self) -> str:
        return "Fin(" + ", ".join(f"{v}: {c}" for v, c in self.cases) + ")"
