"""How far the ``tick`` observable must stay exact: a sound cap for a property's formulas.

``tick`` (root ticks so far) grows without end, so every engine saturates it: with cap
``C`` a state keeps ``tick`` exactly up to ``C`` and ``C + 1`` stands for every tick from
``C + 1`` on (:class:`~carve.check.system.System`, the explicit engine, the Z3
translation and replay all do). That is exact only when every formula of the property
has, for every value of every other variable, the same truth at every tick ``>= C + 1``
as at ``C + 1``. :func:`tick_cap_for` finds such a ``C`` for the whole formula, or raises
:class:`UnboundedTick` (every engine then says UNKNOWN, with the reason).

The analysis gives every sub-expression ``e`` a *form*: from some tick ``start`` on,
``e(t, v) = a(v) * t + b(v)`` for every valuation ``v`` of the other variables, with
``a(v)`` in the interval ``slope`` and ``b(v)`` in ``offset`` (interval arithmetic over
the variables' domains: an int variable ``min..max``, a bool ``0..1``; text, an enum
value and an entry without a domain are unbounded). A form whose slope is ``[0, 0]`` is
*steady*: its value no longer changes from ``start`` on. Forms are built from ``tick``,
literals, variables, ``+``, ``-``, unary ``-``, ``*`` when one side is steady, ``/`` by a
steady divisor that cannot be 0 (``/`` divides in doubles), ``min``/``max`` of forms whose
slopes are told apart (or equal), ``abs`` of a form whose sign settles, and ``c ? x : y``
with a steady ``c``. A comparison ``x op y`` settles once ``d = x - y`` has left the
neighbourhood of 0 for good: when the slope of ``d`` is positive (or negative) that is the
least ``t`` past which ``d > margin`` (``d < -margin``) on every valuation; when it is
``[0, 0]``, ``d.start``. A comparison, ``!``, ``&&``, ``||`` then yield a steady truth
value. Everything else over ``tick`` is refused: bitwise operators and ``~``, ``..``,
``tick`` times ``tick``, a division by something over ``tick``, a product whose slope can
have either sign (``tick * level`` with ``level`` in ``-2..2``), other functions, a number
over ``tick`` used as a truth value. (carve's expression language has no ``%``.)

Rounding: BT.CPP computes in doubles and compares ``==``/``!=`` within float epsilon, so
the margin is ``ABSOLUTE_MARGIN`` (well above the epsilon) plus ``RELATIVE_MARGIN`` times a
bound on every value computed on the way (``size``), far above what rounding can reach. A
steady form whose computation still reads ``tick`` (``tick * 0.1 - tick / 10``) is only
steady up to rounding; it is accepted only when it computes on integers, exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable, Mapping, NamedTuple, NoReturn

from carve.model.expr import to_source
from carve.model.expr.ast import (Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical, Name,
                                  StringLiteral, Ternary, Unary, children)
from carve.model.expr.errors import Fault
from carve.model.expr.values import string_to_double
from carve.model.observables import OBSERVABLE_NAMES, ROOT, STATUS_VALUES, TICK
from carve.model.properties import Property
from carve.model.world import Domain, Kind, Variable

if TYPE_CHECKING:
    from carve.model.contracts import BoundModel
    from carve.model.ir import Tree

__all__ = ["UnboundedTick", "tick_cap_for", "model_tick_cap", "refusal", "settles_from", "MAX_CAP"]

#: The largest cap carve accepts; a formula that settles later is refused.
MAX_CAP = 10 ** 9
#: How far past 0 the difference of a comparison's sides must be (well above FLT_EPSILON).
ABSOLUTE_MARGIN = 1e-6
#: ... plus this share of the largest value computed on the way (far above double rounding).
RELATIVE_MARGIN = 1e-9
#: Doubles hold every integer up to here exactly.
_EXACT_LIMIT = 2.0 ** 53

_WHY = "the truth of a formula over tick must stop changing after some tick"


class UnboundedTick(Exception):
    """A formula whose truth carve cannot show to stop changing with ``tick``.

    ``formula`` is the text of the smallest comparison (else the formula) concerned, ``why``
    what the analysis could not bound. Every engine reports the property UNKNOWN with
    ``str(error)`` as the reason.
    """

    def __init__(self, formula: str, why: str) -> None:
        super().__init__(f"cannot bound '{formula}': {_WHY}; {why}")
        self.formula = formula
        self.why = why


class _Refused(Exception):
    def __init__(self, why: str) -> None:
        super().__init__(why)
        self.why = why
        self.atom: Expr | None = None


def _refuse(why: str) -> NoReturn:
    raise _Refused(why)


# --- intervals ------------------------------------------------------------------------------

class _Iv(NamedTuple):
    lo: float
    hi: float


_INF = math.inf
ZERO = _Iv(0.0, 0.0)
ONE = _Iv(1.0, 1.0)
ANY = _Iv(-_INF, _INF)  # unknown: also text, inf and nan
BOOL = _Iv(0.0, 1.0)
_STATUSES = _Iv(float(min(STATUS_VALUES.values())), float(max(STATUS_VALUES.values())))


def _point(x: float) -> _Iv:
    return _Iv(x, x) if math.isfinite(x) else ANY


def _finite(a: _Iv) -> bool:
    return math.isfinite(a.lo) and math.isfinite(a.hi)


def _add(a: _Iv, b: _Iv) -> _Iv:
    return _Iv(a.lo + b.lo, a.hi + b.hi)  # a low end is never +inf, a high end never -inf: no nan


def _neg(a: _Iv) -> _Iv:
    return _Iv(-a.hi, -a.lo)


def _mul(a: _Iv, b: _Iv) -> _Iv:
    if not (_finite(a) and _finite(b)):
        return ANY  # an unbounded factor may be inf (x / 0), and 0 * inf is nan
    products = (a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi)
    return _Iv(min(products), max(products))


def _reciprocal(a: _Iv) -> _Iv:
    if _finite(a) and (a.lo > 0 or a.hi < 0):
        return _Iv(1.0 / a.hi, 1.0 / a.lo)
    return ANY


def _hull(a: _Iv, b: _Iv) -> _Iv:
    return _Iv(min(a.lo, b.lo), max(a.hi, b.hi))


def _magnitude(a: _Iv) -> float:
    return max(abs(a.lo), abs(a.hi))


def _abs(a: _Iv) -> _Iv:
    if a.lo >= 0:
        return a
    if a.hi <= 0:
        return _neg(a)
    return _Iv(0.0, max(-a.lo, a.hi))


def _number(x: float) -> str:
    return str(int(x)) if x.is_integer() else repr(x)


# --- forms ----------------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class _Form:
    """From tick ``start`` on, ``e(t, v) = a(v) * t + b(v)`` with ``a(v)`` in ``slope`` and
    ``b(v)`` in ``offset``; every value computed on the way is at most ``per_tick * t +
    fixed`` in magnitude; ``exact``: they are integers, computed without rounding."""

    start: int
    slope: _Iv
    offset: _Iv
    per_tick: float
    fixed: float
    exact: bool

    @property
    def steady(self) -> bool:
        return self.slope == ZERO

    @property
    def reads_tick(self) -> bool:
        """Computed from ``tick`` (even when steady: ``tick - tick``)."""
        return self.per_tick > 0


def _fixed(start: int, offset: _Iv, exact: bool) -> _Form:
    """A value that does not change from ``start`` on."""
    return _Form(start, ZERO, offset, 0.0, _magnitude(offset), exact and _finite(offset))


def _form(start: int, slope: _Iv, offset: _Iv, parts: Iterable[_Form], exact: bool) -> _Form:
    parts = tuple(parts)
    per_tick = max([_magnitude(slope)] + [p.per_tick for p in parts])
    fixed = max([_magnitude(offset)] + [p.fixed for p in parts])
    exact = exact and all(p.exact for p in parts) and _finite(slope) and _finite(offset)
    return _Form(max([start] + [p.start for p in parts]), slope, offset, per_tick, fixed, exact)


def _sum(a: _Form, b: _Form) -> _Form:
    return _form(0, _add(a.slope, b.slope), _add(a.offset, b.offset), (a, b), True)


def _negated(a: _Form) -> _Form:
    return _form(0, _neg(a.slope), _neg(a.offset), (a,), True)


def _difference(a: _Form, b: _Form) -> _Form:
    return _sum(a, _negated(b))


def _scaled(a: _Form, factor: _Form, exact: bool) -> _Form:
    """``a`` times the steady ``factor`` (as an interval of values)."""
    k = factor.offset
    return _form(0, _mul(a.slope, k), _mul(a.offset, k), (a, factor), exact)


# --- the analysis ---------------------------------------------------------------------------

class _Analysis:
    def __init__(self, variables: Mapping[str, Domain], enums: Mapping[str, int]) -> None:
        self.variables = variables
        self.enums = enums

    # what a truth value or a comparison needs

    def settled(self, d: _Form, what: str) -> int:
        """The least tick from which the sign of ``d`` no longer changes and ``d`` stays
        clear of 0 (or, steady, does not change at all), on every valuation."""
        if d.steady:
            self.exactly_steady(d, what)
            return d.start
        settles = d.start
        if d.slope.lo <= 0 <= d.slope.hi:
            # some valuations may have rate 0, or rates of either sign: on integers computed
            # exactly a rate is an integer, so 0 (d is constant) or at least 1 in size
            if not self.exact(d):
                _refuse(f"{what} changes with tick at a rate between {_number(d.slope.lo)} and "
                        f"{_number(d.slope.hi)} per tick (over the variables' domains), which may be 0 or of "
                        "either sign")
        if d.slope.hi > 0:  # d >= rate * t + offset.lo on the valuations where it grows
            settles = max(settles, self.clear(d, d.slope.lo if d.slope.lo > 0 else 1.0, d.offset.lo, what))
        if d.slope.lo < 0:  # -d >= rate * t - offset.hi where it shrinks
            settles = max(settles, self.clear(d, -d.slope.hi if d.slope.hi < 0 else 1.0, -d.offset.hi, what))
        return settles

    @staticmethod
    def clear(d: _Form, rate: float, low: float, what: str) -> int:
        """The least tick past which ``rate * t + low`` exceeds the margin at ``t``."""
        # margin(t) = ABSOLUTE + RELATIVE * (per_tick * t + fixed)
        gain = rate - RELATIVE_MARGIN * d.per_tick
        if not (math.isfinite(low) and math.isfinite(d.fixed)) or gain <= 0:
            _refuse(f"{what} is not bounded over the variables' domains (text, an enum value, an entry without "
                    "a domain, or a division by a value that may be 0)")
        past = (ABSOLUTE_MARGIN + RELATIVE_MARGIN * d.fixed - low) / gain
        if past >= MAX_CAP:
            _refuse(f"it can change until tick {math.ceil(past)}, past the {MAX_CAP} ticks carve counts")
        return max(math.floor(past) + 1, 0)

    @staticmethod
    def exact(d: _Form) -> bool:
        """Every value computed on the way is an integer that doubles hold exactly, up to MAX_CAP."""
        return d.exact and d.per_tick * (MAX_CAP + 1) + d.fixed < _EXACT_LIMIT

    @staticmethod
    def exactly_steady(d: _Form, what: str) -> None:
        """A steady form computed from tick is steady in the reals; in doubles only when exact."""
        if d.reads_tick and not _Analysis.exact(d):
            _refuse(f"tick cancels out of {what} only up to rounding (it computes in doubles)")

    def truth(self, node: Expr) -> _Form:
        """``node`` read as a truth value (an operand of ``&& || ?:``, a whole formula)."""
        form = self.form(node)
        if not form.steady:
            _refuse(f"'{to_source(node)}' is a number that changes with tick, used as a truth value")
        self.exactly_steady(form, f"'{to_source(node)}'")
        return _fixed(form.start, BOOL, True)

    # forms

    def form(self, node: Expr) -> _Form:
        match node:
            case BoolLiteral(value=v):
                return _fixed(0, ONE if v else ZERO, True)
            case IntLiteral(value=v):
                return _fixed(0, _point(float(v)) if abs(v) < 2 ** 1000 else ANY, True)
            case FloatLiteral(value=v):
                return _fixed(0, _point(v), v.is_integer())
            case StringLiteral(value=v):
                try:  # compared with a number, text is converted (StringToDouble)
                    return _fixed(0, _point(string_to_double(v, self.enums.get)), False)
                except Fault:
                    return _fixed(0, ANY, False)
            case Name(key=key):
                return self.name(key)
            case Unary():
                return self.unary(node)
            case Binary():
                return self.binary(node)
            case Logical(left=left, right=right):
                a, b = self.truth(left), self.truth(right)
                return _fixed(max(a.start, b.start), BOOL, True)
            case Compare():
                return self.compare(node)
            case Ternary(condition=condition, then=then, otherwise=otherwise):
                c, x, y = self.truth(condition), self.form(then), self.form(otherwise)
                return _form(c.start, _hull(x.slope, y.slope), _hull(x.offset, y.offset), (x, y), True)
            case Call():
                return self.call(node)
        if _mentions_tick(node):
            _refuse(f"'{to_source(node)}' over tick is not analysed")
        return _fixed(0, ANY, False)

    def name(self, key: str) -> _Form:
        if key == TICK:
            return _Form(0, ONE, ZERO, 1.0, 0.0, True)
        # a name may be read as an enum constant (the System) or a variable (Z3): cover both
        ranges: list[_Iv] = []
        if key in self.enums:
            ranges.append(_point(float(self.enums[key])))
        domain = self.variables.get(key)
        if domain is not None:
            ranges.append(BOOL if domain.kind is Kind.BOOL else
                          _Iv(float(domain.min), float(domain.max)) if domain.kind is Kind.INT else ANY)
        if key == ROOT:
            ranges.append(_STATUSES)
        if not ranges:
            return _fixed(0, ANY, False)
        hull = ranges[0]
        for more in ranges[1:]:
            hull = _hull(hull, more)
        return _fixed(0, hull, True)

    def unary(self, node: Unary) -> _Form:
        a = self.form(node.operand)
        if node.op == "-":
            return _negated(a)
        if node.op == "!":  # !x is x == 0
            return _fixed(self.settled(a, f"'{to_source(node.operand)}'"), BOOL, True)
        if not a.reads_tick:
            return _fixed(a.start, ANY, False)
        _refuse(f"'{node.op}' over tick is not analysed")

    def binary(self, node: Binary) -> _Form:
        a, b = self.form(node.left), self.form(node.right)
        op = node.op
        if op == "+":
            return _sum(a, b)
        if op == "-":
            return _difference(a, b)
        if op == "*":
            if a.steady and b.steady:
                return _form(0, ZERO, _mul(a.offset, b.offset), (a, b), True)
            if b.steady:
                return _scaled(a, b, True)
            if a.steady:
                return _scaled(b, a, True)
            _refuse(f"'{to_source(node)}' multiplies two numbers that change with tick")
        if op == "/":
            if not b.steady:
                _refuse(f"'{to_source(node)}' divides by a number that changes with tick")
            inverse = _fixed(b.start, _reciprocal(b.offset), False)
            if not a.steady and inverse.offset == ANY:
                _refuse(f"the divisor '{to_source(node.right)}' may be 0 (or is not bounded)")
            return _scaled(a, inverse, False)
        if not (a.reads_tick or b.reads_tick):
            return _fixed(max(a.start, b.start), ANY, False)
        if op == "..":
            _refuse(f"'..' makes text of a number that changes with tick")
        _refuse(f"'{op}' is not monotone in tick")

    def compare(self, node: Compare) -> _Form:
        try:
            forms = [self.form(operand) for operand in node.operands]
            start = max(self.settled(_difference(a, b), "the difference of its sides")
                        for a, b in zip(forms, forms[1:]))
        except _Refused as refused:
            refused.atom = refused.atom or node
            raise
        return _fixed(start, BOOL, True)

    def call(self, node: Call) -> _Form:
        if node.symbolic:  # a node observable: its argument is a node's name
            values = _STATUSES if node.func == "status" else BOOL if node.func in OBSERVABLE_NAMES else ANY
            return _fixed(0, values, values != ANY)
        forms = [self.form(arg) for arg in node.args]
        if node.func in ("min", "max") and forms:
            result = forms[0]
            for more in forms[1:]:
                result = self.extreme(node, result, more)
            return result
        if node.func == "abs" and len(forms) == 1:
            a = forms[0]
            if a.steady:
                return _form(0, ZERO, _abs(a.offset), (a,), True)
            settles = self.settled(a, f"'{to_source(node.args[0])}'")  # its sign no longer changes
            if a.slope.lo > 0:
                return _form(settles, a.slope, a.offset, (a,), True)
            if a.slope.hi < 0:
                return _form(settles, _neg(a.slope), _neg(a.offset), (a,), True)
            # integers whose rate may be 0 or of either sign: |a t + b| is one of a t + b, -(a t + b), |b|
            return _form(settles, _abs(a.slope), _hull(a.offset, _neg(a.offset)), (a,), True)
        if not any(form.reads_tick for form in forms):
            return _fixed(max([0] + [f.start for f in forms]), ANY, False)
        _refuse(f"the function '{node.func}' over tick is not analysed")

    def extreme(self, node: Call, a: _Form, b: _Form) -> _Form:
        """``min(a, b)`` or ``max(a, b)`` (``max(a, b) == -min(-a, -b)``)."""
        if node.func == "max":
            return _negated(self.smaller(node, _negated(a), _negated(b)))
        return self.smaller(node, a, b)

    def smaller(self, node: Call, a: _Form, b: _Form) -> _Form:
        if a.steady and b.steady:
            lower = _Iv(min(a.offset.lo, b.offset.lo), min(a.offset.hi, b.offset.hi))
            return _form(0, ZERO, lower, (a, b), True)
        if b.slope.hi < a.slope.lo:
            a, b = b, a
        if a.slope.hi < b.slope.lo:  # a grows slower: from some tick on it is the one picked
            settles = self.settled(_difference(b, a), f"the difference of the arguments of '{to_source(node)}'")
            return _form(max(settles, b.start), a.slope, a.offset, (a,), True)
        if a.slope == b.slope and a.slope.lo == a.slope.hi:  # the same rate: k t + min(p, q)
            lower = _Iv(min(a.offset.lo, b.offset.lo), min(a.offset.hi, b.offset.hi))
            return _form(0, a.slope, lower, (a, b), True)
        _refuse(f"'{to_source(node)}' picks among numbers whose rates of change with tick are not told apart")


def _mentions_tick(expr: Expr) -> bool:
    if isinstance(expr, Name):
        return expr.key == TICK
    return any(_mentions_tick(child) for child in children(expr))


def settles_from(expr: Expr, variables: Mapping[str, Domain] | None = None,
                 enums: Mapping[str, int] | None = None) -> int:
    """The least tick ``T`` such that ``expr``, read as a truth value, has the same truth at
    every tick ``>= T`` as at ``T``, for every value of every other variable (0 when it does
    not read ``tick``). Names without a domain in ``variables`` are unbounded; ``enums``
    are the enum constants (default: the status names). Raises :class:`UnboundedTick`."""
    if not _mentions_tick(expr):
        return 0
    analysis = _Analysis(variables or {}, STATUS_VALUES if enums is None else enums)
    try:
        return analysis.truth(expr).start
    except _Refused as refused:
        raise UnboundedTick(to_source(refused.atom or expr), refused.why) from None


def _formulas(prop: Property) -> list[Expr]:
    parts = [prop.formula, prop.trigger, prop.response] + [f.formula for f in prop.fairness]
    return [part for part in parts if part is not None]


def tick_cap_for(properties: Iterable[Property], variables: Iterable[Variable] = (),
                 enums: Mapping[str, int] | None = None) -> int:
    """A cap ``C`` such that at every tick ``>= C + 1`` every formula of ``properties``
    (formula, trigger, response, fairness formulas) has the truth it has at ``C + 1``, for
    every value of ``variables`` (names not among them are unbounded) and of the other
    observables. Raises :class:`UnboundedTick` when a formula cannot be bounded."""
    domains = {variable.name: variable.domain for variable in variables}
    settles = 0
    for prop in properties:
        for expr in _formulas(prop):
            settles = max(settles, settles_from(expr, domains, enums))
    return max(settles - 1, 0)


def model_tick_cap(tree: Tree, bound: BoundModel, properties: Iterable[Property]) -> int:
    """:func:`tick_cap_for` over the bound world's variables and the tree's enums (as
    :class:`~carve.check.system.System` reads them)."""
    return tick_cap_for(properties, bound.world.variables, dict(tree.enums) | STATUS_VALUES)


def refusal(tree: Tree, bound: BoundModel, prop: Property) -> str | None:
    """Why ``prop`` cannot be checked with a saturated ``tick`` (None: it can)."""
    try:
        model_tick_cap(tree, bound, [prop])
    except UnboundedTick as error:
        return str(error)
    return None
