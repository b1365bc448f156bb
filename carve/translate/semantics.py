"""BT.CPP 4.10's tick semantics, executed symbolically: one root tick as terms.

Every runner of :mod:`carve.runtime.nodes` has its counterpart here, written in the same
order of statements. A node is *executed under a guard*, the condition under which the
runtime would execute it at that point; every write becomes ``new = If(guard, value,
old)`` (on :class:`~carve.translate.terms.Fin` values: per value, its condition), so
later code sees exactly what the runtime would see on each path. Loops that run over
children are unrolled over the (static) children; the Repeat/Retry loop runs its child
at most twice per tick (the second time from IDLE, which either yields or ends the
loop), so it is unrolled twice. tickOnce's wake-up passes are unrolled ``passes`` times;
a tick that would need another pass sets the *overflow* condition.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Hashable, Mapping

import z3  # type: ignore[import-untyped]

from carve.errors import CarveError
from carve.model.contracts import BoundModel, Contract, LeafKind
from carve.model.expr.ast import Call, Program
from carve.model.ir import Category, Node, PortKind, Tree
from carve.model.observables import STATUS_VALUES as STATUS_NUMBERS
from carve.model.world import Assignment, Domain, Kind, Variable
from carve.runtime.blackboard import ScopeResolver
from carve.runtime.machine import HALTED
from carve.runtime.nodes.base import as_int, port_bool
from carve.runtime.nodes.branching import _cases_equal
from carve.runtime.nodes.parallel import threshold
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS, parse_status
from carve.translate import budget
from carve.translate.exprs import SBool, SEnum, SNum, SStr, SymVal, Translator, Unsupported, from_domain, merge, \
    to_term
from carve.translate.terms import FALSE, TRUE, Fin, and_, is_false, is_true, ite_int, not_, or_

STATUS_VALUES = (IDLE, RUNNING, SUCCESS, FAILURE)
#: Node types whose runners this module reproduces.
SEQUENCES = {"Sequence": (SUCCESS, FAILURE, False, False), "SequenceWithMemory": (SUCCESS, FAILURE, True, True),
             "AsyncSequence": (SUCCESS, FAILURE, True, False), "Fallback": (FAILURE, SUCCESS, False, False),
             "FallbackStar": (FAILURE, SUCCESS, False, False), "AsyncFallback": (FAILURE, SUCCESS, True, False)}
REACTIVE = {"ReactiveSequence": (SUCCESS, FAILURE), "ReactiveFallback": (FAILURE, SUCCESS)}
DECORATORS = {"Inverter", "ForceSuccess", "ForceFailure", "Repeat", "RetryUntilSuccessful", "KeepRunningUntilFailure",
              "RunOnce", "Precondition", "BlackboardCheckInt", "BlackboardCheckDouble", "BlackboardCheckString",
              "SubTree", "Timeout", "Delay"}
TIMERS = {"Timeout", "Delay", "Sleep"}
BUILTIN_LEAVES = {"AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard", "UnsetBlackboard",
                  "Sleep"}
CONTROLS = set(SEQUENCES) | set(REACTIVE) | {"Parallel", "ParallelAll", "IfThenElse", "WhileDoElse", "TryCatch"} | {
    f"Switch{n}" for n in range(2, 7)}

Mem = dict[str, Fin | z3.ArithRef]


@dataclass
class InputSpec:
    name: str
    lo: int
    hi: int
    const: z3.ArithRef


@dataclass
class LeafOccurrence:
    """One call site of an external leaf in the unrolled tick."""

    uid: int
    pass_index: int
    guard: z3.BoolRef
    status: Fin


class Frame:
    """The symbolic machine while one root tick is executed."""

    def __init__(self) -> None:
        self.status: dict[int, Fin] = {}
        self.mem: dict[int, Mem] = {}
        self.vals: dict[str, SymVal] = {}
        self.wake: z3.BoolRef = FALSE
        self.runs: dict[int, Fin] = {}
        self.ret: dict[int, Fin] = {}
        self.ticked: dict[int, z3.BoolRef] = {}
        self.halted: dict[int, z3.BoolRef] = {}
        self.started: dict[int, z3.BoolRef] = {}
        self.succeeded: dict[int, z3.BoolRef] = {}
        self.skipped: dict[int, z3.BoolRef] = {}
        self.violations: dict[int, z3.BoolRef] = {}  # leaves started with `requires` false

    @property
    def pre_violation(self) -> z3.BoolRef:
        return or_(*self.violations.values())


@dataclass(frozen=True)
class Layout:
    """Which state each node keeps (the symbolic image of ``initial_memory``)."""

    fields: Mapping[int, tuple[tuple[str, str, int, int], ...]]  # uid -> (field, kind, lo, hi)


class Unrolling:
    """Symbolic execution of the tree's tick semantics; see the module docstring."""

    def __init__(self, tree: Tree, bound: BoundModel, *, period_ms: int, observed: frozenset[int] | None) -> None:
        self.tree = tree
        self.bound = bound
        self.period_ms = period_ms
        self.resolver = ScopeResolver(tree)
        self.enums: dict[str, int] = dict(tree.enums)
        self.variables: dict[str, Variable] = {v.name: v for v in bound.world.variables}
        self.contracts: dict[int, Contract] = dict(bound.contracts)
        self.observed = observed  # None: every node
        self.frame = Frame()
        self.inputs: list[InputSpec] = []
        self.constraints: list[z3.BoolRef] = []
        self.errors: list[tuple[z3.BoolRef, str]] = []
        self.events: list[tuple[int, int, z3.BoolRef, Fin]] = []
        self.pass_index = 0
        self.counter = 0
        self.nodes: dict[int, Node] = {n.uid: n for n in tree.nodes}
        self.parents: dict[int, Node] = {c.uid: n for n in tree.nodes for c in n.children}
        self.programs: dict[tuple[int, str], Program] = {}
        self._may_run: dict[int, bool] = {}
        self.may_run(tree.root)
        self.layout = self._layout()
        self.timers = [n for n in tree.nodes if n.id in TIMERS and not n.external]
        self.run_caps = {uid: self._run_cap(c) for uid, c in self.contracts.items() if self._is_action_like(c)}
        for uid, contract in sorted(self.contracts.items()):
            if contract.requires is not None:
                self.frame.violations[uid] = FALSE

    # --- static structure -------------------------------------------------------------

    def _fail(self, what: str, node: Node) -> Unsupported:
        return Unsupported(f"{what} ({node.name}, {node.location})")

    def literal_port(self, node: Node, name: str, default: str | None) -> str | None:
        value = node.port(name)
        if value is None:
            return default
        if value.kind is not PortKind.LITERAL:
            raise self._fail(f"the port '{name}' of {node.id} read from the blackboard ('{value.text}')", node)
        return value.text

    def int_port(self, node: Node, name: str, default: str | None = None) -> int:
        text = self.literal_port(node, name, default)
        try:
            return as_int(text, node, name)
        except CarveError as error:
            raise self._fail(f"the port '{name}' of {node.id} is not an integer: {error.message}", node) from None

    def bool_port(self, node: Node, name: str, default: str) -> bool:
        text = self.literal_port(node, name, default)
        try:
            return port_bool(text, node, name)
        except CarveError as error:
            raise self._fail(f"the port '{name}' of {node.id}: {error.message}", node) from None

    def _ticks(self, msec: int) -> int:
        return max(0, math.ceil(msec / self.period_ms)) if msec > 0 else 0

    def _layout(self) -> Layout:
        fields: dict[int, tuple[tuple[str, str, int, int], ...]] = {}
        for node in self.tree.nodes:
            if node.external:
                continue
            n = len(node.children)
            kind = node.id
            f: list[tuple[str, str, int, int]] = []
            if kind in SEQUENCES:
                # a Sequence that cannot return RUNNING only keeps an index after a failure
                # (SequenceWithMemory); otherwise it is always 0 between ticks
                top = max(n - 1, 0) if self.may_run(node) or SEQUENCES[kind][3] else 0
                f = [("idx", "int", 0, top), ("skipped", "int", 0, n)]
            elif kind == "Parallel":
                f = [(f"done{i}", "bool", 0, 1) for i in range(n)] + [("succ", "int", 0, n), ("fail", "int", 0, n)]
            elif kind == "ParallelAll":
                f = [(f"done{i}", "bool", 0, 1) for i in range(n)] + [("fail", "int", 0, n)]
            elif kind == "IfThenElse":
                f = [("branch", "int", 0, 2)]
            elif kind.startswith("Switch") and kind in CONTROLS:
                f = [("running", "int", -1, n - 1)]
            elif kind == "TryCatch":
                f = [("idx", "int", 0, max(n - 2, 0)), ("skipped", "int", 0, n - 1), ("in_catch", "bool", 0, 1)]
            elif kind == "Repeat":
                cycles = self.int_port(node, "num_cycles")
                f = [("count", "int", 0, max(cycles - 1, 0))]
            elif kind == "RetryUntilSuccessful":
                attempts = self.int_port(node, "num_attempts")
                f = [("count", "int", 0, max(attempts - 1, 0))]
            elif kind == "RunOnce":
                f = [("stored", "int", 0, 3)]
            elif kind == "Precondition":
                f = [("started", "bool", 0, 1)]
            elif kind in ("Timeout", "Delay"):
                msec = self.int_port(node, "msec" if kind == "Timeout" else "delay_msec")
                f = [("started", "bool", 0, 1), ("flag", "bool", 0, 1), ("armed", "bool", 0, 1),
                     ("rem", "int", 0, self._ticks(max(msec, 0)))]
            elif kind == "Sleep":
                msec = self.int_port(node, "msec")
                f = [("armed", "bool", 0, 1), ("rem", "int", 0, self._ticks(max(msec, 0)))]
            if f:
                fields[node.uid] = tuple(f)
        return Layout(fields)

    @staticmethod
    def _run_cap(contract: Contract) -> int:
        """System._caps: where the count of RUNNING answers stops mattering."""
        return max(contract.max_ticks if contract.max_ticks is not None else contract.min_ticks, 0)

    @staticmethod
    def _is_action_like(contract: Contract) -> bool:
        """A contract whose leaf answers by outcomes and RUNNING (System._Oracle._options)."""
        return not (contract.kind is LeafKind.CONDITION and (contract.returns is not None or not contract.outcomes))

    def _can_run(self, contract: Contract) -> bool:
        return self._is_action_like(contract) and contract.can_run and (contract.max_ticks is None
                                                                         or contract.max_ticks > 0)

    def may_run(self, node: Node) -> bool:
        """Whether the node can ever return RUNNING (a static over-approximation).

        A node that cannot is never halted (halts only reach RUNNING nodes), so the
        halts of its subtree vanish from the encoding."""
        known = self._may_run.get(node.uid)
        if known is not None:
            return known
        kids = [self.may_run(child) for child in node.children]
        some = any(kids)
        kind = node.id
        result = True
        if node.external:
            contract = self.contracts.get(node.uid)
            if contract is not None:
                result = self._can_run(contract)
            else:
                result = node.category is not Category.CONDITION
        elif kind in SEQUENCES:
            result = some or (SEQUENCES[kind][2] and len(node.children) >= 2)
        elif kind in ("ParallelAll", "IfThenElse", "WhileDoElse", "TryCatch", "Inverter", "ForceSuccess",
                      "ForceFailure", "SubTree", "RunOnce", "Timeout") or kind in REACTIVE or \
                (kind.startswith("Switch") and kind in CONTROLS):
            result = some
        elif kind in ("Repeat", "RetryUntilSuccessful"):
            try:
                limit = self.int_port(node, "num_cycles" if kind == "Repeat" else "num_attempts")
            except Unsupported:
                limit = -1
            result = some or limit > 1 or limit == -1
        elif kind == "Precondition":
            result = some or (self.literal_port(node, "else", "FAILURE") or "").strip().upper() == "RUNNING"
        elif kind.startswith("BlackboardCheck"):
            result = some or str(self.literal_port(node, "return_on_mismatch", "FAILURE")).strip().upper() == "RUNNING"
        elif kind == "Sleep":
            try:
                result = self.int_port(node, "msec") > 0
            except Unsupported:
                result = True
        elif kind in ("AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard",
                      "UnsetBlackboard"):
            result = False
        self._may_run[node.uid] = result
        return result

    def may_skip(self, node: Node) -> bool:
        """Whether executing the node can return SKIPPED (its own scripts included)."""
        if any(script.attribute in ("_skipIf", "_while") for script in node.scripts):
            return True
        return self.tick_may_skip(node)

    def tick_may_skip(self, node: Node) -> bool:
        """Whether the node's tick (not its pre-conditions) can return SKIPPED."""
        kids = node.children
        kind = node.id
        if node.external or not kids:
            return False
        if kind in SEQUENCES or kind in REACTIVE or kind in ("Parallel", "ParallelAll"):
            return all(self.may_skip(child) for child in kids)
        if kind == "TryCatch":
            return all(self.may_skip(child) for child in kids[:-1])
        if kind in ("IfThenElse", "WhileDoElse") or (kind.startswith("Switch") and kind in CONTROLS):
            return any(self.may_skip(child) for child in kids)
        if kind == "KeepRunningUntilFailure":
            return False
        if kind == "RunOnce":
            return self.bool_port(node, "then_skip", "true") or self.may_skip(kids[0])
        if kind == "Precondition":
            return self.may_skip(kids[0]) or (self.literal_port(node, "else", "FAILURE") or "").strip().upper() == \
                "SKIPPED"
        if kind.startswith("BlackboardCheck"):
            return self.may_skip(kids[0]) or str(self.literal_port(node, "return_on_mismatch", "FAILURE")).strip() \
                .upper() == "SKIPPED"
        return self.may_skip(kids[0])

    def may_be_running(self, node: Node) -> bool:
        """Whether RUNNING can be the node's stored status between ticks: it returned
        RUNNING, or it set itself RUNNING and its tick returned SKIPPED (not stored)."""
        if self.may_run(node):
            return True
        return bool(node.children) and not node.external and node.id != "Precondition" and self.tick_may_skip(node)

    def status_values(self, node: Node) -> tuple[int, ...]:
        """The statuses a node can hold between ticks."""
        if not self.may_be_running(node):
            return (IDLE,) if node.uid == self.tree.root.uid else (IDLE, SUCCESS, FAILURE)
        if node.uid == self.tree.root.uid:
            return (IDLE, RUNNING)
        if node.external:
            contract = self.contracts.get(node.uid)
            if contract is not None:
                if not self._can_run(contract):
                    return (IDLE, SUCCESS, FAILURE)
            elif node.category is Category.CONDITION:
                return (IDLE, SUCCESS, FAILURE)
            return STATUS_VALUES
        if node.id in ("AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard"):
            return (IDLE, SUCCESS, FAILURE)
        return STATUS_VALUES

    # --- frame access -----------------------------------------------------------------

    def st(self, uid: int) -> Fin:
        return self.frame.status[uid]

    def set_status(self, uid: int, g: z3.BoolRef, value: int) -> None:
        if is_false(g):
            return
        self.frame.status[uid] = Fin.ite(g, Fin.const(value), self.frame.status[uid])

    def store_status(self, uid: int, g: z3.BoolRef, result: Fin) -> None:
        """``if result != SKIPPED: status = result`` under ``g``."""
        if is_false(g):
            return
        old = self.frame.status[uid]
        keep = or_(not_(g), result.is_(SKIPPED))
        cases = [(v, and_(g, c)) for v, c in result.cases if v != SKIPPED]
        cases += [(v, and_(keep, c)) for v, c in old.cases]
        self.frame.status[uid] = Fin(cases)

    def mem(self, uid: int, name: str) -> Fin:
        value = self.frame.mem[uid][name]
        assert isinstance(value, Fin)
        return value

    def set_mem(self, uid: int, name: str, g: z3.BoolRef, value: Fin | Hashable) -> None:
        if is_false(g):
            return
        new = value if isinstance(value, Fin) else Fin.const(value)
        self.frame.mem[uid][name] = Fin.ite(g, new, self.mem(uid, name))

    def error(self, condition: z3.BoolRef, message: str) -> None:
        if not is_false(condition):
            self.errors.append((condition, message))

    def new_input(self, what: str, lo: int, hi: int, g: z3.BoolRef) -> Fin:
        """A fresh choice in ``lo..hi``; 0 (or lo) where ``g`` does not hold."""
        self.counter += 1
        name = f"in:{self.counter}:{what}"
        const = z3.Int(name)
        self.inputs.append(InputSpec(name, lo, hi, const))
        if not is_true(g):
            self.constraints.append(or_(g, const == lo))
        return Fin.of_term(const, list(range(lo, hi + 1)))

    # --- observables ------------------------------------------------------------------

    def is_observed(self, uid: int) -> bool:
        return self.observed is None or uid in self.observed

    # --- the situation at the start of a pass (System._repeat_detector's key) ----------

    def snapshot(self) -> list[Fin | SymVal | z3.BoolRef]:
        f = self.frame
        items: list[Fin | SymVal | z3.BoolRef] = [f.status[uid] for uid in sorted(f.status)]
        for uid in sorted(f.mem):
            items += [v for _, v in sorted(f.mem[uid].items()) if isinstance(v, Fin)]
        items += [f.vals[key] for key in sorted(f.vals)]
        items.append(f.wake)
        items += [f.runs[uid] for uid in sorted(f.runs)]
        for uid in sorted(f.ret):
            items += [f.ret[uid], f.ticked[uid], f.started[uid], f.halted[uid], f.succeeded[uid], f.skipped[uid]]
        items += [f.violations[uid] for uid in sorted(f.violations)]
        return items

    @staticmethod
    def same(a: list[Fin | SymVal | z3.BoolRef], b: list[Fin | SymVal | z3.BoolRef]) -> z3.BoolRef:
        parts: list[z3.BoolRef] = []
        for x, y in zip(a, b, strict=True):
            if isinstance(x, Fin) and isinstance(y, Fin):
                parts.append(or_(*[and_(c, y.is_(v)) for v, c in x.cases]))
            elif isinstance(x, z3.BoolRef) and isinstance(y, z3.BoolRef):
                parts.append(TRUE if x.get_id() == y.get_id() else x == y)
            else:
                tx, ty = to_term(x), to_term(y)  # type: ignore[arg-type]
                parts.append(TRUE if tx.get_id() == ty.get_id() else tx == ty)
        return and_(*parts)

    # --- expressions ------------------------------------------------------------------

    def script_context(self, node: Node) -> ScriptContext:
        return ScriptContext(self, node.scope)

    def run_script(self, node: Node, program: Program, g: z3.BoolRef, what: str) -> SymVal:
        if is_false(g):
            return SBool(FALSE)
        translator = Translator(self.script_context(node), f"{what} of {node.name} ({node.location})")
        return translator.run(program.statements, g)

    def script_condition(self, node: Node, program: Program, g: z3.BoolRef, what: str) -> z3.BoolRef:
        if is_false(g):
            return FALSE
        translator = Translator(self.script_context(node), f"{what} of {node.name} ({node.location})")
        return translator.condition(program.statements, g)

    def contract_translator(self, where: str) -> Translator:
        return Translator(WorldContext(self), where)

    def apply_assignments(self, assignments: tuple[Assignment, ...], g: z3.BoolRef, where: str) -> None:
        """Effects and environment updates, in order (System._assign: values coerced to the
        variable's domain, anything else an error)."""
        if is_false(g):
            return
        translator = self.contract_translator(where)
        for assignment in assignments:
            variable = self.variables.get(assignment.target)
            if variable is None:
                raise Unsupported(f"the effect on '{assignment.target}' in {where}, which is not a world variable "
                                  f"({assignment.location})")
            value = translator.value(assignment.value, g)
            stored = self.coerce(variable, value, g, f"'{assignment.target}' in {where} ({assignment.location})")
            self.write_var(variable.name, stored, g)

    def coerce(self, variable: Variable, value: SymVal, g: z3.BoolRef, what: str) -> SymVal:
        """System._coerce: the domain's value equal to ``value``; elsewhere an error (the old value kept)."""
        domain = variable.domain
        old = self.frame.vals[variable.name]
        outside = f"a value outside {domain} for {what}"

        def texts(f: Callable[[str], object | None]) -> list[tuple[object | None, z3.BoolRef]]:
            if isinstance(value, SStr):
                return [(f(value.text), TRUE)]
            assert isinstance(value, SEnum)
            return [(f(name), value.t == i) for i, name in enumerate(value.names)]

        if domain.kind is Kind.BOOL:
            if isinstance(value, SBool):
                return value
            if isinstance(value, SNum):
                self.error(and_(g, value.t != 0, value.t != 1), outside)
                return SBool(value.t == 1)
            cases = texts(lambda t: {"true": True, "false": False}.get(t))
            self.error(or_(*[and_(g, c) for v, c in cases if v is None]), outside)
            return SBool(or_(*[c for v, c in cases if v is True]))
        if domain.kind is Kind.INT:
            if isinstance(value, SNum):
                inside = and_(value.t >= domain.min, value.t <= domain.max)
                self.error(and_(g, not_(inside)), outside)
                assert isinstance(old, SNum)
                return SNum(ite_int(inside, value.t, old.t))
            if isinstance(value, SBool):
                self.error(g, outside)
                return old
            cases = texts(lambda t: _parse_int(t, domain))
            self.error(or_(*[and_(g, c) for v, c in cases if v is None]), outside)
            assert isinstance(old, SNum)
            term = old.t
            for v, c in cases:
                if v is not None:
                    term = ite_int(c, z3.IntVal(int(v)), term)  # type: ignore[call-overload]
            return SNum(term)
        names = domain.names
        if isinstance(value, (SNum, SBool)):
            self.error(g, outside)
            return old
        cases = texts(lambda t: names.index(t) if t in names else None)
        self.error(or_(*[and_(g, c) for v, c in cases if v is None]), outside)
        assert isinstance(old, SEnum)
        term = old.t
        for v, c in cases:
            if v is not None:
                term = ite_int(c, z3.IntVal(int(v)), term)  # type: ignore[call-overload]
        return SEnum(names, term)

    def write_var(self, key: str, value: SymVal, g: z3.BoolRef) -> None:
        if is_false(g):
            return
        self.frame.vals[key] = merge(g, value, self.frame.vals[key])

    # --- execute / halt (Runner) --------------------------------------------------------

    def execute(self, node: Node, g: z3.BoolRef) -> Fin:
        if is_false(g):
            return Fin.const(IDLE)
        budget.check()
        uid = node.uid
        f = self.frame
        if self.is_observed(uid) and not node.scripts:  # _execute_scripted: a pre-condition may decide
            f.ticked[uid] = or_(f.ticked[uid], g)
            f.started[uid] = or_(f.started[uid], and_(g, self.st(uid).is_(IDLE)))
        if node.scripts:
            result = self._execute_scripted(node, g)
        else:
            result = self.tick(node, g)
            self.store_status(uid, g, result)
        if node.id in DECORATORS:
            child = node.children[0].uid
            self.set_status(child, and_(g, self.st(child).in_((SUCCESS, FAILURE))), IDLE)
        if self.is_observed(uid):
            f.ret[uid] = Fin.ite(g, result, f.ret[uid])
            f.succeeded[uid] = or_(f.succeeded[uid], and_(g, result.is_(SUCCESS)))
            f.skipped[uid] = or_(f.skipped[uid], and_(g, result.is_(SKIPPED)))
        return result

    def _execute_scripted(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        current = self.st(uid)
        pres = {s.attribute: s.program for s in node.scripts}
        decided: dict[int, z3.BoolRef] = {FAILURE: FALSE, SUCCESS: FALSE, SKIPPED: FALSE}
        open_ = and_(g, current.is_(IDLE))
        for attribute, status in (("_failureIf", FAILURE), ("_successIf", SUCCESS), ("_skipIf", SKIPPED),
                                  ("_while", None)):
            program = pres.get(attribute)
            if program is None:
                continue
            holds = self.script_condition(node, program, open_, attribute)
            if status is None:
                decided[SKIPPED] = or_(decided[SKIPPED], and_(open_, not_(holds)))
                open_ = and_(open_, holds)
            else:
                decided[status] = or_(decided[status], and_(open_, holds))
                open_ = and_(open_, not_(holds))
        while_program = pres.get("_while")
        if while_program is not None:
            running = and_(g, current.is_(RUNNING))
            holds = self.script_condition(node, while_program, running, "_while")
            stop = and_(running, not_(holds))
            self.halt_node(node, stop)
            decided[SKIPPED] = or_(decided[SKIPPED], stop)
        any_decided = or_(*decided.values())
        own = and_(g, not_(any_decided))  # the node's own tick runs
        if self.is_observed(uid):
            f = self.frame
            f.ticked[uid] = or_(f.ticked[uid], own)
            f.started[uid] = or_(f.started[uid], and_(own, current.is_(IDLE)))
        ticked = self.tick(node, own)
        result = Fin([(status, condition) for status, condition in decided.items()]
                     + [(v, and_(not_(any_decided), c)) for v, c in ticked.cases])
        success, failure = and_(g, result.is_(SUCCESS)), and_(g, result.is_(FAILURE))
        if "_onSuccess" in pres:
            self.run_script(node, pres["_onSuccess"], success, "_onSuccess")
        if "_onFailure" in pres:
            self.run_script(node, pres["_onFailure"], failure, "_onFailure")
        if "_post" in pres:
            self.run_script(node, pres["_post"], or_(success, failure), "_post")
        self.store_status(uid, g, result)
        return result

    def halt_node(self, node: Node, g: z3.BoolRef) -> None:
        if is_false(g):
            return
        budget.check()
        uid = node.uid
        if self.is_observed(uid):
            self.frame.halted[uid] = or_(self.frame.halted[uid], and_(g, self.st(uid).is_(RUNNING)))
        self.halt(node, g)
        program = node.script("_onHalted")
        if program is not None:
            self.run_script(node, program, g, "_onHalted")

    def halt_child(self, node: Node, index: int, g: z3.BoolRef) -> None:
        if is_false(g):
            return
        child = node.children[index]
        self.halt_node(child, and_(g, self.st(child.uid).is_(RUNNING)))
        self.set_status(child.uid, g, IDLE)

    def reset_children(self, node: Node, g: z3.BoolRef) -> None:
        for index in range(len(node.children)):
            self.halt_child(node, index, g)

    # Return points of one node's tick are disjoint paths: their child resets are merged
    # into one halt per child (in child order, as reset_children does), done before the
    # node's tick returns. On each path the writes happen in the runtime's order.

    @staticmethod
    def defer_reset(node: Node, pending: dict[int, list[z3.BoolRef]], g: z3.BoolRef,
                    children: range | None = None) -> None:
        if is_false(g):
            return
        for index in (children if children is not None else range(len(node.children))):
            pending.setdefault(index, []).append(g)

    def flush(self, node: Node, pending: dict[int, list[z3.BoolRef]]) -> None:
        for index in sorted(pending):
            self.halt_child(node, index, or_(*pending[index]))
        pending.clear()

    def halt(self, node: Node, g: z3.BoolRef) -> None:
        kind, uid = node.id, node.uid
        if node.external:
            self._halt_leaf(node, g)
            return
        if kind in SEQUENCES:
            if not SEQUENCES[kind][3]:
                self.set_mem(uid, "idx", g, 0)
                self.set_mem(uid, "skipped", g, 0)
        elif kind == "Parallel":
            self._clear_parallel(node, g, True)
        elif kind == "ParallelAll":
            self._clear_parallel(node, g, False)
        elif kind == "IfThenElse":
            self.set_mem(uid, "branch", g, 0)
        elif kind in CONTROLS and kind.startswith("Switch"):
            self.set_mem(uid, "running", g, -1)
        elif kind == "TryCatch":
            self._halt_try_catch(node, g)
        elif kind in ("Repeat", "RetryUntilSuccessful"):
            self.set_mem(uid, "count", g, 0)
        elif kind in ("Timeout", "Delay"):
            for name in ("started", "flag", "armed"):
                self.set_mem(uid, name, g, False)
            self.set_mem(uid, "rem", g, 0)
        elif kind == "Sleep":
            self.set_mem(uid, "armed", g, False)
            self.set_mem(uid, "rem", g, 0)
            self.set_status(uid, g, IDLE)
            return
        self.reset_children(node, g)
        self.set_status(uid, g, IDLE)

    # --- tick dispatch ------------------------------------------------------------------

    def tick(self, node: Node, g: z3.BoolRef) -> Fin:
        if is_false(g):
            return Fin.const(IDLE)
        if node.external:
            return self._leaf(node, g)
        kind = node.id
        if kind in SEQUENCES:
            return self._sequence(node, g)
        if kind in REACTIVE:
            return self._reactive(node, g)
        if kind == "Parallel":
            return self._parallel(node, g)
        if kind == "ParallelAll":
            return self._parallel_all(node, g)
        if kind == "IfThenElse":
            return self._if_then_else(node, g)
        if kind == "WhileDoElse":
            return self._while_do_else(node, g)
        if kind in CONTROLS and kind.startswith("Switch"):
            return self._switch(node, g)
        if kind == "TryCatch":
            return self._try_catch(node, g)
        if kind == "Inverter":
            return self._inverter(node, g)
        if kind in ("ForceSuccess", "ForceFailure"):
            return self._force(node, g, SUCCESS if kind == "ForceSuccess" else FAILURE)
        if kind == "Repeat":
            return self._repeat(node, g)
        if kind == "RetryUntilSuccessful":
            return self._retry(node, g)
        if kind == "KeepRunningUntilFailure":
            return self._keep_running(node, g)
        if kind == "RunOnce":
            return self._run_once(node, g)
        if kind == "Precondition":
            return self._precondition(node, g)
        if kind.startswith("BlackboardCheck"):
            return self._blackboard_check(node, g)
        if kind == "SubTree":
            return self._subtree(node, g)
        if kind == "Timeout":
            return self._timeout(node, g)
        if kind == "Delay":
            return self._delay(node, g)
        if kind == "Sleep":
            return self._sleep(node, g)
        if kind == "AlwaysSuccess":
            return Fin.const(SUCCESS)
        if kind == "AlwaysFailure":
            return Fin.const(FAILURE)
        if kind in ("Script", "ScriptCondition"):
            return self._script(node, g)
        if kind == "SetBlackboard":
            return self._set_blackboard(node, g)
        if kind == "UnsetBlackboard":
            raise self._fail("UnsetBlackboard (removing an entry)", node)
        raise self._fail(f"the node type '{kind}'", node)

    # --- control nodes ------------------------------------------------------------------

    def _sequence(self, node: Node, g: z3.BoolRef) -> Fin:
        advance, stop, yields, keeps_index = SEQUENCES[node.id]
        uid = node.uid
        children = node.children
        count = len(children)
        index = self.mem(uid, "idx")
        skipped = Fin.ite(self.st(uid).is_(IDLE), Fin.const(0), self.mem(uid, "skipped"))
        self.set_status(uid, g, RUNNING)
        returns: list[tuple[z3.BoolRef, Fin]] = []
        pending: dict[int, list[z3.BoolRef]] = {}
        go = g
        for i, child in enumerate(children):
            at = and_(go, index.is_(i))
            if is_false(at):
                continue
            before = self.st(child.uid)
            result = self.execute(child, at)
            running = and_(at, result.is_(RUNNING))
            self.set_mem(uid, "idx", running, i)
            self.set_mem(uid, "skipped", running, skipped)
            returns.append((running, Fin.const(RUNNING)))
            advanced = and_(at, result.is_(advance))
            index = Fin.ite(advanced, Fin.const(i + 1), index)
            yielded = FALSE
            if yields and i + 1 < count:
                yielded = and_(advanced, before.is_(IDLE))
                self.set_mem(uid, "idx", yielded, i + 1)
                self.set_mem(uid, "skipped", yielded, skipped)
                self.frame.wake = or_(self.frame.wake, yielded)
                returns.append((yielded, Fin.const(RUNNING)))
            stopped = and_(at, result.is_(stop))
            if keeps_index:
                self.defer_reset(node, pending, stopped, range(i, count))
                self.set_mem(uid, "idx", stopped, i)
            else:
                self.defer_reset(node, pending, stopped)
                self.set_mem(uid, "idx", stopped, 0)
            self.set_mem(uid, "skipped", stopped, skipped)
            returns.append((stopped, Fin.const(stop)))
            skip = and_(at, result.is_(SKIPPED))
            index = Fin.ite(skip, Fin.const(i + 1), index)
            skipped = Fin.ite(skip, skipped.map(lambda s: int(s) + 1), skipped)  # type: ignore[call-overload]
            go = and_(go, not_(or_(running, yielded, stopped)))
        self.defer_reset(node, pending, go)
        self.flush(node, pending)
        self.set_mem(uid, "idx", go, 0)
        self.set_mem(uid, "skipped", go, 0)
        returns.append((go, skipped.map(lambda s: SKIPPED if s == count else advance)))
        return self._returns(returns)

    def _returns(self, returns: list[tuple[z3.BoolRef, Fin]]) -> Fin:
        """The status of disjoint return points."""
        cases: list[tuple[Hashable, z3.BoolRef]] = []
        for condition, status in returns:
            if is_false(condition):
                continue
            cases += [(v, and_(condition, c)) for v, c in status.cases]
        return Fin(cases) if cases else Fin.const(IDLE)

    def _reactive(self, node: Node, g: z3.BoolRef) -> Fin:
        advance, stop = REACTIVE[node.id]
        self.set_status(node.uid, g, RUNNING)
        children = node.children
        returns: list[tuple[z3.BoolRef, Fin]] = []
        pending: dict[int, list[z3.BoolRef]] = {}
        go = g
        all_skipped = TRUE
        for index, child in enumerate(children):
            at = go
            result = self.execute(child, at)
            all_skipped = and_(all_skipped, result.is_(SKIPPED))
            running = and_(at, result.is_(RUNNING))
            self.defer_reset(node, pending, running, range(0, index))
            self.defer_reset(node, pending, running, range(index + 1, len(children)))
            returns.append((running, Fin.const(RUNNING)))
            stopped = and_(at, result.is_(stop))
            self.defer_reset(node, pending, stopped)
            returns.append((stopped, Fin.const(stop)))
            self.halt_child(node, index, and_(at, result.is_(SKIPPED)))
            go = and_(at, not_(or_(running, stopped)))
        self.defer_reset(node, pending, go)
        self.flush(node, pending)
        returns.append((go, Fin.ite(all_skipped, Fin.const(SKIPPED), Fin.const(advance))))
        return self._returns(returns)

    def _parallel_thresholds(self, node: Node, default_success: str, default_failure: str | None,
                             g: z3.BoolRef) -> tuple[int, int, int]:
        count = len(node.children)
        success_value = self.int_port(node, "success_count", default_success) if default_failure is not None else 0
        required = threshold(success_value, count)
        port = "failure_count" if default_failure is not None else "max_failures"
        max_failures = threshold(self.int_port(node, port, default_failure or default_success), count)
        if count < required or count < max_failures:
            self.error(g, f"{node.name}: a threshold is larger than its {count} children ({node.location})")
        return success_value, required, max_failures

    def _clear_parallel(self, node: Node, g: z3.BoolRef, counts_successes: bool) -> None:
        uid = node.uid
        for i in range(len(node.children)):
            self.set_mem(uid, f"done{i}", g, False)
        if counts_successes:
            self.set_mem(uid, "succ", g, 0)
        self.set_mem(uid, "fail", g, 0)

    def _parallel(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        count = len(node.children)
        success_value, required, max_failures = self._parallel_thresholds(node, "-1", "1", g)
        self.set_status(uid, g, RUNNING)
        done = [self.mem(uid, f"done{i}") for i in range(count)]
        successes, failures = self.mem(uid, "succ"), self.mem(uid, "fail")
        skipped = Fin.const(0)
        returns: list[tuple[z3.BoolRef, Fin]] = []
        pending: dict[int, list[z3.BoolRef]] = {}
        go = g
        for i, child in enumerate(node.children):
            ticked = and_(go, done[i].is_(False))
            result = self.execute(child, ticked)
            skip = and_(ticked, result.is_(SKIPPED))
            skipped = Fin.ite(skip, skipped.map(lambda s: int(s) + 1), skipped)  # type: ignore[call-overload]
            success = and_(ticked, result.is_(SUCCESS))
            failure = and_(ticked, result.is_(FAILURE))
            done[i] = Fin.ite(or_(success, failure), Fin.const(True), done[i])
            successes = Fin.ite(success, successes.map(lambda s: int(s) + 1), successes)  # type: ignore[call-overload]
            failures = Fin.ite(failure, failures.map(lambda s: int(s) + 1), failures)  # type: ignore[call-overload]
            enough = successes.in_([v for v in range(count + 1) if v >= required])
            if success_value < 0:
                total = Fin.combine(lambda a, b: int(a) + int(b), successes, skipped)  # type: ignore[call-overload]
                enough = or_(enough, total.in_([v for v in range(2 * count + 1) if v >= required]))
            succeeded = and_(go, enough)
            self._clear_parallel(node, succeeded, True)
            self.defer_reset(node, pending, succeeded)
            returns.append((succeeded, Fin.const(SUCCESS)))
            hopeless = failures.in_([v for v in range(count + 1) if count - v < required or v == max_failures])
            failed = and_(go, not_(enough), hopeless)
            self._clear_parallel(node, failed, True)
            self.defer_reset(node, pending, failed)
            returns.append((failed, Fin.const(FAILURE)))
            go = and_(go, not_(succeeded), not_(failed))
        self.flush(node, pending)
        for i in range(count):
            self.set_mem(uid, f"done{i}", go, done[i])
        self.set_mem(uid, "succ", go, successes)
        self.set_mem(uid, "fail", go, failures)
        returns.append((go, skipped.map(lambda s: SKIPPED if s == count else RUNNING)))
        return self._returns(returns)

    def _parallel_all(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        count = len(node.children)
        max_failures = threshold(self.int_port(node, "max_failures", "1"), count)
        if count < max_failures:
            self.error(g, f"{node.name}: max_failures is larger than its {count} children ({node.location})")
        self.set_status(uid, g, RUNNING)
        done = [self.mem(uid, f"done{i}") for i in range(count)]
        failures = self.mem(uid, "fail")
        skipped = Fin.const(0)
        for i, child in enumerate(node.children):
            ticked = and_(g, done[i].is_(False))
            result = self.execute(child, ticked)
            success = and_(ticked, result.is_(SUCCESS))
            failure = and_(ticked, result.is_(FAILURE))
            done[i] = Fin.ite(or_(success, failure), Fin.const(True), done[i])
            failures = Fin.ite(failure, failures.map(lambda s: int(s) + 1), failures)  # type: ignore[call-overload]
            skip = and_(ticked, result.is_(SKIPPED))
            skipped = Fin.ite(skip, skipped.map(lambda s: int(s) + 1), skipped)  # type: ignore[call-overload]
        completed = Fin.const(0)
        for flag in done:
            completed = Fin.combine(lambda a, b: int(a) + (1 if b else 0), completed, flag)  # type: ignore[call-overload]
        all_skipped = and_(g, skipped.is_(count))
        total = Fin.combine(lambda a, b: int(a) + int(b), skipped, completed)  # type: ignore[call-overload]
        finished = and_(g, not_(all_skipped), total.in_([v for v in range(2 * count + 1) if v >= count]))
        self.reset_children(node, finished)
        self._clear_parallel(node, finished, False)
        keep = and_(g, not_(finished))
        for i in range(count):
            self.set_mem(uid, f"done{i}", keep, done[i])
        self.set_mem(uid, "fail", keep, failures)
        verdict = failures.map(lambda f: FAILURE if int(f) >= max_failures else SUCCESS)  # type: ignore[call-overload]
        return self._returns([(all_skipped, Fin.const(SKIPPED)), (finished, verdict),
                              (and_(g, not_(all_skipped), not_(finished)), Fin.const(RUNNING))])

    def _if_then_else(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        three = len(node.children) >= 3
        self.set_status(uid, g, RUNNING)
        branch = self.mem(uid, "branch")
        choosing = and_(g, branch.is_(0))
        condition = self.execute(node.children[0], choosing)
        returns: list[tuple[z3.BoolRef, Fin]] = [(and_(choosing, condition.is_(RUNNING)), Fin.const(RUNNING))]
        branch = Fin.ite(and_(choosing, condition.is_(SUCCESS)), Fin.const(1), branch)
        failed = and_(choosing, condition.is_(FAILURE))
        if three:
            branch = Fin.ite(failed, Fin.const(2), branch)
        else:
            returns.append((failed, Fin.const(FAILURE)))
        bad = and_(choosing, condition.in_((SKIPPED, IDLE)))
        self.error(bad, f"the condition of {node.name} returned SKIPPED ({node.location})")
        go = and_(g, not_(or_(and_(choosing, condition.in_((RUNNING, SKIPPED, IDLE))),
                                FALSE if three else failed)))
        pending: dict[int, list[z3.BoolRef]] = {}
        for b in (1, 2) if three else (1,):
            at = and_(go, branch.is_(b))
            result = self.execute(node.children[b], at)
            running = and_(at, result.is_(RUNNING))
            self.set_mem(uid, "branch", running, b)
            returns.append((running, Fin.const(RUNNING)))
            finished = and_(at, not_(result.is_(RUNNING)))
            self.defer_reset(node, pending, finished)
            self.set_mem(uid, "branch", finished, 0)
            returns.append((finished, result))
        self.flush(node, pending)
        return self._returns(returns)

    def _while_do_else(self, node: Node, g: z3.BoolRef) -> Fin:
        three = len(node.children) == 3
        self.set_status(node.uid, g, RUNNING)
        condition = self.execute(node.children[0], g)
        returns: list[tuple[z3.BoolRef, Fin]] = [(and_(g, condition.is_(RUNNING)), Fin.const(RUNNING))]
        on_success = and_(g, condition.is_(SUCCESS))
        if three:
            self.halt_child(node, 2, on_success)
        do = self.execute(node.children[1], on_success)
        on_failure = and_(g, condition.is_(FAILURE))
        if three:
            self.halt_child(node, 1, on_failure)
            otherwise = self.execute(node.children[2], on_failure)
        else:
            otherwise = Fin.const(FAILURE)
        self.error(and_(g, condition.in_((SKIPPED, IDLE))),
                   f"the condition of {node.name} returned SKIPPED ({node.location})")
        result = self._returns([(on_success, do), (on_failure, otherwise)])
        decided = or_(on_success, on_failure)
        running = and_(decided, result.is_(RUNNING))
        returns.append((running, Fin.const(RUNNING)))
        finished = and_(decided, not_(result.is_(RUNNING)))
        self.reset_children(node, finished)
        returns.append((finished, result))
        return self._returns(returns)

    def port_values(self, node: Node, port: str) -> list[tuple[object, z3.BoolRef]]:
        """The port's possible values as the runtime holds them, with their conditions."""
        value = node.port(port)
        if value is None:
            return [(None, TRUE)]
        if value.kind is PortKind.LITERAL:
            return [(value.text, TRUE)]
        assert value.key is not None
        key = self.resolver.resolve(node.scope, "@" + value.key if value.kind is PortKind.ROOT_ENTRY else value.key)
        variable = self.variables.get(key)
        if variable is None or not variable.blackboard:
            raise self._fail(f"the port '{port}' reads the entry '{value.text}', which is not a typed blackboard "
                             "entry of the world", node)
        domain = variable.domain
        if len(domain.values()) > 4096:
            raise self._fail(f"the port '{port}' reads an entry with {len(domain.values())} values", node)
        current = self.frame.vals[key]
        out: list[tuple[object, z3.BoolRef]] = []
        for v in domain.values():
            if isinstance(current, SBool):
                condition = current.t if v else not_(current.t)
            elif isinstance(current, SEnum):
                condition = current.t == domain.names.index(str(v))
            else:
                assert isinstance(current, SNum)
                condition = current.t == v
            out.append((v, condition))
        return out

    def _switch(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        cases_count = len(node.children) - 1
        variable = self.port_values(node, "variable")
        case_values = [self.port_values(node, f"case_{i}") for i in range(1, len(node.children))]
        match_cases: list[tuple[Hashable, z3.BoolRef]] = []
        for v, cv in variable:
            for case in case_values:
                if len(case) != 1:
                    raise self._fail("a Switch case read from the blackboard", node)
            match = cases_count
            if v is not None:
                for index, case in enumerate(case_values):
                    text = case[0][0]
                    if text is not None and _cases_equal(v, text, self.enums):  # type: ignore[arg-type]
                        match = index
                        break
            match_cases.append((match, cv))
        matched = Fin(match_cases)
        running = self.mem(uid, "running")
        for j in range(cases_count + 1):
            self.halt_child(node, j, and_(g, running.is_(j), not_(matched.is_(j))))
        self.set_status(uid, g, RUNNING)
        results = []
        for j, child in enumerate(node.children):
            at = and_(g, matched.is_(j))
            results.append((at, self.execute(child, at)))
        result = self._returns(results)
        self.set_mem(uid, "running", and_(g, result.is_(SKIPPED)), -1)
        self.set_mem(uid, "running", and_(g, result.is_(RUNNING)), matched)
        finished = and_(g, result.in_((SUCCESS, FAILURE)))
        self.reset_children(node, finished)
        self.set_mem(uid, "running", finished, -1)
        return result

    def _try_catch(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        idle = self.st(uid).is_(IDLE)
        index = self.mem(uid, "idx")
        skipped = Fin.ite(idle, Fin.const(0), self.mem(uid, "skipped"))
        in_catch = Fin.ite(idle, Fin.const(False), self.mem(uid, "in_catch"))
        self.set_status(uid, g, RUNNING)
        tries = len(node.children) - 1
        returns: list[tuple[z3.BoolRef, Fin]] = []
        failures: dict[int, list[z3.BoolRef]] = {}
        pending: dict[int, list[z3.BoolRef]] = {}
        go = and_(g, in_catch.is_(False))
        for i in range(tries):
            at = and_(go, index.is_(i))
            if is_false(at):
                continue
            result = self.execute(node.children[i], at)
            running = and_(at, result.is_(RUNNING))
            self.set_mem(uid, "idx", running, i)
            self.set_mem(uid, "skipped", running, skipped)
            self.set_mem(uid, "in_catch", running, False)
            returns.append((running, Fin.const(RUNNING)))
            failed = and_(at, result.is_(FAILURE))
            self.defer_reset(node, failures, failed)
            index = Fin.ite(failed, Fin.const(0), index)
            in_catch = Fin.ite(failed, Fin.const(True), in_catch)
            self.error(and_(at, result.is_(IDLE)), f"a child of {node.name} returned IDLE ({node.location})")
            skip = and_(at, result.is_(SKIPPED))
            skipped = Fin.ite(skip, skipped.map(lambda s: int(s) + 1), skipped)  # type: ignore[call-overload]
            index = Fin.ite(and_(at, result.in_((SKIPPED, SUCCESS))), Fin.const(i + 1), index)
            go = and_(go, not_(or_(running, failed)))
        self.flush(node, failures)
        self.defer_reset(node, pending, go)
        self.set_mem(uid, "idx", go, 0)
        self.set_mem(uid, "skipped", go, 0)
        self.set_mem(uid, "in_catch", go, False)
        returns.append((go, skipped.map(lambda s: SKIPPED if s == tries else SUCCESS)))
        catching = and_(g, in_catch.is_(True))
        result = self.execute(node.children[-1], catching)
        running = and_(catching, result.is_(RUNNING))
        self.set_mem(uid, "idx", running, 0)
        self.set_mem(uid, "skipped", running, skipped)
        self.set_mem(uid, "in_catch", running, True)
        returns.append((running, Fin.const(RUNNING)))
        finished = and_(catching, not_(result.is_(RUNNING)))
        self.defer_reset(node, pending, finished)
        self.flush(node, pending)
        self.set_mem(uid, "idx", finished, 0)
        self.set_mem(uid, "skipped", finished, skipped)
        self.set_mem(uid, "in_catch", finished, False)
        returns.append((finished, Fin.const(FAILURE)))
        return self._returns(returns)

    def _halt_try_catch(self, node: Node, g: z3.BoolRef) -> None:
        uid = node.uid
        if self.bool_port(node, "catch_on_halt", "false"):
            catch = and_(g, self.mem(uid, "in_catch").is_(False), self.st(uid).in_((RUNNING, SUCCESS, FAILURE)))
            for i in range(len(node.children) - 1):
                self.halt_child(node, i, catch)
            result = self.execute(node.children[-1], catch)
            self.halt_child(node, len(node.children) - 1, and_(catch, result.is_(RUNNING)))
        self.set_mem(uid, "idx", g, 0)
        self.set_mem(uid, "skipped", g, 0)
        self.set_mem(uid, "in_catch", g, False)

    # --- decorators -----------------------------------------------------------------------

    def _reset_child(self, node: Node, g: z3.BoolRef) -> None:
        self.halt_child(node, 0, g)

    def _inverter(self, node: Node, g: z3.BoolRef) -> Fin:
        self.set_status(node.uid, g, RUNNING)
        result = self.execute(node.children[0], g)
        self._reset_child(node, and_(g, result.in_((SUCCESS, FAILURE))))
        self.error(and_(g, result.is_(IDLE)), f"the child of {node.name} returned IDLE ({node.location})")
        return result.map(lambda s: FAILURE if s == SUCCESS else SUCCESS if s == FAILURE else s)

    def _force(self, node: Node, g: z3.BoolRef, forced: int) -> Fin:
        self.set_status(node.uid, g, RUNNING)
        result = self.execute(node.children[0], g)
        self._reset_child(node, and_(g, result.in_((SUCCESS, FAILURE))))
        return result.map(lambda s: forced if s in (SUCCESS, FAILURE) else s)

    def _loop(self, node: Node, g: z3.BoolRef, limit: int, counted: int) -> Fin:
        """Repeat (``counted`` = SUCCESS) and RetryUntilSuccessful (FAILURE)."""
        uid = node.uid
        child = node.children[0]
        other = FAILURE if counted == SUCCESS else SUCCESS
        tracked = limit > 0
        count = self.mem(uid, "count") if tracked else Fin.const(0)

        def more(value: Hashable) -> bool:
            return int(value) < limit or limit == -1  # type: ignore[call-overload]

        self.set_status(uid, g, RUNNING)
        returns: list[tuple[z3.BoolRef, Fin]] = []
        exits = and_(g, not_(count.in_([v for v in count.values() if more(v)])))
        go = and_(g, not_(exits))
        for iteration in range(2):
            if is_false(go):
                break
            before = self.st(child.uid) if iteration == 0 else Fin.const(IDLE)
            result = self.execute(child, go)
            hit = and_(go, result.is_(counted))
            if tracked:
                count = Fin.ite(hit, count.map(lambda c: int(c) + 1), count)  # type: ignore[call-overload]
            loop = count.in_([v for v in count.values() if more(v)]) if tracked else TRUE
            if counted == SUCCESS:
                self._reset_child(node, hit)
            else:
                self._reset_child(node, hit)
            yielded = and_(hit, before.is_(IDLE), loop)
            if tracked:
                self.set_mem(uid, "count", yielded, count)
            self.frame.wake = or_(self.frame.wake, yielded)
            returns.append((yielded, Fin.const(RUNNING)))
            exits = or_(exits, and_(hit, not_(loop)))
            ended = and_(go, result.is_(other))
            if counted == SUCCESS:  # Repeat: FAILURE -> count 0, FAILURE
                if tracked:
                    self.set_mem(uid, "count", ended, 0)
                self._reset_child(node, ended)
                returns.append((ended, Fin.const(FAILURE)))
            else:  # Retry: SUCCESS -> count 0, SUCCESS
                if tracked:
                    self.set_mem(uid, "count", ended, 0)
                self._reset_child(node, ended)
                returns.append((ended, Fin.const(SUCCESS)))
            running = and_(go, result.is_(RUNNING))
            if tracked:
                self.set_mem(uid, "count", running, count)
            returns.append((running, Fin.const(RUNNING)))
            skipped = and_(go, result.is_(SKIPPED))
            if tracked:
                self.set_mem(uid, "count", skipped, count)
            if counted == FAILURE:
                self._reset_child(node, skipped)
            returns.append((skipped, Fin.const(SKIPPED)))
            self.error(and_(go, result.is_(IDLE)), f"the child of {node.name} returned IDLE ({node.location})")
            go = and_(hit, not_(yielded), loop)
        # Two iterations suffice: the second starts from IDLE, so it yields or leaves the loop.
        if tracked:
            self.set_mem(uid, "count", exits, 0)
        returns.append((exits, Fin.const(SUCCESS if counted == SUCCESS else FAILURE)))
        return self._returns(returns)

    def _repeat(self, node: Node, g: z3.BoolRef) -> Fin:
        return self._loop(node, g, self.int_port(node, "num_cycles"), SUCCESS)

    def _retry(self, node: Node, g: z3.BoolRef) -> Fin:
        return self._loop(node, g, self.int_port(node, "num_attempts"), FAILURE)

    def _keep_running(self, node: Node, g: z3.BoolRef) -> Fin:
        self.set_status(node.uid, g, RUNNING)
        result = self.execute(node.children[0], g)
        self._reset_child(node, and_(g, result.in_((SUCCESS, FAILURE))))
        return result.map(lambda s: FAILURE if s == FAILURE else RUNNING)

    def _run_once(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        then_skip = self.bool_port(node, "then_skip", "true")
        stored = self.mem(uid, "stored")
        done = and_(g, not_(stored.is_(IDLE)))
        go = and_(g, stored.is_(IDLE))
        self.set_status(uid, go, RUNNING)
        result = self.execute(node.children[0], go)
        completed = and_(go, result.in_((SUCCESS, FAILURE)))
        self.set_mem(uid, "stored", completed, result)
        self._reset_child(node, completed)
        return self._returns([(done, Fin.const(SKIPPED) if then_skip else stored), (go, result)])

    def _precondition(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        program = self._parse_port_script(node, "if")
        otherwise_text = self.literal_port(node, "else", "FAILURE") or "FAILURE"
        otherwise = parse_status(otherwise_text)
        if otherwise is None or otherwise == IDLE:
            raise self._fail(f"'else' of {node.name} is not a status", node)
        started = self.mem(uid, "started")
        starting = and_(g, started.is_(False))
        holds = self.script_condition(node, program, starting, "if")
        self.set_mem(uid, "started", starting, Fin.of_bool(holds))
        refused = and_(starting, not_(holds))
        go = and_(g, not_(refused))
        result = self.execute(node.children[0], go)
        completed = and_(go, result.in_((SUCCESS, FAILURE)))
        self._reset_child(node, completed)
        self.set_mem(uid, "started", completed, False)
        return self._returns([(refused, Fin.const(int(otherwise))), (go, result)])

    def _parse_port_script(self, node: Node, port: str) -> Program:
        key = (node.uid, port)
        program = self.programs.get(key)
        if program is None:
            from carve.model.expr import parse_script
            text = self.literal_port(node, port, None)
            if text is None:
                raise self._fail(f"the port '{port}' is missing", node)
            program = parse_script(text, node.location)
            self.programs[key] = program
        return program

    def _blackboard_check(self, node: Node, g: z3.BoolRef) -> Fin:
        from carve.runtime.nodes.decorators import BlackboardCheckRunner
        kind = node.id.removeprefix("BlackboardCheck")
        mismatch_text = self.literal_port(node, "return_on_mismatch", "FAILURE")
        mismatch = parse_status(str(mismatch_text))
        mismatch_status = int(mismatch) if mismatch is not None else FAILURE
        equal_cases = []
        for a, ca in self.port_values(node, "value_A"):
            for b, cb in self.port_values(node, "value_B"):
                equal_cases.append((_check_equal(kind, a, b, node), and_(ca, cb)))
        equal = Fin(equal_cases).is_(True)
        del BlackboardCheckRunner
        refused = and_(g, self.st(node.uid).is_(IDLE), not_(equal))
        go = and_(g, not_(refused))
        self.set_status(node.uid, go, RUNNING)
        result = self.execute(node.children[0], go)
        self._reset_child(node, and_(go, result.in_((SUCCESS, FAILURE))))
        return self._returns([(refused, Fin.const(mismatch_status)), (go, result)])

    def _subtree(self, node: Node, g: z3.BoolRef) -> Fin:
        self.set_status(node.uid, and_(g, self.st(node.uid).is_(IDLE)), RUNNING)
        result = self.execute(node.children[0], g)
        self._reset_child(node, and_(g, result.in_((SUCCESS, FAILURE))))
        return result

    # --- timers -----------------------------------------------------------------------------

    def _timeout(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        msec = self.int_port(node, "msec")
        starting = and_(g, self.mem(uid, "started").is_(False))
        self.set_mem(uid, "started", starting, True)
        self.set_mem(uid, "flag", starting, False)
        self.set_status(uid, starting, RUNNING)
        self.set_mem(uid, "armed", starting, msec > 0)
        self.set_mem(uid, "rem", starting, self._ticks(msec))
        halted = and_(g, self.mem(uid, "flag").is_(True))
        self.set_mem(uid, "started", halted, False)
        self.set_mem(uid, "armed", halted, False)
        self.set_mem(uid, "rem", halted, 0)
        go = and_(g, not_(halted))
        result = self.execute(node.children[0], go)
        completed = and_(go, result.in_((SUCCESS, FAILURE)))
        self.set_mem(uid, "started", completed, False)
        self.set_mem(uid, "armed", completed, False)
        self.set_mem(uid, "rem", completed, 0)
        self._reset_child(node, completed)
        return self._returns([(halted, Fin.const(FAILURE)), (go, result)])

    def _delay(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        msec = max(self.int_port(node, "delay_msec"), 0)
        starting = and_(g, self.mem(uid, "started").is_(False))
        self.set_mem(uid, "started", starting, True)
        self.set_mem(uid, "flag", starting, False)
        self.set_status(uid, starting, RUNNING)
        self.set_mem(uid, "armed", starting, True)
        self.set_mem(uid, "rem", starting, self._ticks(msec))
        waiting = and_(g, self.mem(uid, "flag").is_(False))
        go = and_(g, not_(waiting))
        result = self.execute(node.children[0], go)
        completed = and_(go, result.in_((SUCCESS, FAILURE)))
        for name in ("started", "flag", "armed"):
            self.set_mem(uid, name, completed, False)
        self.set_mem(uid, "rem", completed, 0)
        self._reset_child(node, completed)
        return self._returns([(waiting, Fin.const(RUNNING)), (go, result)])

    def _sleep(self, node: Node, g: z3.BoolRef) -> Fin:
        uid = node.uid
        msec = self.int_port(node, "msec")
        idle = and_(g, self.st(uid).is_(IDLE))
        if msec <= 0:
            immediate = idle
        else:
            immediate = FALSE
            self.set_mem(uid, "armed", idle, True)
            self.set_mem(uid, "rem", idle, self._ticks(msec))
        waiting = and_(g, not_(idle))
        armed = self.mem(uid, "armed").is_(True)
        return self._returns([(immediate, Fin.const(SUCCESS)),
                              (and_(idle, not_(immediate)), Fin.const(RUNNING)),
                              (waiting, Fin.ite(armed, Fin.const(RUNNING), Fin.const(SUCCESS)))])

    def fire_timers(self, g: z3.BoolRef) -> None:
        """Engine._fire_timers: every timer whose deadline has come fires (in uid order)."""
        if is_false(g):
            return
        for node in self.timers:
            uid = node.uid
            due = and_(g, self.mem(uid, "armed").is_(True), self.mem(uid, "rem").is_(0))
            if node.id == "Timeout":
                due = and_(due, self.mem(uid, "started").is_(True))
                child_running = and_(due, self.st(node.children[0].uid).is_(RUNNING))
                self.set_mem(uid, "flag", child_running, True)
                self._reset_child(node, child_running)
                self.frame.wake = or_(self.frame.wake, child_running)
                self.set_mem(uid, "armed", due, False)
            elif node.id == "Delay":
                due = and_(due, self.mem(uid, "started").is_(True), self.mem(uid, "flag").is_(False))
                self.set_mem(uid, "flag", due, True)
                self.set_mem(uid, "armed", due, False)
                self.frame.wake = or_(self.frame.wake, due)
            else:
                self.set_mem(uid, "armed", due, False)
                self.frame.wake = or_(self.frame.wake, due)
            self.set_mem(uid, "rem", due, 0)

    # --- leaves -----------------------------------------------------------------------------

    def _script(self, node: Node, g: z3.BoolRef) -> Fin:
        program = self._parse_port_script(node, "code")
        if node.id == "ScriptCondition":
            holds = self.script_condition(node, program, g, "code")
            return Fin.ite(holds, Fin.const(SUCCESS), Fin.const(FAILURE))
        self.run_script(node, program, g, "code")
        return Fin.const(SUCCESS)

    def _set_blackboard(self, node: Node, g: z3.BoolRef) -> Fin:
        target = node.port("output_key")
        assert target is not None
        key = self.resolver.resolve(node.scope, target.key if target.key is not None else target.text.strip())
        variable = self.variables.get(key)
        if variable is None or not variable.blackboard:
            raise self._fail(f"SetBlackboard writes '{key}', which is not a typed blackboard entry of the world", node)
        value = node.port("value")
        assert value is not None
        if value.kind is PortKind.LITERAL:
            if variable.domain.kind is Kind.ENUM and value.text in variable.domain.names:
                new: SymVal = SEnum(variable.domain.names, z3.IntVal(variable.domain.names.index(value.text)))
            else:
                raise self._fail("SetBlackboard of a literal into a typed entry (BT.CPP stores the text)", node)
        else:
            assert value.key is not None
            source = self.resolver.resolve(node.scope, "@" + value.key if value.kind is PortKind.ROOT_ENTRY
                                           else value.key)
            other = self.variables.get(source)
            if other is None or not other.blackboard or other.domain != variable.domain:
                raise self._fail("SetBlackboard between entries of different declared types", node)
            new = self.frame.vals[source]
        self.write_var(key, new, g)
        return Fin.const(SUCCESS)

    def _leaf(self, node: Node, g: z3.BoolRef) -> Fin:
        """An external leaf: its answer is a choice among what its contract allows
        (System._Oracle._options), its effects applied at once."""
        uid = node.uid
        contract = self.contracts.get(uid)
        before = self.st(uid)
        if contract is None:
            values = [SUCCESS, FAILURE] if node.category is Category.CONDITION else [RUNNING, SUCCESS, FAILURE]
            choice = self.new_input(f"leaf{uid}", 0, len(values) - 1, g)
            result = choice.map(lambda i: values[int(i)])  # type: ignore[call-overload]
        else:
            where = f"the contract of {contract.leaf_id} for leaf {node.name} ({node.location})"
            translator = self.contract_translator(where)
            starting = and_(g, before.is_(IDLE))
            if contract.requires is not None and not is_false(starting):
                holds = translator.to_bool(translator.value(contract.requires, starting), starting, "'requires'")
                self.frame.violations[uid] = or_(self.frame.violations[uid], and_(starting, not_(holds)))
            if contract.kind is LeafKind.CONDITION and contract.returns is not None:
                holds = translator.to_bool(translator.value(contract.returns, g), g, "'returns'")
                result = Fin.ite(holds, Fin.const(SUCCESS), Fin.const(FAILURE))
            elif contract.kind is LeafKind.CONDITION and not contract.outcomes:
                choice = self.new_input(f"leaf{uid}", 0, 1, g)
                result = choice.map(lambda i: SUCCESS if i == 0 else FAILURE)
            else:
                result = self._action(node, contract, g, before, translator)
        self.events.append((self.pass_index, uid, g, result))
        return result

    def _action(self, node: Node, contract: Contract, g: z3.BoolRef, before: Fin, translator: Translator) -> Fin:
        uid = node.uid
        cap = self.run_caps[uid]
        count = Fin.ite(before.is_(RUNNING), self.frame.runs[uid], Fin.const(0))
        reached = count.in_([v for v in count.values() if int(v) >= contract.min_ticks])  # type: ignore[call-overload]
        possible: list[z3.BoolRef] = []
        for outcome in contract.outcomes:
            guard = TRUE if outcome.when is None else translator.to_bool(translator.value(outcome.when, g), g,
                                                                         "the 'when' of an outcome")
            possible.append(and_(reached, guard))
        can_run = FALSE
        if contract.can_run:
            can_run = TRUE if contract.max_ticks is None else count.in_(
                [v for v in count.values() if int(v) < contract.max_ticks])  # type: ignore[call-overload]
        m = len(contract.outcomes)
        anything = or_(can_run, *possible)
        # 0: RUNNING, 1..m: an outcome, m + 1: FAILURE because nothing is possible
        choice = self.new_input(f"leaf{uid}", 0, m + 1, g)
        allowed = [can_run] + possible + [not_(anything)]
        self.constraints.append(or_(not_(g), *[and_(choice.is_(k), allowed[k]) for k in range(m + 2)]))
        statuses = [RUNNING] + [SUCCESS if o.status == "SUCCESS" else FAILURE for o in contract.outcomes] + [FAILURE]
        # (the answer's conditions include what allows it: an answer that is never possible,
        # such as RUNNING of a synchronous skill, leaves no trace in the terms)
        result = Fin([(statuses[k], and_(choice.is_(k), allowed[k])) for k in range(m + 2)])
        for k, outcome in enumerate(contract.outcomes, start=1):
            self.apply_assignments(outcome.effects, and_(g, choice.is_(k)),
                                   f"an effect of {node.name} ({outcome.location})")
        running = and_(choice.is_(0), can_run)
        self.frame.runs[uid] = Fin.ite(g, Fin.ite(running, count.map(lambda c: min(int(c) + 1, cap)),  # type: ignore[call-overload]
                                                  Fin.const(0)), self.frame.runs[uid])
        return result

    def _halt_leaf(self, node: Node, g: z3.BoolRef) -> None:
        uid = node.uid
        running = and_(g, self.st(uid).is_(RUNNING))
        contract = self.contracts.get(uid)
        if contract is not None and contract.halt_effects:
            self.apply_assignments(contract.halt_effects, running, f"a halt effect of {node.name}")
        if not is_false(running):
            self.events.append((self.pass_index, uid, running, Fin.const(HALTED)))
        self.set_status(uid, g, IDLE)


def _parse_int(text: str, domain: Domain) -> int | None:
    try:
        number = int(text.strip())
    except ValueError:
        return None
    return number if domain.min <= number <= domain.max else None


def _check_equal(kind: str, a: object, b: object, node: Node) -> bool:
    from carve.runtime.machine import TickError
    try:
        if kind == "Int":
            return as_int(a, node, "value_A") == as_int(b, node, "value_B")  # type: ignore[arg-type]
        if kind == "Double":
            return float(str(a)) == float(str(b))
    except (TickError, ValueError):
        return False
    return str(a) == str(b)


@dataclass
class ScriptContext:
    """A tree script's view: the blackboard of one scope (typed entries of the world)."""

    unrolling: Unrolling
    scope: int
    uses: list[str] = field(default_factory=list)

    def _key(self, key: str) -> str:
        return self.unrolling.resolver.resolve(self.scope, key)

    def read(self, key: str) -> SymVal | None:
        storage = self._key(key)
        variable = self.unrolling.variables.get(storage)
        if variable is None or not variable.blackboard:
            return None
        return self.unrolling.frame.vals[storage]

    def domain(self, key: str) -> Domain | None:
        storage = self._key(key)
        variable = self.unrolling.variables.get(storage)
        if variable is None or not variable.blackboard:
            return None
        return variable.domain

    def write(self, key: str, value: SymVal, guard: z3.BoolRef) -> None:
        self.unrolling.write_var(self._key(key), value, guard)

    def enum_value(self, name: str) -> int | None:
        return self.unrolling.enums.get(name)

    def choice(self, count: int, guard: z3.BoolRef, what: str) -> Fin:
        raise Unsupported(f"{what}: any_of in a tree script")

    def error(self, condition: z3.BoolRef, message: str) -> None:
        self.unrolling.error(condition, message)

    def call(self, call: Call, guard: z3.BoolRef) -> SymVal | None:
        return None


@dataclass
class WorldContext:
    """A contract's view: world variables (and the typed blackboard entries) by name."""

    unrolling: Unrolling

    def read(self, key: str) -> SymVal | None:
        name = key.removeprefix("@")
        if name in self.unrolling.variables:
            return self.unrolling.frame.vals[name]
        for variable in self.unrolling.variables.values():
            if variable.domain.kind is Kind.ENUM and name in variable.domain.names:
                return SStr(name)
        return None

    def domain(self, key: str) -> Domain | None:
        variable = self.unrolling.variables.get(key.removeprefix("@"))
        return variable.domain if variable is not None else None

    def write(self, key: str, value: SymVal, guard: z3.BoolRef) -> None:
        self.unrolling.write_var(key.removeprefix("@"), value, guard)

    def enum_value(self, name: str) -> int | None:
        value = self.unrolling.enums.get(name)
        return value if value is not None else STATUS_NUMBERS.get(name)

    def choice(self, count: int, guard: z3.BoolRef, what: str) -> Fin:
        return self.unrolling.new_input("any_of", 0, count - 1, guard)

    def error(self, condition: z3.BoolRef, message: str) -> None:
        self.unrolling.error(condition, message)

    def call(self, call: Call, guard: z3.BoolRef) -> SymVal | None:
        return None



__all__ = ["Unrolling", "Frame", "STATUS_VALUES", "InputSpec", "LeafOccurrence", "from_domain"]
