"""BT.CPP's tick semantics (4.10's or 3.8's, as the tree's), executed symbolically: one
root tick as terms.

Every runner of :mod:`carve.runtime.nodes` has its counterpart in the module of the same
name in :mod:`carve.translate.nodes`, written in the same order of statements; this
module holds what they share (the symbolic machine, execute and halt with their
dispatch tables, scripts, snapshots). A node is *executed under a guard*, the condition
under which the runtime would execute it at that point; every write becomes ``new =
If(guard, value, old)`` (on :class:`~carve.translate.terms.Fin` values: per value, its
condition), so later code sees exactly what the runtime would see on each path. Loops
that run over children are unrolled over the (static) children; the Repeat/Retry loop
runs its child at most twice per tick (the second time from IDLE, which either yields or
ends the loop), so it is unrolled twice. tickOnce's wake-up passes are unrolled
``passes`` times; a tick that would need another pass sets the *overflow* condition.
Under BT.CPP 3.8 the Repeat/Retry loop goes on in the same tick: it is unrolled
``loop_iterations`` times, and a loop that would go round once more sets the overflow
condition too.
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
from carve.runtime.nodes.base import as_int, port_bool
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS
from carve.translate import budget
from carve.translate.exprs import SBool, SEnum, SNum, SStr, SymVal, Translator, Unsupported, from_domain, merge, \
    to_term
from carve.translate.nodes import branching, decorators, leaves, nav2, parallel, sequences, timers
from carve.model import registry
from carve.model.semantics import Semantics
from carve.translate.nodes.sequences import REACTIVE, REACTIVE_3_8, SEQUENCES, SEQUENCES_3_8
from carve.translate.nodes.timers import TIMERS
from carve.translate.terms import FALSE, TRUE, Fin, and_, is_false, is_true, ite_int, not_, or_

STATUS_VALUES = (IDLE, RUNNING, SUCCESS, FAILURE)
DECORATORS = {"Inverter", "ForceSuccess", "ForceFailure", "Repeat", "RetryUntilSuccessful", "KeepRunningUntilFailure",
              "RunOnce", "Precondition", "BlackboardCheckInt", "BlackboardCheckDouble", "BlackboardCheckString",
              "BlackboardCheckBool", "SubTree", "Timeout", "Delay"} | nav2.DECORATORS
CONTROLS = set(SEQUENCES) | set(REACTIVE) | {"Parallel", "ParallelAll", "IfThenElse", "WhileDoElse", "TryCatch"} | {
    f"Switch{n}" for n in range(2, 7)}

#: A family's tick of one node under a guard, and the node-specific part of its halt
#: (the memory it resets; :meth:`Unrolling.halt` then halts the children and sets IDLE).
Tick = Callable[["Unrolling", Node, z3.BoolRef], Fin]
Halt = Callable[["Unrolling", Node, z3.BoolRef], None]
#: Node types whose runners the translation reproduces (external leaves aside), by family.
TICKS: dict[str, Tick] = {**sequences.TICKS, **parallel.TICKS, **branching.TICKS, **decorators.TICKS,
                          **timers.TICKS, **leaves.TICKS, **nav2.TICKS}
HALTS: dict[str, Halt] = {**sequences.HALTS, **parallel.HALTS, **branching.HALTS, **decorators.HALTS,
                          **timers.HALTS, **nav2.HALTS}
#: BT.CPP 3.8's node types: 4.10's less those 3.8 lacks, with its own ticks (the tables of
#: carve.runtime.registry).
_NOT_IN_3_8 = ("SequenceWithMemory", "AsyncSequence", "AsyncFallback", "ParallelAll", "TryCatch", "RunOnce",
               "Precondition", "Sleep", "Script", "ScriptCondition", "UnsetBlackboard")
TICKS_3_8: dict[str, Tick] = {kind: tick for kind, tick in TICKS.items() if kind not in _NOT_IN_3_8} | \
    {"SequenceWithMemory": sequences.tick_sequence} | decorators.TICKS_3_8 | timers.TICKS_3_8
HALTS_3_8: dict[str, Halt] = {kind: halt for kind, halt in HALTS.items() if kind not in _NOT_IN_3_8} | \
    {"SequenceWithMemory": sequences.halt_sequence}

Mem = dict[str, Fin | z3.ArithRef]


@dataclass
class InputSpec:
    name: str
    lo: int
    hi: int
    const: z3.ArithRef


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


#: The most values a node's or a leaf's counter may take in the translation: a counter is a
#: finite enumeration there, and a Repeat of 9,999,999 cycles or a Sleep of a day would
#: exhaust memory (and the time limit: translating is not interruptible) before any query.
MAX_COUNTER_VALUES = 1024


@dataclass(frozen=True)
class Layout:
    """Which state each node keeps (the symbolic image of ``initial_memory``)."""

    fields: Mapping[int, tuple[tuple[str, str, int, int], ...]]  # uid -> (field, kind, lo, hi)


class Unrolling:
    """Symbolic execution of the tree's tick semantics; see the module docstring."""

    def __init__(self, tree: Tree, bound: BoundModel, *, period_ms: int, observed: frozenset[int] | None,
                 loop_iterations: int = 1) -> None:
        self.tree = tree
        self.semantics = tree.semantics
        v3 = self.semantics is Semantics.BTCPP_3_8
        self.sequences = SEQUENCES_3_8 if v3 else SEQUENCES
        self.reactive = REACTIVE_3_8 if v3 else REACTIVE
        self.tick_table = TICKS_3_8 if v3 else TICKS
        self.halt_table = HALTS_3_8 if v3 else HALTS
        #: BT.CPP 3.8: the iterations of a Repeat/Retry loop unrolled within one tick
        self.loop_iterations = loop_iterations
        #: the conditions under which a loop would go round more often than unrolled, and
        #: under which it would go round forever (the tick never returns)
        self.overflows: list[z3.BoolRef] = []
        self.loop_divergences: list[z3.BoolRef] = []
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
        self._held_above: dict[int, bool] | None = None  # uid -> some ancestor may be RUNNING between ticks
        self.may_run(tree.root)
        self.layout = self._layout()
        self.timers = [n for n in tree.nodes if n.id in TIMERS and not n.external]
        self.run_caps = {uid: self._run_cap(c) for uid, c in self.contracts.items() if self._is_action_like(c)}
        for uid, contract in sorted(self.contracts.items()):
            if contract.requires is not None:
                self.frame.violations[uid] = FALSE

    # --- static structure -------------------------------------------------------------

    def fail(self, what: str, node: Node) -> Unsupported:
        return Unsupported(f"{what} ({node.name}, {node.location})")

    def literal_port(self, node: Node, name: str, default: str | None) -> str | None:
        value = node.port(name)
        if value is None:
            return default
        if value.kind is not PortKind.LITERAL:
            raise self.fail(f"the port '{name}' of {node.id} read from the blackboard ('{value.text}')", node)
        return value.text

    def int_port(self, node: Node, name: str, default: str | None = None) -> int:
        text = self.literal_port(node, name, default)
        try:
            return as_int(text, node, name)
        except CarveError as error:
            raise self.fail(f"the port '{name}' of {node.id} is not an integer: {error.message}", node) from None

    def bool_port(self, node: Node, name: str, default: str) -> bool:
        text = self.literal_port(node, name, default)
        try:
            return port_bool(text, node, name)
        except CarveError as error:
            raise self.fail(f"the port '{name}' of {node.id}: {error.message}", node) from None

    def ticks(self, msec: int) -> int:
        return max(0, math.ceil(msec / self.period_ms)) if msec > 0 else 0

    def _layout(self) -> Layout:
        fields: dict[int, tuple[tuple[str, str, int, int], ...]] = {}
        for node in self.tree.nodes:
            if node.external:
                continue
            n = len(node.children)
            kind = node.id
            f: list[tuple[str, str, int, int]] = []
            if kind in self.sequences:
                # a Sequence that cannot return RUNNING only keeps an index after a failure
                # (SequenceWithMemory); otherwise it is always 0 between ticks
                top = max(n - 1, 0) if self.may_run(node) or self.sequences[kind].keeps_index else 0
                # the count of SKIPPED children stays 0 when no child can be skipped
                skips = n if any(self.may_skip(child) for child in node.children) else 0
                f = [("idx", "int", 0, top), ("skipped", "int", 0, skips)]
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
                     ("rem", "int", 0, self.ticks(max(msec, 0)))]
            elif kind == "Sleep":
                msec = self.int_port(node, "msec")
                f = [("armed", "bool", 0, 1), ("rem", "int", 0, self.ticks(max(msec, 0)))]
            elif kind == "PipelineSequence":
                # the index of the last child that returned RUNNING
                f = [("idx", "int", 0, max([i for i, c in enumerate(node.children) if self.may_run(c)], default=0))]
            elif kind == "RecoveryNode":
                # the recovery is current only while it runs; the count is kept while a
                # child runs and after a skipped recovery
                retries = self.int_port(node, "number_of_retries", "1")
                task, recovery = node.children
                kept = self.may_run(task) or self.may_run(recovery) or self.may_skip(recovery)
                f = [("idx", "int", 0, 1 if retries >= 1 and self.may_run(recovery) else 0),
                     ("retried", "int", 0, max(retries, 0) if kept else 0)]
            elif kind == "RoundRobin":
                # the turn moves on every completion; the failures are kept only while a child runs
                f = [("idx", "int", 0, n - 1), ("failed", "int", 0, n - 1 if self.may_run(node) else 0)]
            elif kind == "RateController":
                # root ticks since the period started, up to its length
                f = [("waited", "int", 0, nav2.rate_due(self, node) or 0)]
            elif kind == "SingleTrigger":
                f = [("fired", "bool", 0, 1)]
            elif kind == "GoalUpdatedController":
                f = nav2.goal_fields(self, node)
            for name, _, lo, hi in f:
                if hi - lo + 1 > MAX_COUNTER_VALUES:
                    raise self.fail(f"{kind} keeps a count '{name}' of {hi - lo + 1} values, more than the "
                                    f"{MAX_COUNTER_VALUES} the symbolic engines encode (the explicit engine "
                                    "decides it; a longer --period-ms makes a timer count fewer ticks)", node)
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
        elif kind in self.sequences:
            result = some or (self.sequences[kind].yields and len(node.children) >= 2)
        elif kind in ("RateController", "GoalUpdatedController"):
            result = True  # they wait RUNNING, not ticking a child that completed
        elif kind in ("ParallelAll", "IfThenElse", "WhileDoElse", "TryCatch", "Inverter", "ForceSuccess",
                      "ForceFailure", "SubTree", "RunOnce", "Timeout") or kind in REACTIVE or kind in nav2.TICKS or \
                (kind.startswith("Switch") and kind in CONTROLS):
            result = some
        elif kind in ("Repeat", "RetryUntilSuccessful"):
            try:
                limit = self.int_port(node, "num_cycles" if kind == "Repeat" else "num_attempts")
            except Unsupported:
                limit = -1
            # 4.10 yields between cycles; 3.8 goes on in the same tick
            result = some or (self.semantics is Semantics.BTCPP_4_10 and (limit > 1 or limit == -1))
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
        if kind in SEQUENCES or kind in REACTIVE or kind in ("Parallel", "ParallelAll", "PipelineSequence",
                                                             "RoundRobin"):
            return all(self.may_skip(child) for child in kids)
        if kind == "RecoveryNode":  # a skipped recovery returns FAILURE
            return self.may_skip(kids[0])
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
        """The statuses a node can hold between ticks.

        A node that finishes within every tick keeps its SUCCESS or FAILURE only while an
        ancestor waits RUNNING: an ancestor that finishes resets its children. With no
        such ancestor it is IDLE between ticks, and its status is no state variable (the
        translation tests check it against the System in every state they reach)."""
        if not self.may_be_running(node):
            if node.uid == self.tree.root.uid or not self.held_above(node):
                return (IDLE,)
            return (IDLE, SUCCESS, FAILURE)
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

    def held_above(self, node: Node) -> bool:
        """Whether an ancestor of ``node`` may be RUNNING between ticks (keeping it as it finished)."""
        if self._held_above is None:
            held: dict[int, bool] = {}
            stack = [(self.tree.root, False)]
            while stack:
                parent, above = stack.pop()
                held[parent.uid] = above
                below = above or self.may_be_running(parent)
                stack.extend((child, below) for child in parent.children)
            self._held_above = held
        return self._held_above[node.uid]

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
        # a parent resets a child after the child's tick returned: a child that can never
        # stay RUNNING is not RUNNING then, and its halt would do nothing (statically
        # known, so its subtree's halts are not built at all)
        if self.may_be_running(child):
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
        if node.external:
            leaves.halt_leaf(self, node, g)
            return
        clear = self.halt_table.get(node.id)
        if clear is not None:
            clear(self, node, g)
        self.reset_children(node, g)
        self.set_status(node.uid, g, IDLE)

    # --- tick dispatch ------------------------------------------------------------------

    def tick(self, node: Node, g: z3.BoolRef) -> Fin:
        if is_false(g):
            return Fin.const(IDLE)
        if node.external:
            return leaves.tick_leaf(self, node, g)
        run = self.tick_table.get(node.id)
        if run is None:
            spec = registry.lookup(node.id, 4) or registry.lookup(node.id, 3)
            origin = f" of {spec.origin}" if spec is not None and spec.origin else ""
            raise self.fail(f"the node type '{node.id}'{origin} (no symbolic translation: the explicit engine "
                            "decides it)", node)
        return run(self, node, g)

    # --- shared by the families (carve.translate.nodes) --------------------------------

    def join(self, returns: list[tuple[z3.BoolRef, Fin]]) -> Fin:
        """The status of disjoint return points."""
        cases: list[tuple[Hashable, z3.BoolRef]] = []
        for condition, status in returns:
            if is_false(condition):
                continue
            cases += [(v, and_(condition, c)) for v, c in status.cases]
        return Fin(cases) if cases else Fin.const(IDLE)

    def reset_child(self, node: Node, g: z3.BoolRef) -> None:
        self.halt_child(node, 0, g)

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
            raise self.fail(f"the port '{port}' reads the entry '{value.text}', which is not a typed blackboard "
                            "entry of the world", node)
        domain = variable.domain
        if len(domain.values()) > 4096:
            raise self.fail(f"the port '{port}' reads an entry with {len(domain.values())} values", node)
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

    def port_script(self, node: Node, port: str) -> Program:
        key = (node.uid, port)
        program = self.programs.get(key)
        if program is None:
            from carve.model.expr import parse_script
            text = self.literal_port(node, port, None)
            if text is None:
                raise self.fail(f"the port '{port}' is missing", node)
            program = parse_script(text, node.location)
            self.programs[key] = program
        return program

    def fire_timers(self, g: z3.BoolRef) -> None:
        """Engine._fire_timers (:func:`carve.translate.nodes.timers.fire_timers`)."""
        timers.fire_timers(self, g)


def _parse_int(text: str, domain: Domain) -> int | None:
    try:
        number = int(text.strip())
    except ValueError:
        return None
    return number if domain.min <= number <= domain.max else None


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



__all__ = ["Unrolling", "Frame", "STATUS_VALUES", "InputSpec", "from_domain", "Tick", "Halt"]
