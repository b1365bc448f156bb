"""Comparing the transition system with the concrete System, state by state.

:func:`encode` maps a :class:`SystemState` onto the TS's state variables (the TS keeps
the same information: statuses, node memory with timers as remaining ticks, world and
blackboard values, RUNNING counts, the wake-up flag and the last tick's observables).
:func:`ts_successors` enumerates, with blocking clauses, every next state the TS admits
from one fixed state.
"""

from __future__ import annotations

import math
import random
from typing import Any, Iterable

import z3  # type: ignore[import-untyped]

from carve.check.system import System, SystemState
from carve.model.ir import Node, Tree
from carve.model.world import Domain, Kind
from carve.runtime.status import IDLE
from carve.translate import TransitionSystem
from carve.translate.nodes.nav2 import rate_ticks

Values = dict[str, bool | int]
SEQUENCE_IDS = {"Sequence", "SequenceWithMemory", "AsyncSequence", "Fallback", "FallbackStar", "AsyncFallback"}


def _domain_value(domain: Domain, value: object) -> bool | int:
    if domain.kind is Kind.BOOL:
        return bool(value)
    if domain.kind is Kind.ENUM:
        return domain.names.index(str(value))
    assert isinstance(value, int)
    return value


NAV2_KEEPING = {"RateController", "SingleTrigger", "GoalUpdatedController"}


def _nav2_memory(system: System, node: Node, status: int, data: Any) -> Values:
    """A Nav2 decorator's memory as the TS keeps it: cleared while the node is IDLE (the
    runner never reads it then), RateController's start as the ticks since, saturated at
    its period, SingleTrigger's flag negated, GoalUpdatedController's last goals."""
    uid = node.uid
    if node.id == "RateController":
        start, first = data
        assert not first, "RateController's first tick is never pending between ticks"
        port = node.port("hz")
        due = rate_ticks("10.0" if port is None else port.text, system.period_ms) or 0
        return {f"mem[{uid}].waited": 0 if status == IDLE else min(-(start // system.period_ms), due)}
    if node.id == "SingleTrigger":
        return {f"mem[{uid}].fired": status != IDLE and not data}
    goal, goals, updated = data
    assert not updated, "GoalUpdatedController passes every change on in the tick it sees it"
    variables = {v.name: v for v in system.bound.world.variables if v.blackboard}
    out: Values = {}
    for name, value in (("goal", goal), ("goals", goals)):
        variable = variables.get(system.engine.storage_key(name, node.scope))
        if variable is not None:
            out[f"mem[{uid}].{name}"] = (False if variable.domain.kind is Kind.BOOL else 0) if status == IDLE else \
                _domain_value(variable.domain, value)
    return out


def encode(ts: TransitionSystem, system: System, state: SystemState) -> Values:
    tree = system.tree
    period = system.period_ms
    names = {v.name for v in ts.state}
    out: Values = {}
    status = state.tree.status
    memory = state.tree.memory
    for node in tree.nodes:
        uid = node.uid
        out[f"st[{uid}]"] = status[uid]
        data: Any = memory[uid]
        kind = node.id
        if node.external:
            continue
        if kind in SEQUENCE_IDS:
            out[f"mem[{uid}].idx"], out[f"mem[{uid}].skipped"] = data
        elif kind == "Parallel":
            done, successes, failures = data
            for i in range(len(node.children)):
                out[f"mem[{uid}].done{i}"] = i in done
            out[f"mem[{uid}].succ"], out[f"mem[{uid}].fail"] = successes, failures
        elif kind == "ParallelAll":
            done, failures = data
            for i in range(len(node.children)):
                out[f"mem[{uid}].done{i}"] = i in done
            out[f"mem[{uid}].fail"] = failures
        elif kind == "IfThenElse":
            out[f"mem[{uid}].branch"] = data
        elif kind.startswith("Switch"):
            out[f"mem[{uid}].running"] = data
        elif kind == "TryCatch":
            out[f"mem[{uid}].idx"], out[f"mem[{uid}].skipped"], out[f"mem[{uid}].in_catch"] = data
        elif kind in ("Repeat", "RetryUntilSuccessful"):
            if f"mem[{uid}].count" in names:
                out[f"mem[{uid}].count"] = data
        elif kind == "RunOnce":
            out[f"mem[{uid}].stored"] = data
        elif kind == "Precondition":
            out[f"mem[{uid}].started"] = data
        elif kind in ("Timeout", "Delay"):
            started, flag, deadline = data
            out[f"mem[{uid}].started"], out[f"mem[{uid}].flag"] = started, flag
            out[f"mem[{uid}].armed"] = deadline is not None
            out[f"mem[{uid}].rem"] = 0 if deadline is None else math.ceil((deadline - state.tree.now_ms) / period)
        elif kind == "Sleep":
            out[f"mem[{uid}].armed"] = data is not None
            out[f"mem[{uid}].rem"] = 0 if data is None else math.ceil((data - state.tree.now_ms) / period)
        elif kind == "PipelineSequence":
            out[f"mem[{uid}].idx"] = data
        elif kind == "RecoveryNode":
            out[f"mem[{uid}].idx"], out[f"mem[{uid}].retried"] = data
        elif kind == "RoundRobin":
            out[f"mem[{uid}].idx"], out[f"mem[{uid}].failed"] = data
        elif kind in NAV2_KEEPING:
            out.update(_nav2_memory(system, node, status[uid], data))
    world = dict(state.world)
    board = dict(state.tree.blackboard)
    for variable in system.bound.world.variables:
        value = board[system.board_keys[variable.name]] if variable.blackboard else world[variable.name]
        out[f"w:{variable.name}"] = _domain_value(variable.domain, value)
    running = dict(state.running)
    for var in ts.state:
        if var.name.startswith("runs["):
            out[var.name] = running.get(int(var.name[5:-1]), 0)
    if "wake" in names:
        out["wake"] = state.tree.wake_up
    obs = state.observation
    for node in tree.nodes:
        uid = node.uid
        if f"obs.status[{uid}]" in names:
            out[f"obs.status[{uid}]"] = int(system.observable("status", uid, state))
            out[f"obs.ticked[{uid}]"] = uid in obs.ticked
            out[f"obs.halted[{uid}]"] = uid in obs.halted
            out[f"obs.started[{uid}]"] = uid in obs.started
            out[f"obs.succ[{uid}]"] = uid in obs.succeeded
            out[f"obs.skipped[{uid}]"] = uid in obs.skipped
    out["obs.pre"] = bool(obs.violations)
    out["err"] = False
    out["ovf"] = False
    if "tick" in names:
        out["tick"] = obs.tick
    missing = names - set(out)
    assert not missing, f"no encoding for {sorted(missing)}"
    # a status or a counter of a Sequence or a Nav2 node the translation keeps as a
    # constant (no state variable) must have that constant's value in every state the
    # System reaches
    for name, value in out.items():
        if name not in names and (name.startswith("st[") or name.endswith((".idx", ".skipped", ".retried", ".failed",
                                                                               ".waited"))):
            assert value == 0, f"the TS has no variable {name}, so it must be 0 (IDLE), but the System has {value}"
    return {name: value for name, value in out.items() if name in names}


def ts_successors(ts: TransitionSystem, values: Values, limit: int = 5000) -> tuple[set[frozenset[tuple[str, object]]],
                                                                                    bool, bool]:
    """The distinct next states from ``values`` (without fault), and whether an error /
    an overflow successor exists."""
    nxt, inp = ts.primed(), ts.input_consts()
    fixed = {name: (z3.BoolVal(value) if isinstance(value, bool) else z3.IntVal(value)) for name, value in values.items()}
    solver = z3.Solver()
    solver.add(z3.simplify(ts.trans(fixed, inp, nxt)))
    error = solver.check(nxt["err"] == True) == z3.sat  # noqa: E712
    overflow = solver.check(nxt["ovf"] == True) == z3.sat  # noqa: E712
    solver.add(nxt["err"] == False, nxt["ovf"] == False)  # noqa: E712
    found: set[frozenset[tuple[str, object]]] = set()
    while solver.check() == z3.sat:
        model = solver.model()
        state = ts.decode_state(model, nxt)
        found.add(frozenset(state.items()))
        solver.add(z3.Or([nxt[name] != value for name, value in state.items()]))
        assert len(found) < limit
    return found, error, overflow


def ts_diverges(ts: TransitionSystem, values: Values) -> bool:
    """Whether some inputs make the tick from ``values`` never return (its passes repeat)."""
    inp = ts.input_consts()
    fixed = {name: (z3.BoolVal(value) if isinstance(value, bool) else z3.IntVal(value)) for name, value in values.items()}
    solver = z3.Solver()
    solver.add(z3.simplify(ts.at(ts.divergence_formula, fixed, inp)), ts.input_domain(inp))
    return bool(solver.check() == z3.sat)


def reachable_states(system: System, rng: random.Random, walks: int = 3, depth: int = 4) -> list[SystemState]:
    """A few states on random walks from the initial states (the initial ones included)."""
    seen: list[SystemState] = []
    initial = system.initial_states()
    for state in rng.sample(initial, min(2, len(initial))):
        if state not in seen:
            seen.append(state)
    for _ in range(walks):
        state = rng.choice(initial)
        for _ in range(depth):
            successors = [after for _, after in system.successors(state) if not after.observation.diverged]
            if not successors:
                break
            state = rng.choice(successors)
            if state not in seen:
                seen.append(state)
    return seen


def frozen(values: Values) -> frozenset[tuple[str, object]]:
    return frozenset(values.items())


def describe_difference(tree: Tree, a: Iterable[frozenset[tuple[str, object]]],
                        b: Iterable[frozenset[tuple[str, object]]]) -> str:
    only_a, only_b = set(a) - set(b), set(b) - set(a)
    lines = []
    for label, states in (("only in TS", only_a), ("only in System", only_b)):
        for state in list(states)[:3]:
            lines.append(f"{label}: {sorted(state)}")
    if only_a and only_b:
        x, y = dict(next(iter(only_a))), dict(next(iter(only_b)))
        lines.append("first pair differs in: " + ", ".join(f"{k}: TS {x.get(k)} / System {y.get(k)}"
                                                          for k in sorted(set(x) | set(y)) if x.get(k) != y.get(k)))
    return "\n".join(lines)
