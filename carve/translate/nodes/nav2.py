"""Nav2's control nodes and decorators, symbolically: PipelineSequence, RecoveryNode,
RoundRobin, RateController, SingleTrigger, GoalUpdatedController and GoalUpdater (see
:mod:`carve.runtime.nodes.nav2`, whose runners these follow statement by statement).
DistanceController and SpeedController are refused: they decide on real numbers (a
distance, a rate scaled from a speed) that no state variable here represents.

RecoveryNode and RoundRobin loop over their children within one tick. Their loops are
bounded statically, so they are unrolled over a fixed *schedule* of child slots, each
child appearing as often as a run of the loop can tick it; a path waits at the slots
of the other children until its own comes (its current index tells), so every child is
executed a number of times linear in the bound, not one per iteration and child.

RateController's clock is counted in root ticks, as the timers' (:mod:`.timers`): it keeps
the ticks since its period started (``waited``), saturated at the first count whose time
reads as a full period, which is all ``elapsed >= period`` can tell; its ``hz`` must be
a literal. GoalUpdatedController keeps the values of ``goal``/``goals`` it saw last.
Between ticks the memory of an IDLE decorator is never read (its next tick starts from
IDLE and overwrites it), so :func:`after_tick` sets it to 0 there: one state, not one per
stale value (the explicit System keeps the stale values; the tests map them alike).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, Hashable

import z3  # type: ignore[import-untyped]

from carve.model.ir import Node, PortKind
from carve.model.world import Domain, Kind
from carve.runtime.nodes.nav2 import GOAL_UPDATE, ROBOT_SPEED, ROBOT_X, ROBOT_Y
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS
from carve.translate.exprs import SBool, SEnum, SNum
from carve.translate.terms import FALSE, TRUE, Fin, and_, is_false, not_, or_

if TYPE_CHECKING:
    from carve.translate.semantics import Halt, Tick, Unrolling


def _plus_one(value: Hashable) -> Hashable:
    count: int = value  # type: ignore[assignment]
    return count + 1


def _where(value: Fin, holds: Callable[[int], bool]) -> z3.BoolRef:
    """The condition that ``value`` (an integer) satisfies ``holds``; TRUE when all its
    values do, so that a loop condition that cannot fail adds no term."""
    wanted = [v for v in value.values() if holds(int(v))]  # type: ignore[call-overload]
    return TRUE if len(wanted) == len(value.cases) else value.in_(wanted)


def _returned_idle(u: Unrolling, node: Node, child: Node, condition: z3.BoolRef) -> None:
    u.error(condition, f"{child.name} returned IDLE to {node.name} ({child.location})")


def _halt_self(u: Unrolling, node: Node, pending: dict[int, list[z3.BoolRef]], g: z3.BoolRef) -> None:
    """The runner's ``self.halt()`` on the return paths ``g`` of its tick (not haltNode:
    no _onHalted, no halt observed), after the tick's other resets were deferred to
    ``pending``: they and the children's resets are then one halt per child."""
    HALTS[node.id](u, node, g)
    u.defer_reset(node, pending, g)
    u.flush(node, pending)
    u.set_status(node.uid, g, IDLE)


def tick_pipeline_sequence(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    count = len(node.children)
    last = u.mem(uid, "idx")  # read once: the runner's `last`
    skipped = Fin.const(0)
    returns: list[tuple[z3.BoolRef, Fin]] = []
    pending: dict[int, list[z3.BoolRef]] = {}
    go = g  # the node has no status of its own while it walks (the runner sets none)
    for i, child in enumerate(node.children):
        result = u.execute(child, go)
        failed = and_(go, result.is_(FAILURE))
        u.defer_reset(node, pending, failed)
        u.set_mem(uid, "idx", failed, 0)
        returns.append((failed, Fin.const(FAILURE)))
        # a child before the last one that returned RUNNING runs on while the walk goes on
        running = and_(go, result.is_(RUNNING), _where(last, lambda v: v <= i))
        u.set_mem(uid, "idx", running, i)
        returns.append((running, Fin.const(RUNNING)))
        idle = and_(go, result.is_(IDLE))
        _returned_idle(u, node, child, idle)
        skipped = Fin.ite(and_(go, result.is_(SKIPPED)), skipped.map(_plus_one), skipped)
        go = and_(go, not_(or_(failed, running, idle)))
    u.defer_reset(node, pending, go)
    u.flush(node, pending)
    u.set_mem(uid, "idx", go, 0)
    returns.append((go, skipped.map(lambda s: SKIPPED if s == count else SUCCESS)))
    return u.join(returns)


def tick_recovery(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    """A run of the loop ticks the task at retry counts that only grow and gives up at
    ``number_of_retries``, so at most retries + 1 times, with the recovery between two of
    them; a run that resumes a RUNNING recovery ticks it first. So the slots recovery,
    (task, recovery) retries times, task hold every run."""
    uid = node.uid
    retries = u.int_port(node, "number_of_retries", "1")
    index, count = u.mem(uid, "idx"), u.mem(uid, "retried")
    u.set_status(uid, g, RUNNING)
    returns: list[tuple[z3.BoolRef, Fin]] = []
    pending: dict[int, list[z3.BoolRef]] = {}
    halted = FALSE  # the paths that end with the node's own halt
    go = g  # the paths still in the loop
    schedule = [1] + [0, 1] * retries + [0] if retries >= 0 else []
    for which in schedule:
        # the loop's condition (index < 2 always holds: the index is 0 or 1)
        past = and_(go, not_(_where(count, lambda v: v <= retries)))
        halted = or_(halted, past)
        returns.append((past, Fin.const(FAILURE)))
        go = and_(go, not_(past))
        at = and_(go, index.is_(which))
        if is_false(at):
            continue
        child = node.children[which]
        result = u.execute(child, at)
        running = and_(at, result.is_(RUNNING))
        u.set_mem(uid, "idx", running, which)
        u.set_mem(uid, "retried", running, count)
        returns.append((running, Fin.const(RUNNING)))
        idle = and_(at, result.is_(IDLE))
        _returned_idle(u, node, child, idle)
        if which == 0:
            skipped, succeeded = and_(at, result.is_(SKIPPED)), and_(at, result.is_(SUCCESS))
            failed = and_(at, result.is_(FAILURE))
            gave_up = and_(failed, not_(_where(count, lambda v: v < retries)))
            halted = or_(halted, skipped, succeeded, gave_up)
            returns += [(skipped, Fin.const(SKIPPED)), (succeeded, Fin.const(SUCCESS)), (gave_up, Fin.const(FAILURE))]
            again = and_(failed, not_(gave_up))
            # halt_child(0) of a task that has just failed: FAILURE is stored, so not RUNNING
            u.set_status(child.uid, again, IDLE)
            index = Fin.ite(again, Fin.const(1), index)
        else:
            skipped, failed = and_(at, result.is_(SKIPPED)), and_(at, result.is_(FAILURE))
            # a skipped recovery may still be RUNNING (a Sequence of skipped children): a real halt
            u.defer_reset(node, pending, skipped, range(1, 2))
            u.set_mem(uid, "idx", skipped, 0)
            u.set_mem(uid, "retried", skipped, count)
            halted = or_(halted, failed)
            returns += [(skipped, Fin.const(FAILURE)), (failed, Fin.const(FAILURE))]
            again = and_(at, result.is_(SUCCESS))
            u.set_status(child.uid, again, IDLE)  # halt_child(1) of a recovery that succeeded
            count = Fin.ite(again, count.map(_plus_one), count)
            index = Fin.ite(again, Fin.const(0), index)
        go = or_(and_(go, not_(at)), again)
    # With retries >= 0 every run returns within the schedule; with fewer the loop never starts.
    halted = or_(halted, go)
    returns.append((go, Fin.const(FAILURE)))
    _halt_self(u, node, pending, halted)
    return u.join(returns)


def tick_round_robin(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    """A run of the loop ticks at most one child per child, in turn from the current one,
    so the slots 0, 1, .., n-1, 0, .., n-2 hold every run."""
    uid = node.uid
    count = len(node.children)
    index, failed = u.mem(uid, "idx"), u.mem(uid, "failed")
    skipped = Fin.const(0)
    u.set_status(uid, g, RUNNING)
    returns: list[tuple[z3.BoolRef, Fin]] = []
    pending: dict[int, list[z3.BoolRef]] = {}
    exits = FALSE  # the paths where the loop's condition ends the loop
    go = g
    for slot in range(2 * count - 1):
        which = slot % count
        at = and_(go, index.is_(which))
        if is_false(at):
            continue
        tried = Fin.combine(lambda f, s: int(f) + int(s), failed, skipped)  # type: ignore[call-overload]
        done = and_(at, not_(_where(tried, lambda v: v < count)))
        exits = or_(exits, done)
        at = and_(at, not_(done))
        child = node.children[which]
        result = u.execute(child, at)
        running = and_(at, result.is_(RUNNING))
        u.set_mem(uid, "idx", running, which)
        u.set_mem(uid, "failed", running, failed)
        returns.append((running, Fin.const(RUNNING)))
        following = (which + 1) % count
        succeeded = and_(at, result.is_(SUCCESS))
        u.defer_reset(node, pending, succeeded)
        u.set_mem(uid, "idx", succeeded, following)
        u.set_mem(uid, "failed", succeeded, 0)
        returns.append((succeeded, Fin.const(SUCCESS)))
        failure, skip = and_(at, result.is_(FAILURE)), and_(at, result.is_(SKIPPED))
        failed = Fin.ite(failure, failed.map(_plus_one), failed)
        skipped = Fin.ite(skip, skipped.map(_plus_one), skipped)
        idle = and_(at, result.is_(IDLE))
        _returned_idle(u, node, child, idle)
        index = Fin.ite(or_(failure, skip), Fin.const(following), index)
        go = and_(go, not_(or_(done, running, succeeded, idle)))
    # what is left went round every child: failed + skipped has reached the count
    exits = or_(exits, go)
    _halt_self(u, node, pending, exits)
    # on each exit path `skipped` is the count of that path's run (later slots left it)
    returns.append((exits, skipped.map(lambda s: SKIPPED if s == count else FAILURE)))
    return u.join(returns)


#: The longest period, in root ticks, that RateController's memory counts up to.
MAX_RATE_TICKS = 4096


def rate_ticks(hz_text: str, period_ms: int) -> int | None:
    """The fewest root ticks after a period's start at which RateController's ``elapsed >=
    period`` holds, in the runner's float arithmetic (elapsed = ticks * period_ms / 1000
    [s], period = 1 / hz); None when it never holds (hz 0: an infinite period).
    ValueError for a text that is not a number, or NaN (no tick ever compares alike)."""
    hz = float(hz_text.strip())
    if math.isnan(hz):
        raise ValueError(hz_text)
    period = 1.0 / hz if hz else math.inf
    if period == math.inf:
        return None
    if period <= 0.0:  # a negative rate: every elapsed time reads as a full period
        return 0
    if period * 1000.0 / period_ms > MAX_RATE_TICKS + 1:
        return MAX_RATE_TICKS + 1
    ticks = max(math.floor(period * 1000.0 / period_ms) - 1, 0)
    while ticks * period_ms / 1000.0 < period:
        ticks += 1
    while ticks > 0 and (ticks - 1) * period_ms / 1000.0 >= period:
        ticks -= 1
    return ticks


def rate_due(u: Unrolling, node: Node) -> int | None:
    """RateController's period in root ticks (:func:`rate_ticks`), or Unsupported."""
    port = node.port("hz")
    if port is not None and port.kind is not PortKind.LITERAL:
        raise u.fail(f"RateController's rate read from the blackboard (hz=\"{port.text}\"): the symbolic engines "
                     "count its period in root ticks, which needs hz written as a number", node)
    text = "10.0" if port is None else port.text
    try:
        due = rate_ticks(text, u.period_ms)
    except ValueError:
        raise u.fail(f"RateController's hz=\"{text}\", which is not a number", node) from None
    if due is not None and due > MAX_RATE_TICKS:
        raise u.fail(f"RateController's period (hz=\"{text}\") of more than {MAX_RATE_TICKS} root ticks", node)
    return due


def tick_rate_controller(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    child = node.children[0]
    due = rate_due(u, node)
    first = and_(g, u.st(uid).is_(IDLE))  # the period starts now
    u.set_mem(uid, "waited", first, 0)
    u.set_status(uid, g, RUNNING)
    elapsed = FALSE if due is None else u.mem(uid, "waited").in_(range(due, due + 1)) if due else TRUE
    waiting = and_(g, not_(first), not_(u.st(child.uid).is_(RUNNING)), not_(elapsed))
    go = and_(g, not_(waiting))
    result = u.execute(child, go)
    _returned_idle(u, node, child, and_(go, result.is_(IDLE)))
    u.set_mem(uid, "waited", and_(go, result.is_(SUCCESS)), 0)  # a success starts the next period
    return u.join([(waiting, Fin.const(RUNNING)), (go, result)])


def tick_single_trigger(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    """The memory is kept negated (``fired``): the runner's "may still tick" starts True,
    and every field starts 0."""
    uid = node.uid
    child = node.children[0]
    pending = or_(u.st(uid).is_(IDLE), u.mem(uid, "fired").is_(False))
    u.set_status(uid, g, RUNNING)
    spent = and_(g, not_(pending))
    u.set_mem(uid, "fired", spent, True)
    go = and_(g, pending)
    result = u.execute(child, go)
    _returned_idle(u, node, child, and_(go, result.is_(IDLE)))
    u.set_mem(uid, "fired", go, result.map(lambda s: s not in (RUNNING, SKIPPED)))
    return u.join([(spent, Fin.const(FAILURE)), (go, result)])


def goal_entries(u: Unrolling, node: Node) -> list[tuple[str, str, Domain]]:
    """GoalUpdatedController's entries ``goal`` and ``goals`` that are typed blackboard
    entries of the world: (memory field, storage key, domain). Any other entry never
    changes in a run the translation represents: only typed entries are written there
    (scripts, SetBlackboard and GoalUpdater refuse others), so it stays unset, or a
    SubTree's literal, as the tree was built."""
    out = []
    for name in ("goal", "goals"):
        key = u.resolver.resolve(node.scope, name)
        variable = u.variables.get(key)
        if variable is not None and variable.blackboard:
            out.append((name, key, variable.domain))
    return out


def goal_fields(u: Unrolling, node: Node) -> list[tuple[str, str, int, int]]:
    """The memory fields of the entries of :func:`goal_entries` (0 in range: the initial value)."""
    fields = []
    for name, _, domain in goal_entries(u, node):
        if domain.kind is Kind.BOOL:
            fields.append((name, "bool", 0, 1))
        elif domain.kind is Kind.ENUM:
            fields.append((name, "int", 0, len(domain.names) - 1))
        else:
            fields.append((name, "int", min(domain.min, 0), max(domain.max, 0)))
    return fields


def _entry_cases(u: Unrolling, key: str, domain: Domain) -> list[tuple[Hashable, z3.BoolRef]]:
    """An entry's current value as its memory field holds it (a boolean, an enum name's
    index, an integer), each with its condition (as :meth:`Unrolling.port_values`)."""
    current = u.frame.vals[key]
    if isinstance(current, SBool):
        return [(True, current.t), (False, not_(current.t))]
    if isinstance(current, SNum):
        return [(v, current.t == v) for v in range(domain.min, domain.max + 1)]
    if isinstance(current, SEnum):
        return [(i, current.t == current.names.index(name) if name in current.names else FALSE)
                for i, name in enumerate(domain.names)]
    return [(i, TRUE if name == current.text else FALSE) for i, name in enumerate(domain.names)]


def tick_goal_updated_controller(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    child = node.children[0]
    changed = FALSE
    seen: list[tuple[str, Fin]] = []
    for name, key, domain in goal_entries(u, node):  # read before anything runs
        cases = _entry_cases(u, key, domain)
        before = u.mem(uid, name)
        changed = or_(changed, not_(or_(*[and_(before.is_(v), c) for v, c in cases])))
        seen.append((name, Fin(cases)))
    updated = or_(u.st(uid).is_(IDLE), changed)
    u.set_status(uid, g, RUNNING)
    for name, value in seen:
        u.set_mem(uid, name, g, value)
    waiting = and_(g, not_(updated), not_(u.st(child.uid).is_(RUNNING)))
    go = and_(g, not_(waiting))
    result = u.execute(child, go)  # returned as it is (the runner has no IDLE check)
    return u.join([(waiting, Fin.const(RUNNING)), (go, result)])


def _typed_entry(u: Unrolling, node: Node, port: str) -> str:
    """The storage key of the typed blackboard entry a GoalUpdater port is bound to."""
    value = node.port(port)
    if value is None or value.key is None or value.kind is PortKind.LITERAL:
        raise u.fail(f"GoalUpdater's {port} is not bound to a blackboard entry", node)
    key = u.resolver.resolve(node.scope, "@" + value.key if value.kind is PortKind.ROOT_ENTRY else value.key)
    variable = u.variables.get(key)
    if variable is None or not variable.blackboard:
        raise u.fail(f"GoalUpdater's {port} is the entry '{value.text}', which is not a typed blackboard entry of the "
                     "world", node)
    return key


def tick_goal_updater(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    """A typed entry is always set in the translation (UnsetBlackboard is refused), so a
    declared root entry ``goal_update`` always wins over ``input_goal``, and an
    undeclared one never does."""
    output = _typed_entry(u, node, "output_goal")
    update = u.variables.get(u.resolver.resolve(0, GOAL_UPDATE))
    source = update.name if update is not None and update.blackboard else _typed_entry(u, node, "input_goal")
    if u.variables[source].domain != u.variables[output].domain:
        # the runner stores the value as it is: another domain's value would not be that entry's
        raise u.fail(f"GoalUpdater copies '{source}' into '{output}', entries of different declared types", node)
    u.write_var(output, u.frame.vals[source], g)
    return u.execute(node.children[0], g)


def tick_distance_controller(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    raise u.fail(f"DistanceController compares the distance the robot travelled (the straight line between the "
                 f"root entries '{ROBOT_X}'/'{ROBOT_Y}' now and at its last start, a real number) with 'distance', "
                 "which no state variable of the symbolic engines represents exactly", node)


def tick_speed_controller(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    raise u.fail(f"SpeedController's period is a real number scaled from the robot's speed (the root entry "
                 f"'{ROBOT_SPEED}') and kept across ticks, which no state variable of the symbolic engines "
                 "represents exactly", node)


#: Nav2's decorators that keep memory, which :func:`after_tick` advances and clears.
_KEEPING = ("RateController", "SingleTrigger", "GoalUpdatedController")


def after_tick(u: Unrolling) -> None:
    """Between two root ticks: RateController's count of ticks moves on by one (saturated
    at its period), and the memory of an IDLE decorator is cleared (never read: see the
    module docstring)."""
    for node in u.tree.nodes:
        fields = u.layout.fields.get(node.uid)
        if node.external or node.id not in _KEEPING or fields is None:
            continue
        idle = u.st(node.uid).is_(IDLE)
        memory = u.frame.mem[node.uid]
        for name, kind, _, hi in fields:
            value = u.mem(node.uid, name)
            if node.id == "RateController":
                value = value.map(lambda w, top=hi: min(int(w) + 1, top))  # type: ignore[misc]
            memory[name] = Fin.ite(idle, Fin.const(False if kind == "bool" else 0), value)


def halt_pipeline_sequence(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "idx", g, 0)


def halt_recovery(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "idx", g, 0)
    u.set_mem(node.uid, "retried", g, 0)


def halt_round_robin(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "idx", g, 0)
    u.set_mem(node.uid, "failed", g, 0)


TICKS: dict[str, Tick] = {"PipelineSequence": tick_pipeline_sequence, "RecoveryNode": tick_recovery,
                          "RoundRobin": tick_round_robin, "RateController": tick_rate_controller,
                          "SingleTrigger": tick_single_trigger, "GoalUpdatedController": tick_goal_updated_controller,
                          "GoalUpdater": tick_goal_updater, "DistanceController": tick_distance_controller,
                          "SpeedController": tick_speed_controller}
#: Nav2's decorators (a child that completes is reset after each of their ticks).
DECORATORS = {"RateController", "SingleTrigger", "GoalUpdatedController", "GoalUpdater", "DistanceController",
              "SpeedController"}
HALTS: dict[str, Halt] = {"PipelineSequence": halt_pipeline_sequence, "RecoveryNode": halt_recovery,
                          "RoundRobin": halt_round_robin}
