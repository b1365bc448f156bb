"""Tree + contracts + property -> :class:`~carve.translate.ts.TransitionSystem`.

State variables (all with finite domains):

- ``st[u]`` the stored status of node ``u`` (IDLE..FAILURE; SKIPPED is never stored);
- ``mem[u].<field>`` node memory: child indices, skipped counts, Parallel completed
  flags and counters, IfThenElse branch, Switch running child, TryCatch state,
  Repeat/Retry counters (not kept for -1, whose counter only grows), RunOnce's stored
  status, Precondition's flag, timers' started/flag/armed and *remaining ticks* to the
  deadline (``ceil(msec / period_ms)`` when armed, decremented after each root tick);
- ``w:<name>`` world variables and typed blackboard entries (by storage key);
- ``runs[u]`` for an action leaf with a contract: RUNNING answers so far in this run
  (saturating at max(min_ticks, max_ticks));
- ``wake`` BT.CPP's sticky wake-up flag (tickOnce only);
- per-tick observables of the observed nodes: ``obs.status[u]`` (the property
  observable ``status(n)``), ``obs.ticked[u]``, ``obs.halted[u]``, ``obs.started[u]``, ``obs.skipped[u]``,
  ``obs.succ[u]``; ``obs.pre`` (a leaf started with its ``requires`` false);
- ``tick`` (saturating) when a property needs it, ``err``/``ovf`` (sticky fault sinks),
  and the property's monitor variables.

One transition = the environment's updates, then one root tick (all of tickOnce's
wake-up passes), then time advances by one period.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Iterable

import z3  # type: ignore[import-untyped]

from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.model.world import Kind
from carve.runtime.machine import TickMode
from carve.runtime.status import FAILURE, IDLE, RUNNING, SUCCESS
from carve.translate import budget
from carve.translate.exprs import SNum, Unsupported, from_domain, to_term
from carve.translate.nodes import nav2
from carve.translate.nodes.sequences import SEQUENCES
from carve.translate.nodes.timers import TIMERS
from carve.translate.semantics import MAX_COUNTER_VALUES, Unrolling
from carve.translate.terms import FALSE, TRUE, Fin, and_, is_false, ite_int, not_, or_
from carve.translate.ts import Event, TransitionSystem, Var

DEFAULT_PERIOD_MS = 100
#: Wake-up passes unrolled when the static estimate is larger (overflow is detected).
DEFAULT_MAX_PASSES = 8


@dataclass(frozen=True, slots=True)
class Options:
    mode: TickMode | None = None  # None: the default of the tree's semantics
    period_ms: int = DEFAULT_PERIOD_MS
    passes: int | None = None  # None: the static estimate, capped at max_passes
    max_passes: int = DEFAULT_MAX_PASSES
    observe_all: bool = False
    env_before_first_tick: bool = True


def pass_estimate(tree: Tree, mode: TickMode) -> int:
    """How many wake-up passes one tickOnce can take, estimated from the tree.

    Exact (1) when nothing can signal a wake-up; otherwise one pass per possible yield
    of a run (plus the sticky flag of the previous tick). Repeat/Retry of -1 cycles,
    KeepRunningUntilFailure and reactive parents can restart yielding nodes within a
    tick; the overflow observable catches every case the estimate misses.
    """
    if mode is TickMode.ROOT:  # BT.CPP 3.8: no passes, but its loops go on within the tick
        return _loop_estimate(tree)
    if mode is not TickMode.ONCE:
        return 1
    yields = 0
    for node in tree.nodes:
        if node.id in SEQUENCES and SEQUENCES[node.id][2]:
            yields += max(len(node.children) - 1, 0)
        elif node.id in ("Repeat", "RetryUntilSuccessful"):
            port = node.port("num_cycles" if node.id == "Repeat" else "num_attempts")
            try:
                limit = int(port.text) if port is not None else 0
            except ValueError:
                limit = 4
            yields += limit if limit > 0 else 4
        elif node.id in TIMERS:
            yields += 1
    return 1 if yields == 0 else yields + 2


def _loop_estimate(tree: Tree) -> int:
    """How many times a BT.CPP 3.8 Repeat/Retry can go round within one tick: its literal
    limit, or 4 for -1 (the overflow observable catches a loop that goes on longer)."""
    rounds = 1
    for node in tree.nodes:
        if node.id in ("Repeat", "RetryUntilSuccessful") and not node.external:
            port = node.port("num_cycles" if node.id == "Repeat" else "num_attempts")
            try:
                limit = int(port.text) if port is not None else 0
            except ValueError:
                limit = 4
            rounds = max(rounds, limit if limit > 0 else 4)
    return rounds


class Builder:
    """The transition system of one tree under its contracts, without a property."""

    def __init__(self, tree: Tree, bound: BoundModel, options: Options, observed: frozenset[int] | None) -> None:
        self.tree = tree
        self.bound = bound
        self.options = options
        self.mode = TickMode.for_semantics(tree.semantics, options.mode)
        self.passes = options.passes if options.passes is not None else min(pass_estimate(tree, self.mode),
                                                                              options.max_passes)
        self.passes = max(self.passes, 1)
        #: when the tick never returns (its passes repeat), over the state and the inputs
        self.divergence: z3.BoolRef = FALSE
        self.repeat_cuts: list[z3.BoolRef] = []
        # the repeat detection of tickOnce reads every node's observables of the tick
        tracked = None if self.mode is not TickMode.EXACTLY and self.passes > 1 else observed
        self.u = Unrolling(tree, bound, period_ms=options.period_ms, observed=tracked,
                           loop_iterations=self.passes if self.mode is TickMode.ROOT else 1)
        self.observed_uids = [n.uid for n in tree.nodes if observed is None or n.uid in observed]
        self.tracked_uids = [n.uid for n in tree.nodes if self.u.is_observed(n.uid)]
        self.state: list[Var] = []
        self.consts: dict[str, z3.ExprRef] = {}
        self.init_parts: list[z3.BoolRef] = []
        self.next: dict[str, z3.ExprRef] = {}
        self.observables: dict[str, z3.ExprRef] = {}
        self.constants: set[str] = set()
        self.kinds: dict[str, object] = {}

    def var(self, name: str, kind: str, lo: int = 0, hi: int = 1, values: tuple[int, ...] | None = None) -> z3.ExprRef:
        if values is not None and len(values) == hi - lo + 1:
            values = None
        if kind == "int" and (lo == hi or (values is not None and len(values) == 1)):
            # a constant: no state variable
            constant = z3.IntVal(values[0] if values is not None else lo)
            self.consts[name] = constant
            self.constants.add(name)
            return constant
        if kind == "int" and hi - lo + 1 > MAX_COUNTER_VALUES:
            raise Unsupported(f"the state variable {name} of {hi - lo + 1} values, more than the "
                              f"{MAX_COUNTER_VALUES} the symbolic engines encode (the explicit engine decides it)")
        var = Var(name, kind, lo, hi, values)
        self.state.append(var)
        const = var.const()
        self.consts[name] = const
        return const

    # --- the state ------------------------------------------------------------------------

    def declare(self) -> None:
        u = self.u
        f = u.frame
        for node in self.tree.nodes:
            budget.check()
            values = u.status_values(node)
            t = self.var(f"st[{node.uid}]", "int", min(values), max(values), tuple(values))
            f.status[node.uid] = Fin.of_term(t, list(values))
            self.init_parts.append(t == IDLE)
        for uid, fields in u.layout.fields.items():
            budget.check()
            mem: dict[str, Fin | z3.ArithRef] = {}
            for name, kind, lo, hi in fields:
                t = self.var(f"mem[{uid}].{name}", kind, lo, hi)
                if kind == "bool":
                    assert isinstance(t, z3.BoolRef)
                    mem[name] = Fin.of_bool(t)
                    self.init_parts.append(not_(t))
                else:
                    assert isinstance(t, z3.ArithRef)
                    mem[name] = Fin.of_term(t, list(range(lo, hi + 1)))
                    initial = -1 if name == "running" else 0
                    self.init_parts.append(t == initial)
            f.mem[uid] = mem
        for variable in self.bound.world.variables:
            domain = variable.domain
            if domain.kind is Kind.BOOL:
                t = self.var(f"w:{variable.name}", "bool")
            elif domain.kind is Kind.ENUM:
                t = self.var(f"w:{variable.name}", "int", 0, len(domain.names) - 1)
            else:
                t = self.var(f"w:{variable.name}", "int", domain.min, domain.max)
            f.vals[variable.name] = from_domain(domain, t)
            from carve.translate.exprs import constant
            self.init_parts.append(or_(*[to_term(constant(domain, value)) == t for value in variable.initial]))
            self.observables[variable.name] = t
            self.kinds[variable.name] = domain
        for uid, cap in u.run_caps.items():
            t = self.var(f"runs[{uid}]", "int", 0, cap)
            f.runs[uid] = Fin.of_term(t, list(range(cap + 1)))
            self.init_parts.append(t == 0)
        if self.mode is TickMode.ONCE:
            wake = self.var("wake", "bool")
            assert isinstance(wake, z3.BoolRef)
            f.wake = wake
            self.init_parts.append(not_(wake))
        for uid in self.observed_uids:
            budget.check()
            t = self.var(f"obs.status[{uid}]", "int", 0, 4)
            self.init_parts.append(t == IDLE)
            for name in ("ticked", "halted", "started", "succ", "skipped"):
                b = self.var(f"obs.{name}[{uid}]", "bool")
                self.init_parts.append(not_(b))
        for uid in self.tracked_uids:
            f.ret[uid] = Fin.const(-1)
            f.ticked[uid] = FALSE
            f.halted[uid] = FALSE
            f.started[uid] = FALSE
            f.succeeded[uid] = FALSE
            f.skipped[uid] = FALSE
        pre = self.var("obs.pre", "bool")
        self.init_parts.append(not_(pre))
        for name in ("err", "ovf"):
            b = self.var(name, "bool")
            self.init_parts.append(not_(b))

    # --- one transition -----------------------------------------------------------------------

    def environment(self) -> None:
        u = self.u
        for update in self.bound.world.updates:
            translator = u.contract_translator(f"the environment update '{update.name}' ({update.location})")
            enabled = TRUE if update.when is None else translator.to_bool(translator.value(update.when, TRUE), TRUE,
                                                                          "'when'")
            if not update.always:
                chosen = u.new_input(f"env:{update.name}", 0, 1, enabled)
                enabled = and_(enabled, chosen.is_(1))
            u.apply_assignments(update.assignments, enabled, f"the environment update '{update.name}'")

    def step(self, passes: int) -> tuple[Fin, z3.BoolRef]:
        """Engine.step: timers, pass 0, then (tickOnce) a pass per consumed wake-up.

        A tick that would need pass ``passes`` is cut off as System cuts it when its
        pass-start situations repeat (a shorter choice sequence gives the same states),
        and is an *overflow* otherwise (the unrolling is too short)."""
        u = self.u
        f = u.frame
        root = self.tree.root
        u.pass_index = 0
        u.fire_timers(TRUE)
        detect = self.mode is TickMode.ONCE and passes > 1
        snapshots = [u.snapshot()] if detect else []
        status = u.execute(root, TRUE)
        overflow = FALSE
        if self.mode is TickMode.ONCE:
            live = TRUE
            for p in range(1, passes):
                u.pass_index = p
                running = and_(live, status.is_(RUNNING))
                u.fire_timers(running)
                go = and_(running, f.wake)
                f.wake = and_(f.wake, not_(go))
                if detect:
                    snapshots.append(u.snapshot())
                result = u.execute(root, go)
                status = Fin.ite(go, result, status)
                live = go
            u.pass_index = passes - 1
            running = and_(live, status.is_(RUNNING))
            u.fire_timers(running)
            needed = and_(running, f.wake)
            if detect and not is_false(needed):
                f.wake = and_(f.wake, not_(needed))
                snapshots.append(u.snapshot())
                repeat = or_(*[u.same(snapshots[i], snapshots[j])
                               for j in range(len(snapshots)) for i in range(j)])
                # cut as System cuts it; the tick that never returns it stands for is kept apart
                self.divergence = and_(needed, repeat)
                self.repeat_cuts.append(not_(self.divergence))
                u.constraints.append(self.repeat_cuts[-1])
                overflow = and_(needed, not_(repeat))
            else:
                overflow = needed
        else:
            u.fire_timers(TRUE)
        overflow = or_(overflow, *u.overflows)
        if u.loop_divergences:  # BT.CPP 3.8: cut as System cuts an in-tick loop that repeats
            loops = or_(*u.loop_divergences)
            self.divergence = or_(self.divergence, loops)
            self.repeat_cuts.append(not_(loops))
            u.constraints.append(self.repeat_cuts[-1])
        u.set_status(root.uid, status.in_((SUCCESS, FAILURE)), IDLE)
        return status, overflow

    def build(self) -> TransitionSystem:
        passes = self.passes
        self.declare()
        u = self.u
        f = u.frame
        err_now = self.consts["err"]
        ovf_now = self.consts["ovf"]
        assert isinstance(err_now, z3.BoolRef) and isinstance(ovf_now, z3.BoolRef)
        self.environment()
        status, overflow = self.step(passes)
        root_uid = self.tree.root.uid
        # time advances by one period after the tick
        for node in u.timers:
            armed = u.mem(node.uid, "armed")
            rem = u.mem(node.uid, "rem")
            f.mem[node.uid]["rem"] = Fin.ite(armed.is_(True), rem.map(lambda r: max(int(r) - 1, 0)),  # type: ignore[call-overload]
                                             Fin.const(0))
        nav2.after_tick(u)  # RateController's count of ticks; IDLE decorators' memory cleared
        # canonical run counters: 0 unless RUNNING
        for uid in u.run_caps:
            f.runs[uid] = Fin.ite(f.status[uid].is_(RUNNING), f.runs[uid], Fin.const(0))
        # System: a typed blackboard entry outside its domain after the tick is an error
        for variable in self.bound.world.variables:
            board_value = f.vals[variable.name]
            if variable.blackboard and variable.domain.kind is Kind.INT and isinstance(board_value, SNum):
                inside = and_(board_value.t >= variable.domain.min, board_value.t <= variable.domain.max)
                u.error(not_(inside), f"the tree sets the blackboard entry '{variable.name}' outside its domain "
                                      f"{variable.domain}")
                f.vals[variable.name] = SNum(ite_int(inside, board_value.t, z3.IntVal(variable.domain.min)))
        nxt = self.next
        variables = {var.name: var for var in self.state}

        def clamped(name: str, value: Fin) -> z3.ArithRef:
            """The value kept in the variable's domain: only unreachable states leave it
            (e.g. a skipped count above the number of children), so the domain is an
            inductive invariant by construction (k-induction relies on it)."""
            if name in self.constants:
                return self.consts[name]
            var = variables[name]
            allowed = var.values if var.values is not None else range(var.lo, var.hi + 1)
            return value.map(lambda v: v if v in allowed else var.lo).term()

        for node in self.tree.nodes:
            budget.check()
            nxt[f"st[{node.uid}]"] = clamped(f"st[{node.uid}]", f.status[node.uid])
        for uid, fields in u.layout.fields.items():
            for name, kind, _, _ in fields:
                value = f.mem[uid][name]
                assert isinstance(value, Fin)
                key = f"mem[{uid}].{name}"
                nxt[key] = value.bool_term() if kind == "bool" else clamped(key, value)
        for variable in self.bound.world.variables:
            nxt[f"w:{variable.name}"] = to_term(f.vals[variable.name])
        for uid in u.run_caps:
            nxt[f"runs[{uid}]"] = clamped(f"runs[{uid}]", f.runs[uid])
        if self.mode is TickMode.ONCE:
            nxt["wake"] = f.wake
        for uid in self.observed_uids:
            returned = f.ret[uid]
            stored = f.status[uid]
            derived = Fin.ite(stored.is_(RUNNING), Fin.const(RUNNING), Fin.const(IDLE))
            observed_status = Fin([(v, c) for v, c in returned.cases if v != -1]
                                  + [(v, and_(returned.is_(-1), c)) for v, c in derived.cases])
            nxt[f"obs.status[{uid}]"] = clamped(f"obs.status[{uid}]", observed_status)
            nxt[f"obs.ticked[{uid}]"] = f.ticked[uid]
            nxt[f"obs.halted[{uid}]"] = f.halted[uid]
            nxt[f"obs.started[{uid}]"] = f.started[uid]
            nxt[f"obs.succ[{uid}]"] = f.succeeded[uid]
            nxt[f"obs.skipped[{uid}]"] = f.skipped[uid]
        nxt["obs.pre"] = f.pre_violation
        error_now = or_(*[c for c, _ in u.errors])
        nxt["err"] = or_(err_now, error_now)
        nxt["ovf"] = or_(ovf_now, overflow)
        # observables over the current state
        for uid in self.observed_uids:
            self.observables[f"status[{uid}]"] = self.consts[f"obs.status[{uid}]"]
            self.kinds[f"status[{uid}]"] = "status"
            for name in ("ticked", "halted", "started", "skipped"):
                self.observables[f"{name}[{uid}]"] = self.consts[f"obs.{name}[{uid}]"]
                self.kinds[f"{name}[{uid}]"] = "bool"
        for node in self.tree.nodes:
            self.observables[f"running[{node.uid}]"] = self.consts[f"st[{node.uid}]"] == RUNNING
            self.kinds[f"running[{node.uid}]"] = "bool"
        if root_uid in self.observed_uids:
            self.observables["root"] = self.consts[f"obs.status[{root_uid}]"]
            self.kinds["root"] = "status"
        for name in self.constants:
            nxt.pop(name, None)
        # sinks: once faulty, stay (the engines never go through a fault)
        fault_now = or_(err_now, ovf_now)
        for name, term in list(nxt.items()):
            if name not in ("err", "ovf"):
                nxt[name] = z3.If(fault_now, self.consts[name], term) if not is_false(fault_now) else term
        input_constraint = and_(*u.constraints)
        # the tick never returns: its passes repeat, with every other input constraint met
        divergence = and_(self.divergence, *[c for c in u.constraints if not any(c is cut for cut in self.repeat_cuts)]) \
            if not is_false(self.divergence) else FALSE
        events = tuple(Event(p, uid, g, status_fin.term()) for p, uid, g, status_fin in u.events)
        stats = {"state_vars": len(self.state), "inputs": len(u.inputs), "passes": passes,
                 "leaf_call_sites": len(u.events)}
        return self._finish(input_constraint, divergence, events, passes, stats)

    def _finish(self, input_constraint: z3.BoolRef, divergence: z3.BoolRef, events: tuple[Event, ...], passes: int,
                stats: dict[str, int]) -> TransitionSystem:
        from carve.translate.lemmas import candidates
        inputs = tuple(Var(spec.name, "int", spec.lo, spec.hi) for spec in self.u.inputs)
        return TransitionSystem(
            state=tuple(self.state), inputs=inputs, init_formula=and_(*self.init_parts), next_terms=dict(self.next),
            input_constraint=input_constraint, divergence_formula=divergence, observables=dict(self.observables),
            observable_kinds=dict(self.kinds),
            error_formula=self.consts["err"], overflow_formula=self.consts["ovf"],
            error_messages=tuple(self.u.errors), events=events, passes=passes, mode=self.mode.value, stats=stats,
            candidates=tuple(candidates(self.tree, self.consts,
                                        {n.uid: self.u.status_values(n) for n in self.tree.nodes})))


def translate(tree: Tree, bound: BoundModel, prop: Property | None = None, *, mode: TickMode | None = None,
              period_ms: int = DEFAULT_PERIOD_MS, passes: int | None = None, max_passes: int = DEFAULT_MAX_PASSES,
              observe_all: bool = False, observe: Iterable[int] = ()) -> TransitionSystem:
    """The transition system of ``tree`` under its contracts, with ``prop`` encoded.

    The tick's observables are kept for the root, the nodes ``prop`` reads and the nodes
    in ``observe`` (every node with ``observe_all``). Raises
    :class:`~carve.translate.exprs.Unsupported` for what the symbolic engines do not
    encode.
    """
    from carve.translate.props import observed_nodes
    observed: frozenset[int] | None = None
    if not observe_all:
        observed = frozenset({tree.root.uid}) | frozenset(observe) | (
            observed_nodes(tree, prop) if prop is not None else frozenset())
    options = Options(mode=mode, period_ms=period_ms, passes=passes, max_passes=max_passes, observe_all=observe_all)
    base = _tree_systems.get(tree, bound, options, observed)
    if base is None:
        base = Builder(tree, bound, options, observed).build()
        _tree_systems.put(tree, bound, options, observed, base)
    if prop is None:
        return base
    from carve.translate.props import encode_property
    return encode_property(base, tree, bound, prop)


class _TreeSystems:
    """The last few trees' transition systems without a property, by what they observe:
    the properties of one ``carve verify`` that observe the same nodes (world invariants
    observe only the root) share one translation (``encode_property`` copies it)."""

    KEPT = 8

    def __init__(self) -> None:
        self._systems: OrderedDict[tuple[int, int, Options, frozenset[int] | None],
                                   tuple[Tree, BoundModel, TransitionSystem]] = OrderedDict()

    def get(self, tree: Tree, bound: BoundModel, options: Options,
            observed: frozenset[int] | None) -> TransitionSystem | None:
        key = (id(tree), id(bound), options, observed)
        entry = self._systems.get(key)
        if entry is None or entry[0] is not tree or entry[1] is not bound:  # an id reused by another object
            return None
        self._systems.move_to_end(key)
        return entry[2]

    def put(self, tree: Tree, bound: BoundModel, options: Options, observed: frozenset[int] | None,
            ts: TransitionSystem) -> None:
        self._systems[(id(tree), id(bound), options, observed)] = (tree, bound, ts)
        while len(self._systems) > self.KEPT:
            self._systems.popitem(last=False)


_tree_systems = _TreeSystems()

