"""The transition system: finite-domain state variables, one transition per root tick.

All formulas are built once over *canonical* constants (``x`` for the current value of
state variable ``x``, ``x'`` for its next value, ``x!in`` for an input) and instantiated
by substitution, so a BMC unrolling or a Horn rule pays for the symbolic execution of
the tree only once.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import z3  # type: ignore[import-untyped]

from carve.translate.terms import TRUE, Substitution, and_


@dataclass(frozen=True, slots=True)
class Var:
    """A state or input variable: a boolean, or an integer in ``[lo, hi]``."""

    name: str
    kind: str  # "bool" | "int"
    lo: int = 0
    hi: int = 1
    values: tuple[int, ...] | None = None  # the exact values, when not all of lo..hi

    def const(self, suffix: str = "") -> z3.ExprRef:
        name = self.name + suffix
        return z3.Bool(name) if self.kind == "bool" else z3.Int(name)

    def domain(self, term: z3.ExprRef) -> z3.BoolRef:
        if self.kind == "bool":
            return z3.BoolVal(True)
        if self.lo == self.hi:
            return term == self.lo
        if self.values is not None:
            return z3.Or([term == v for v in self.values])
        return z3.And(term >= self.lo, term <= self.hi)

    @property
    def size(self) -> int:
        if self.values is not None:
            return len(self.values)
        return 2 if self.kind == "bool" else self.hi - self.lo + 1


Vars = Mapping[str, z3.ExprRef]
ObservationDecoder = Callable[[Callable[[z3.ExprRef], z3.ExprRef]], dict[str, object]]


@dataclass(frozen=True, slots=True)
class Event:
    """A leaf event of one pass: the leaf ``uid`` was ticked (``code`` the status) or
    halted while RUNNING (``code`` -1), where ``guard`` holds (over state and inputs)."""

    pass_index: int
    uid: int
    guard: z3.BoolRef
    code: z3.ArithRef


@dataclass(frozen=True, slots=True)
class Liveness:
    """A persistence obligation: a counterexample is a fair path on which ``persist``
    holds from some point on forever. ``fairness`` are Streett pairs (request, grant):
    a fair loop that contains a request state also contains a grant state."""

    persist: z3.BoolRef
    fairness: tuple[tuple[z3.BoolRef, z3.BoolRef, str], ...]
    #: ``persist`` never holds again once false (e.g. "the goal has not been seen yet")
    monotone: bool = False


@dataclass(frozen=True, eq=False)
class TransitionSystem:
    """A finite-state transition system for one tree, its contracts and one property.

    ``observables`` maps flat names (as :meth:`carve.check.system.System.observe`
    names them: world and blackboard names, ``status[<uid>]``, ``root``, ``tick``, ...)
    to terms over the current state. ``fault`` holds in the sink states where BT.CPP
    would raise (``error``) or where tickOnce needs more wake-up passes than unrolled
    (``overflow``); the engines never report a verdict through a fault state.
    """

    state: tuple[Var, ...]
    inputs: tuple[Var, ...]
    init_formula: z3.BoolRef
    next_terms: Mapping[str, z3.ExprRef]  # state var -> term over current state and inputs
    input_constraint: z3.BoolRef  # over current state and inputs
    observables: Mapping[str, z3.ExprRef]
    observable_kinds: Mapping[str, object]  # name -> Domain | "status" | "bool" | "int"
    bad_formula: z3.BoolRef | None = None
    target_formula: z3.BoolRef | None = None
    liveness: Liveness | None = None
    error_formula: z3.BoolRef = field(default_factory=lambda: z3.BoolVal(False))
    overflow_formula: z3.BoolRef = field(default_factory=lambda: z3.BoolVal(False))
    #: over the current state and inputs: the tick never returns (its passes repeat
    #: forever; BT.CPP hangs). Such inputs are cut from ``input_constraint``: no state
    #: follows, and every way out of the repeat is taken through a shorter one.
    divergence_formula: z3.BoolRef = field(default_factory=lambda: z3.BoolVal(False))
    error_messages: tuple[tuple[z3.BoolRef, str], ...] = ()  # over current state and inputs
    events: tuple[Event, ...] = ()
    #: Candidate invariants from the tree's structure (over the current state), unproved.
    candidates: tuple[z3.BoolRef, ...] = ()
    passes: int = 1
    mode: str = "once"
    notes: tuple[str, ...] = ()
    stats: Mapping[str, int] = field(default_factory=dict)

    # --- canonical constants ------------------------------------------------------

    def current(self) -> dict[str, z3.ExprRef]:
        return {v.name: v.const() for v in self.state}

    def primed(self) -> dict[str, z3.ExprRef]:
        return {v.name: v.const("'") for v in self.state}

    def input_consts(self) -> dict[str, z3.ExprRef]:
        return {v.name: v.const() for v in self.inputs}

    def copy(self, suffix: str) -> dict[str, z3.ExprRef]:
        """Fresh constants for the state variables (``name@suffix``)."""
        return {v.name: v.const("@" + suffix) for v in self.state}

    def input_copy(self, suffix: str) -> dict[str, z3.ExprRef]:
        return {v.name: v.const("@" + suffix) for v in self.inputs}

    # --- instantiation --------------------------------------------------------------

    def _pairs(self, v: Vars, i: Vars | None = None) -> list[tuple[z3.ExprRef, z3.ExprRef]]:
        pairs = [(var.const(), v[var.name]) for var in self.state]
        if i is not None:
            pairs += [(var.const(), i[var.name]) for var in self.inputs]
        return pairs

    def at(self, term: z3.ExprRef, v: Vars, i: Vars | None = None) -> z3.ExprRef:
        """A term over the canonical current state (and inputs) instantiated at ``v`` (``i``)."""
        return Substitution(self._pairs(v, i))(term)

    def evaluate_all(self, terms: Sequence[z3.ExprRef], model: z3.ModelRef, v: Vars,
                     i: Vars | None = None) -> list[z3.ExprRef]:
        """The values in ``model`` of many terms over the canonical state (and inputs) at
        ``v`` (``i``): the model's values put in once and the terms simplified together,
        where evaluating each term alone would walk their shared parts again every time."""
        if not terms:
            return []
        pairs = [(var.const(), model.eval(v[var.name], model_completion=True)) for var in self.state]
        if i is not None:
            pairs += [(var.const(), model.eval(i[var.name], model_completion=True)) for var in self.inputs]
        pack = z3.Function("carve!pack", *[term.sort() for term in terms], z3.BoolSort())
        packed = z3.simplify(Substitution(pairs)(pack(*terms)))
        values = []
        for k in range(len(terms)):
            value = packed.arg(k)
            if not (z3.is_true(value) or z3.is_false(value) or z3.is_int_value(value)):
                value = model.eval(value, model_completion=True)  # not ground after all: ask the model
            values.append(value)
        return values

    def init(self, v: Vars) -> z3.BoolRef:
        return self.at(self.init_formula, v)

    def domain(self, v: Vars) -> z3.BoolRef:
        return and_(*[var.domain(v[var.name]) for var in self.state])

    def input_domain(self, i: Vars) -> z3.BoolRef:
        return and_(*[var.domain(i[var.name]) for var in self.inputs])

    @functools.cached_property
    def trans_formula(self) -> z3.BoolRef:
        """The transition over the canonical current, input and primed constants."""
        parts = [self.input_constraint]
        parts += [var.domain(var.const()) for var in self.inputs]
        parts += [var.const("'") == self.next_terms[var.name] for var in self.state]
        return and_(*parts)

    def trans(self, v: Vars, i: Vars, v2: Vars) -> z3.BoolRef:
        """The transition from ``v`` to ``v2`` with the inputs ``i`` (one substitution)."""
        pairs = self._pairs(v, i) + [(var.const("'"), v2[var.name]) for var in self.state]
        return Substitution(pairs)(self.trans_formula)

    def bad(self, v: Vars) -> z3.BoolRef:
        assert self.bad_formula is not None
        return self.at(self.bad_formula, v)

    def target(self, v: Vars) -> z3.BoolRef:
        assert self.target_formula is not None
        return self.at(self.target_formula, v)

    def fault(self, v: Vars) -> z3.BoolRef:
        return self.at(z3.Or(self.error_formula, self.overflow_formula), v)

    def error(self, v: Vars) -> z3.BoolRef:
        return self.at(self.error_formula, v)

    def overflow(self, v: Vars) -> z3.BoolRef:
        return self.at(self.overflow_formula, v)

    # --- decoding -------------------------------------------------------------------

    def decode(self, model: z3.ModelRef, v: Vars) -> dict[str, object]:
        """The observations of the state ``v`` in ``model``, named as System.observe names them."""
        from carve.translate.decode import decode_observations
        return decode_observations(self, model, v)

    def decode_state(self, model: z3.ModelRef, v: Vars) -> dict[str, bool | int]:
        """Every state variable's value in ``model``."""
        out: dict[str, bool | int] = {}
        for var in self.state:
            value = model.eval(v[var.name], model_completion=True)
            out[var.name] = bool(z3.is_true(value)) if var.kind == "bool" else int(value.as_long())
        return out

    def decode_events(self, model: z3.ModelRef, v: Vars, i: Vars) -> list[list[tuple[int, int]]]:
        """The leaf events of the transition from ``v`` with inputs ``i``, per pass."""
        passes: list[list[tuple[int, int]]] = [[] for _ in range(self.passes)]
        count = len(self.events)
        values = self.evaluate_all([event.guard for event in self.events] + [event.code for event in self.events],
                                   model, v, i)
        for k, event in enumerate(self.events):
            if z3.is_true(values[k]):
                passes[event.pass_index].append((event.uid, int(values[count + k].as_long())))
        while len(passes) > 1 and not passes[-1]:
            passes.pop()
        return passes

    def error_reason(self, model: z3.ModelRef, v: Vars, i: Vars) -> str | None:
        for condition, message in self.error_messages:
            if z3.is_true(model.eval(self.at(condition, v, i), model_completion=True)):
                return message
        return None

    def state_formula(self, values: Mapping[str, bool | int], v: Vars | None = None) -> z3.BoolRef:
        """``v`` equals the given values (all state variables)."""
        current = v if v is not None else self.current()
        return and_(*[current[name] == value for name, value in values.items()])

    def size(self) -> int:
        return len(self.state)

    def specialize(self, lemmas: Sequence[z3.BoolRef]) -> tuple[TransitionSystem, dict[str, bool | int],
                                                               list[z3.BoolRef]]:
        """The TS with every variable that ``lemmas`` (proven invariants) fix to a constant
        replaced by that constant; the fixed values; the lemmas that fix nothing.

        The reachable states of the result are those of this TS without the fixed
        variables, so a verdict about one is a verdict about the other."""
        names = {var.name: var for var in self.state}
        fixed: dict[str, bool | int] = {}
        rest: list[z3.BoolRef] = []
        for lemma in lemmas:
            found = _fixes(lemma, names)
            if found is not None and found[0] not in fixed:
                fixed[found[0]] = found[1]
            else:
                rest.append(lemma)
        if not fixed:
            return self, {}, list(lemmas)
        pairs = [(names[name].const(), z3.BoolVal(value) if isinstance(value, bool) else z3.IntVal(value))
                 for name, value in fixed.items()]
        # every term rewritten in one substitution and one simplification: the terms share
        # most of their structure, which term by term would be walked again for each one
        live = self.liveness
        next_keys = [key for key in self.next_terms if key not in fixed]
        terms: list[z3.ExprRef] = [self.init_formula, self.input_constraint, self.error_formula,
                                   self.overflow_formula, self.divergence_formula]
        terms += [self.bad_formula if self.bad_formula is not None else TRUE,
                  self.target_formula if self.target_formula is not None else TRUE]
        terms += [self.next_terms[key] for key in next_keys]
        terms += list(self.observables.values())
        terms += [c for c, _ in self.error_messages]
        terms += [part for e in self.events for part in (e.guard, e.code)]
        terms += list(self.candidates) + list(rest)
        if live is not None:
            terms += [live.persist, *(part for r, g, _ in live.fairness for part in (r, g))]
        done = iter(rewrite_all(terms, pairs))

        def take(count: int) -> list[z3.ExprRef]:
            return [next(done) for _ in range(count)]

        init, input_constraint, error, overflow, divergence, bad, target = take(7)
        next_terms = dict(zip(next_keys, take(len(next_keys))))
        observables = dict(zip(self.observables, take(len(self.observables))))
        error_messages = tuple(zip(take(len(self.error_messages)), (m for _, m in self.error_messages)))
        events = tuple(Event(e.pass_index, e.uid, *take(2)) for e in self.events)
        candidates = tuple(take(len(self.candidates)))
        left = take(len(rest))
        if live is not None:
            persist = next(done)
            live = Liveness(persist, tuple((*take(2), w) for _, _, w in live.fairness), live.monotone)
        # the initial condition must allow the fixed values (true of an invariant)
        return (TransitionSystem(
            state=tuple(var for var in self.state if var.name not in fixed), inputs=self.inputs, init_formula=init,
            next_terms=next_terms, input_constraint=input_constraint, observables=observables,
            observable_kinds=self.observable_kinds,
            bad_formula=bad if self.bad_formula is not None else None,
            target_formula=target if self.target_formula is not None else None,
            liveness=live, error_formula=error, overflow_formula=overflow, divergence_formula=divergence,
            error_messages=error_messages, events=events, passes=self.passes, mode=self.mode,
            notes=self.notes + (f"{len(fixed)} variables fixed",), stats=self.stats, candidates=candidates),
            fixed, left)

    def localized(self, keep: frozenset[str]) -> TransitionSystem:
        """An over-approximation that keeps only the state variables ``keep``: every other
        one becomes an input, free at every tick, the inputs lose their constraints, and
        faults are not told apart.

        Every path of this TS, projected on ``keep``, is a path of the localized one, so
        an invariant over ``keep`` that the localized TS preserves (from in-domain states to
        in-domain states: a write outside a domain is a fault) holds in every state this one
        reaches without a fault. Its paths are not decoded: a counterexample may be spurious."""
        free = tuple(var for var in self.state if var.name not in keep)
        return TransitionSystem(
            state=tuple(var for var in self.state if var.name in keep), inputs=self.inputs + free,
            init_formula=self.init_formula, next_terms={k: v for k, v in self.next_terms.items() if k in keep},
            input_constraint=z3.BoolVal(True), observables={}, observable_kinds={},
            bad_formula=self.bad_formula, target_formula=self.target_formula, passes=self.passes, mode=self.mode,
            notes=self.notes + (f"localized to {len(keep)} of {len(self.state)} state variables",),
            stats=self.stats)

    def state_names(self, *terms: z3.ExprRef) -> frozenset[str]:
        """The state variables whose current value ``terms`` read."""
        names = {var.name for var in self.state}
        found: set[str] = set()
        seen: set[int] = set()
        stack = list(terms)
        while stack:
            term = stack.pop()
            key = term.get_id()
            if key in seen:
                continue
            seen.add(key)
            if z3.is_const(term) and term.decl().kind() == z3.Z3_OP_UNINTERPRETED:
                if term.decl().name() in names:
                    found.add(term.decl().name())
            else:
                stack.extend(term.children())
        return frozenset(found)

    def depends_on(self, names: frozenset[str]) -> frozenset[str]:
        """``names`` and the state variables their next values read (one step of the cone of influence)."""
        return names | self.state_names(*(self.next_terms[name] for name in sorted(names)))

    @property
    def core(self) -> tuple[Var, ...]:
        """The variables that determine the future: all but the last tick's observables
        (those are functions of the transition that produced the state)."""
        return tuple(var for var in self.state if not var.name.startswith("obs."))


def rewrite_all(terms: Sequence[z3.ExprRef], pairs: Sequence[tuple[z3.ExprRef, z3.ExprRef]]) -> list[z3.ExprRef]:
    """Each term with ``pairs`` substituted and simplified, all of them in one pass."""
    if not terms:
        return []
    pack = z3.Function("carve!pack", *[term.sort() for term in terms], z3.BoolSort())
    packed = z3.simplify(Substitution(pairs)(pack(*terms)))
    return [packed.arg(k) for k in range(len(terms))]


def instantiate_many(terms: Sequence[z3.ExprRef], pairs: Sequence[tuple[z3.ExprRef, z3.ExprRef]]) -> list[z3.ExprRef]:
    substitution = Substitution(pairs)
    return [substitution(t) for t in terms]


def _fixes(lemma: z3.BoolRef, names: Mapping[str, Var]) -> tuple[str, bool | int] | None:
    """``x == c``, ``b`` or ``Not(b)`` over one state variable: (name, value)."""
    if z3.is_const(lemma) and lemma.decl().kind() == z3.Z3_OP_UNINTERPRETED and str(lemma) in names:
        return str(lemma), True
    if z3.is_not(lemma):
        inner = lemma.arg(0)
        if z3.is_const(inner) and inner.decl().kind() == z3.Z3_OP_UNINTERPRETED and str(inner) in names:
            return str(inner), False
        return None
    if z3.is_eq(lemma):
        a, b = lemma.arg(0), lemma.arg(1)
        for x, c in ((a, b), (b, a)):
            if z3.is_const(x) and x.decl().kind() == z3.Z3_OP_UNINTERPRETED and str(x) in names and \
                    z3.is_int_value(c):
                return str(x), int(c.as_long())
    return None
