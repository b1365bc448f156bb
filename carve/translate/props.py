"""Properties as monitors over the transition system's states.

Formulas are evaluated in every state, the initial one included (tick 0, root IDLE,
nothing ticked). Safety properties become ``bad(v)``; a monitor's variables are extra
state updated from the observables of the state just reached:

- invariant φ: bad = ¬φ; never φ: bad = φ; reachable φ: target = φ;
- precedence (no T before R): ``seen`` = R held in some state so far (this one
  included); bad = T ∧ ¬seen;
- response T -> R within N: ``age`` = ticks since the oldest trigger not yet answered
  (-1: none); bad = age == N (R did not hold in the N+1 states from the trigger on);
- termination within N: ``done`` = the root returned SUCCESS/FAILURE in some tick;
  bad = ¬done ∧ tick >= N;
- resource exclusion: two RUNNING leaves hold the same resource;
- preconditions: a leaf started this tick while its ``requires`` was false;
- eventually φ / response / termination without a bound: liveness, a fair path on
  which ``persist`` holds forever (¬seen φ; a pending trigger; ¬done).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import z3  # type: ignore[import-untyped]

from carve.check.tick_bound import UnboundedTick, model_tick_cap
from carve.model.contracts import BoundModel, LeafKind
from carve.model.expr.ast import Call, Expr, Name, children
from carve.model.ir import Node, Tree
from carve.model.observables import resolve_node as resolve_uid
from carve.model.properties import Property, PropertyKind
from carve.model.world import Domain, Kind
from carve.runtime.status import FAILURE, RUNNING, SUCCESS, Status
from carve.translate.exprs import SBool, SNum, SStr, SymVal, Translator, Unsupported, from_domain
from carve.translate.terms import TRUE, Fin, Substitution, and_, ite_int, not_, or_
from carve.translate.ts import Liveness, TransitionSystem, Var

NODE_FUNCTIONS = ("status", "ticked", "halted", "running", "started", "skipped")


def resolve_node(tree: Tree, ref: str) -> Node:
    """A node named by uid, path or (unique) instance name (loaded properties name uids)."""
    return tree.node(resolve_uid(tree, ref))


def _walk(expr: Expr | None) -> list[Expr]:
    if expr is None:
        return []
    out = [expr]
    for child in children(expr):
        out.extend(_walk(child))
    return out


def _formulas(prop: Property) -> list[Expr]:
    parts = [prop.formula, prop.trigger, prop.response] + [f.formula for f in prop.fairness]
    return [e for p in parts for e in _walk(p)]


def observed_nodes(tree: Tree, prop: Property) -> frozenset[int]:
    """The nodes whose per-tick observables the property reads."""
    uids: set[int] = set()
    for expr in _formulas(prop):
        if isinstance(expr, Call) and expr.func in NODE_FUNCTIONS:
            for arg in expr.args:
                if isinstance(arg, Name):
                    uids.add(resolve_node(tree, arg.key).uid)
    for fairness in prop.fairness:
        if fairness.leaf is not None:
            uids.add(resolve_node(tree, fairness.leaf).uid)
    return frozenset(uids)


def tick_bound(prop: Property, tree: Tree, bound: BoundModel) -> int | None:
    """Where the ``tick`` observable saturates (as System's: tick_cap + 1), None when unread.
    Unsupported when no cap keeps the formulas' truth (:mod:`carve.check.tick_bound`)."""
    if not any(isinstance(e, Name) and e.key == "tick" for e in _formulas(prop)):
        return None
    try:
        return model_tick_cap(tree, bound, [prop]) + 1
    except UnboundedTick as unbounded:
        raise Unsupported(str(unbounded)) from None


@dataclass
class PropertyContext:
    """What a property formula reads: the observables of one state (canonical current)."""

    ts: TransitionSystem
    tree: Tree
    tick: z3.ArithRef | None
    variables: dict[str, Domain]

    def read(self, key: str) -> SymVal | None:
        if key in self.variables:
            return from_domain(self.variables[key], self.ts.observables[key])
        if key == "tick":
            if self.tick is None:
                raise Unsupported("'tick' without a bound")
            return SNum(self.tick)
        if key == "root":
            return SNum(self.ts.observables["root"])
        status = getattr(Status, key, None) if key.isupper() else None
        if isinstance(status, Status):
            return SNum(z3.IntVal(int(status)), True)
        for domain in self.variables.values():
            if domain.kind is Kind.ENUM and key in domain.names:
                return SStr(key)
        return None

    def domain(self, key: str) -> Domain | None:
        return None

    def write(self, key: str, value: SymVal, guard: z3.BoolRef) -> None:
        raise Unsupported("an assignment in a property")

    def enum_value(self, name: str) -> int | None:
        return dict(self.tree.enums).get(name)

    def choice(self, count: int, guard: z3.BoolRef, what: str) -> Fin:
        raise Unsupported("any_of in a property")

    def error(self, condition: z3.BoolRef, message: str) -> None:
        raise Unsupported(f"a property whose evaluation can fail: {message}")

    def call(self, call: Call, guard: z3.BoolRef) -> SymVal | None:
        if call.func not in NODE_FUNCTIONS or len(call.args) != 1 or not isinstance(call.args[0], Name):
            return None
        uid = resolve_node(self.tree, call.args[0].key).uid
        name = f"{call.func}[{uid}]"
        term = self.ts.observables[name]
        if call.func == "status":
            return SNum(term)
        return SBool(term)


def encode_property(ts: TransitionSystem, tree: Tree, bound: BoundModel, prop: Property) -> TransitionSystem:
    variables = {v.name: v.domain for v in bound.world.variables}
    state = list(ts.state)
    next_terms = dict(ts.next_terms)
    init_parts = [ts.init_formula]
    observables = dict(ts.observables)
    kinds = dict(ts.observable_kinds)
    base = [(var.const(), next_terms[var.name]) for var in ts.state]
    fault = z3.Or(ts.error_formula, ts.overflow_formula)

    tick: z3.ArithRef | None = None
    limit = tick_bound(prop, tree, bound)
    if limit is not None:
        var = Var("tick", "int", 0, limit)
        state.append(var)
        tick = var.const()
        assert tick is not None
        next_terms["tick"] = z3.If(fault, tick, ite_int(tick < limit, tick + 1, tick))
        init_parts.append(tick == 0)
        observables["tick"] = tick
        kinds["tick"] = "int"
        base.append((tick, next_terms["tick"]))
    ctx = PropertyContext(replace(ts, observables=observables), tree, tick, variables)

    def formula(expr: Expr | None, what: str) -> z3.BoolRef:
        if expr is None:
            raise Unsupported(f"the property '{prop.name}' has no {what}")
        translator = Translator(ctx, f"the {what} of property '{prop.name}'")
        return translator.to_bool(translator.value(expr, TRUE), TRUE, what)

    to_next = Substitution(base)

    def after(term: z3.ExprRef) -> z3.ExprRef:
        """The term over the state reached by the transition."""
        return to_next(term)

    def monitor(name: str, kind: str, lo: int, hi: int, initial: z3.ExprRef, update: z3.ExprRef) -> z3.ExprRef:
        """``update`` is over the monitor's own current value and the *new* state (canonical)."""
        var = Var(name, kind, lo, hi)
        const = var.const()
        state.append(var)
        init_parts.append(const == initial)
        next_terms[name] = z3.If(fault, const, update)
        return const

    kind = prop.kind
    bad: z3.BoolRef | None = None
    target: z3.BoolRef | None = None
    liveness: Liveness | None = None
    root = ts.observables.get("root")
    if kind is PropertyKind.INVARIANT:
        bad = not_(formula(prop.formula, "formula"))
    elif kind is PropertyKind.NEVER:
        bad = formula(prop.formula, "formula")
    elif kind is PropertyKind.REACHABLE:
        target = formula(prop.formula, "formula")
    elif kind is PropertyKind.PRECEDENCE:
        trigger, response = formula(prop.trigger, "trigger"), formula(prop.response, "response")
        seen = monitor("mon.seen", "bool", 0, 1, response, z3.Or(z3.Bool("mon.seen"), after(response)))
        bad = and_(trigger, not_(seen))
    elif kind is PropertyKind.RESPONSE and prop.within is not None:
        n = prop.within
        trigger, response = formula(prop.trigger, "trigger"), formula(prop.response, "response")
        age = z3.Int("mon.age")
        t2, r2 = after(trigger), after(response)
        update = z3.If(r2, -1, z3.If(age >= 0, z3.If(age + 1 < n, age + 1, n), z3.If(t2, 0, -1)))
        initial = z3.If(response, -1, z3.If(trigger, 0, -1))
        monitor("mon.age", "int", -1, n, initial, update)
        bad = age == n
    elif kind is PropertyKind.TERMINATION and prop.within is not None:
        assert root is not None
        n = prop.within
        finished = or_(root == SUCCESS, root == FAILURE)
        done = monitor("mon.done", "bool", 0, 1, finished, z3.Or(z3.Bool("mon.done"), after(finished)))
        steps = z3.Int("mon.steps")
        monitor("mon.steps", "int", 0, n, z3.IntVal(0), z3.If(steps < n, steps + 1, steps))
        bad = and_(not_(done), steps >= n)
    elif kind is PropertyKind.RESOURCE_EXCLUSION:
        holders: dict[str, list[int]] = {}
        for uid, contract in bound.contracts:
            if contract.kind is LeafKind.ACTION:
                for resource in contract.resources:
                    holders.setdefault(resource, []).append(uid)
        clashes = []
        current = ts.current()
        for resource, uids in holders.items():
            running = [current[f"st[{uid}]"] == RUNNING for uid in uids]
            for i in range(len(running)):
                for j in range(i + 1, len(running)):
                    clashes.append(and_(running[i], running[j]))
        bad = or_(*clashes)
    elif kind is PropertyKind.PRECONDITIONS:
        bad = z3.Bool("obs.pre")
    elif kind in (PropertyKind.EVENTUALLY, PropertyKind.TERMINATION):
        if kind is PropertyKind.EVENTUALLY:
            goal = formula(prop.formula, "formula")
        else:
            assert root is not None
            goal = or_(root == SUCCESS, root == FAILURE)
        seen = monitor("mon.seen", "bool", 0, 1, goal, z3.Or(z3.Bool("mon.seen"), after(goal)))
        liveness = Liveness(not_(seen), _fairness(ctx, tree, prop, formula), monotone=True)
    elif kind is PropertyKind.RESPONSE:
        trigger, response = formula(prop.trigger, "trigger"), formula(prop.response, "response")
        pending = z3.Bool("mon.pending")
        monitor("mon.pending", "bool", 0, 1, and_(trigger, not_(response)),
                z3.And(z3.Or(pending, after(trigger)), z3.Not(after(response))))
        liveness = Liveness(pending, _fairness(ctx, tree, prop, formula))
    else:
        raise Unsupported(f"the property kind '{kind.value}'")
    notes: tuple[str, ...] = ()
    if liveness is None and prop.fairness:
        notes = ("fairness assumptions do not change a safety property",)
    return replace(ts, state=tuple(state), next_terms=next_terms, init_formula=and_(*init_parts),
                   observables=observables, observable_kinds=kinds, bad_formula=bad, target_formula=target,
                   liveness=liveness, notes=ts.notes + notes)


def _fairness(ctx: PropertyContext, tree: Tree, prop: Property,
              formula: object) -> tuple[tuple[z3.BoolRef, z3.BoolRef, str], ...]:
    pairs: list[tuple[z3.BoolRef, z3.BoolRef, str]] = []
    for fairness in prop.fairness:
        if fairness.kind == "eventually_succeeds" and fairness.leaf is not None:
            uid = resolve_node(tree, fairness.leaf).uid
            pairs.append((z3.Bool(f"obs.ticked[{uid}]"), z3.Bool(f"obs.succ[{uid}]"),
                          f"{fairness.leaf} eventually succeeds"))
        elif fairness.kind == "infinitely_often" and fairness.formula is not None:
            assert callable(formula)
            pairs.append((TRUE, formula(fairness.formula, "fairness formula"), "infinitely often"))
        else:
            raise Unsupported(f"the fairness assumption '{fairness.kind}'")
    return tuple(pairs)

