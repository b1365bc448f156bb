"""The explicit-state engine: the reference every other engine is compared with.

It builds the reachable state graph of a :class:`~carve.check.system.System` with
networkx (nodes: :class:`SystemState`, edges labelled with the :class:`Choices` of the
step), expanding states on demand so that several properties share one graph
(:func:`check_all`). Each property runs in product with its monitor
(:mod:`carve.runtime.property_monitors`):

- **safety** (``invariant never precedence resource_exclusion preconditions``, and
  ``response``/``termination`` with ``within``): breadth-first search for a state where
  the monitor is violated; the first one found gives a shortest counterexample.
  Fairness assumptions do not restrict safety properties.
- **reachable**: breadth-first search for a state satisfying the formula. Found ->
  PROVED with a shortest witness trace; the whole graph explored without it -> VIOLATED
  (no trace).
- **liveness** (``eventually``, ``response`` and ``termination`` without ``within``):
  the whole product is explored; a counterexample is a reachable loop of product states
  on which the monitor stays *pending* (for ``eventually``: the formula has never held)
  and which is *fair*. The candidates are the strongly connected components
  (``networkx.strongly_connected_components``) of the pending part that are non-trivial
  (more than one state, or a self-loop). A component is fair when it has a state
  satisfying every ``infinitely_often`` formula (Büchi) and, for every
  ``eventually_succeeds: leaf`` (Streett: ticked infinitely often -> succeeds infinitely
  often), a state where the leaf succeeded, or else no state where it is ticked: states
  ticking a leaf that never succeeds in the component are removed and the rest is
  decomposed again. A fair component gives a lasso: a shortest path to it, then a cycle
  inside it through one state of each kind required. None -> PROVED.

Limits: ``max_states`` distinct system states, ``timeout_s`` seconds per property and,
optionally, ``tick_timeout_s`` seconds to enumerate the ways one tick from one state can
go (a tick that branches exponentially would otherwise take the whole time on the
first state); reaching any gives UNKNOWN with the number of states explored and, for searches,
the number of root ticks that were checked completely (``bound``).
"""

from __future__ import annotations

import time
from collections import deque
from typing import Callable, Hashable, Iterable, Sequence

import networkx as nx  # type: ignore[import-untyped, unused-ignore]

from carve.runtime.property_monitors import Monitor, MonitorStatus, monitor_for
from carve.check.replay import make_trace, violation_detail
from carve.check.system import Choices, Observed, StateView, System, SystemState
from carve.check.tick_bound import UnboundedTick, model_tick_cap
from carve.check.verdict import CheckResult, Verdict
from carve.errors import CarveError
from carve.model.expr import Expr
from carve.model.properties import Property, PropertyKind
from carve.runtime.trace import Trace

__all__ = ["ExplicitGraph", "check_explicit", "check_all", "DEFAULT_MAX_STATES", "DEFAULT_TIMEOUT_S"]

DEFAULT_MAX_STATES = 200_000
DEFAULT_TIMEOUT_S = 60.0
ENGINE = "explicit"

Node = tuple[SystemState, Hashable]  # a product state: system state, monitor memory
_ENTRIES = 16  # loop entries tried per fair component when looking for a short lasso


class LimitReached(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


#: Expanding [s] before the search forecasts whether it can finish in time (less is noise).
FORECAST_AFTER_S = 1.0


class ExplicitGraph:
    """The reachable states of a system, expanded on demand and kept for reuse."""

    def __init__(self, system: System, max_states: int = DEFAULT_MAX_STATES,
                 tick_timeout_s: float | None = None) -> None:
        self.system = system
        self.max_states = max_states
        self.tick_timeout_s = tick_timeout_s
        self._tick_deadline: float | None = None
        self.graph: nx.DiGraph = nx.DiGraph()
        self.initial = list(dict.fromkeys(system.initial_states()))
        for state in self.initial:
            self.graph.add_node(state)
        self._successors: dict[SystemState, list[SystemState]] = {}
        self._views: dict[SystemState, StateView] = {}
        self._canonical: dict[SystemState, SystemState] = {state: state for state in self.initial}
        self.deadline: float | None = None
        self.timeout_s: float | None = None
        #: Why a search on this graph gave up (a state or time limit), once one did.
        self.gave_up: str | None = None
        #: Seconds spent expanding states (computing their successors), for the forecast.
        self._expand_s = 0.0

    @property
    def states(self) -> int:
        return int(self.graph.number_of_nodes())

    def check_time(self) -> None:
        now = time.monotonic()
        if self.deadline is not None and now > self.deadline:
            raise LimitReached(f"timeout after {round(self.timeout_s or 0.0, 1):g} s ({self.states} states explored)")
        if self.deadline is not None and self._expand_s >= FORECAST_AFTER_S:
            self._forecast(now, self.deadline)
        if self._tick_deadline is not None and now > self._tick_deadline:
            limit_s = round(self.tick_timeout_s or 0.0, 2)
            raise LimitReached(f"one tick has more ways to go than {limit_s:g} s could enumerate "
                               f"({self.states} states explored)")

    def _forecast(self, now: float, deadline: float) -> None:
        """Give up at once when even the states found and not yet expanded would take
        longer than the time left, at the rate of expansion so far: every one of them
        must be expanded before the search can prove anything (a tick of many ways to go,
        such as n leaves that may each succeed or fail, makes each expansion slow)."""
        expanded = len(self._successors)
        waiting = self.states - expanded
        needed_s = waiting * self._expand_s / max(expanded, 1)
        if now + needed_s > deadline:
            raise LimitReached(f"would not finish in time: {waiting} states wait, at least {needed_s:.0f} s at "
                               f"{expanded / self._expand_s:.0f} states/s so far, {max(deadline - now, 0.0):.1f} s "
                               f"left ({self.states} states explored)")

    def successors(self, state: SystemState) -> list[SystemState]:
        known = self._successors.get(state)
        if known is not None:
            return known
        self.check_time()
        started = time.monotonic()
        if self.tick_timeout_s is not None:
            self._tick_deadline = started + self.tick_timeout_s
        try:
            steps = self.system.successors(state, self.check_time)
        finally:
            self._tick_deadline = None
            self._expand_s += time.monotonic() - started
        graph = self.graph
        new = {after for _, after in steps if after not in graph}
        if graph.number_of_nodes() + len(new) > self.max_states:
            raise LimitReached(f"the state limit max_states={self.max_states} was reached "
                               f"({self.states} states explored)")
        targets: list[SystemState] = []
        canonical = self._canonical
        for choices, after in steps:
            # one object per state: later lookups then match by identity, not by deep equality
            after = canonical.setdefault(after, after)
            if not graph.has_edge(state, after):
                graph.add_edge(state, after, choices=choices)
                targets.append(after)
        self._successors[state] = targets
        return targets

    def choices(self, state: SystemState, after: SystemState) -> Choices:
        data: Choices = self.graph.edges[state, after]["choices"]
        return data

    def view(self, state: SystemState) -> StateView:
        view = self._views.get(state)
        if view is None:
            view = self.system.view(state)
            self._views[state] = view
        return view


class _Search:
    """A breadth-first walk of the product of the graph with one monitor."""

    def __init__(self, graph: ExplicitGraph, monitor: Monitor) -> None:
        self.graph = graph
        self.monitor = monitor
        self.parent: dict[Node, Node | None] = {}
        self.depth: dict[Node, int] = {}
        self.checked = 0  # root ticks checked completely

    def roots(self) -> list[Node]:
        nodes = []
        for state in self.graph.initial:
            node: Node = (state, self.monitor.initial(self.graph.view(state)))
            if node not in self.parent:
                self.parent[node] = None
                self.depth[node] = 0
                nodes.append(node)
        return nodes

    def successors(self, node: Node) -> Iterable[Node]:
        state, memory = node
        step = self.monitor.step
        view = self.graph.view
        for after in self.graph.successors(state):
            yield (after, step(memory, view(after)))

    def find(self, goal: MonitorStatus) -> Node | None:
        """The first product state (by depth) whose monitor status is ``goal``."""
        status = self.monitor.status
        queue: deque[Node] = deque()
        for node in self.roots():
            if status(node[1]) is goal:
                return node
            queue.append(node)
        count = 0
        while queue:
            node = queue.popleft()
            self.checked = self.depth[node]
            count += 1
            if count % 256 == 0:
                self.graph.check_time()
            for after in self.successors(node):
                if after in self.parent:
                    continue
                self.parent[after] = node
                self.depth[after] = self.depth[node] + 1
                if status(after[1]) is goal:
                    return after
                queue.append(after)
        return None

    def path(self, node: Node) -> list[Node]:
        path = [node]
        parent = self.parent[node]
        while parent is not None:
            path.append(parent)
            parent = self.parent[parent]
        path.reverse()
        return path


def _trace(graph: ExplicitGraph, prop: Property, path: Sequence[Node], verdict: Verdict,
           loop_start: int | None = None) -> Trace:
    states = [state for state, _ in path]
    choices = [graph.choices(a, b) for a, b in zip(states, states[1:])]
    trace, replayed = make_trace(graph.system, states[0], choices, [prop], prop=prop, verdict=verdict.value,
                                 loop_start=loop_start)
    assert replayed == states, "the explicit graph and the replay disagree"
    return trace


def _liveness(prop: Property) -> bool:
    return prop.kind in (PropertyKind.EVENTUALLY, PropertyKind.RESPONSE, PropertyKind.TERMINATION) and \
        prop.within is None


Predicate = Callable[[Node], bool]


def _holds(graph: ExplicitGraph, formula: Expr) -> Predicate:
    """A fairness formula: a tick that never returns reads none, and is never excluded by one."""
    def holds(node: Node) -> bool:
        view = graph.view(node[0])
        return view.diverged or view.holds(formula)

    return holds


def _ticked(graph: ExplicitGraph, uid: int) -> Predicate:
    return lambda node: graph.view(node[0]).ticked(uid)


def _succeeded(graph: ExplicitGraph, uid: int) -> Predicate:
    return lambda node: graph.view(node[0]).succeeded(uid)


def _fairness(graph: ExplicitGraph, prop: Property) -> tuple[list[Predicate], list[tuple[Predicate, Predicate]]]:
    buchi: list[Predicate] = []
    streett: list[tuple[Predicate, Predicate]] = []
    for fairness in prop.fairness:
        if fairness.kind == "infinitely_often":
            formula = fairness.formula
            if formula is None:
                raise CarveError("an 'infinitely_often' assumption needs a formula", fairness.location)
            buchi.append(_holds(graph, formula))
        elif fairness.kind == "eventually_succeeds":
            if fairness.leaf is None:
                raise CarveError("an 'eventually_succeeds' assumption needs a leaf", fairness.location)
            uid = graph.system.uid(fairness.leaf)
            streett.append((_ticked(graph, uid), _succeeded(graph, uid)))
        else:
            raise CarveError(f"unknown fairness assumption '{fairness.kind}'", fairness.location,
                             choices=("eventually_succeeds", "infinitely_often"))
    return buchi, streett


def _induced(pending: nx.DiGraph, nodes: Iterable[Node], first: Callable[[Node], tuple[int, int]]) -> nx.DiGraph:
    """The subgraph on ``nodes``, built in discovery order (a networkx subgraph view
    iterates over the node set, whose order changes from run to run)."""
    part = set(nodes)
    ordered = sorted(part, key=first)
    inside = nx.DiGraph()
    inside.add_nodes_from(ordered)
    inside.add_edges_from((a, b) for a in ordered for b in pending.successors(a) if b in part)
    return inside


def _fair_part(pending: nx.DiGraph, nodes: set[Node], buchi: list[Predicate],
               streett: list[tuple[Predicate, Predicate]], first: Callable[[Node], tuple[int, int]]
               ) -> set[Node] | None:
    """A strongly connected, non-trivial, fair subset of the component ``nodes``, or None."""
    if len(nodes) == 1:
        only = next(iter(nodes))
        if not pending.has_edge(only, only):
            return None
    for holds in buchi:
        if not any(holds(node) for node in nodes):
            return None
    unfair: set[Node] = set()
    for ticked, succeeded in streett:
        if not any(succeeded(node) for node in nodes):
            unfair.update(node for node in nodes if ticked(node))
    if not unfair:
        return nodes
    rest = _induced(pending, nodes - unfair, first)
    for component in sorted(nx.strongly_connected_components(rest), key=lambda c: min(map(first, c))):
        found = _fair_part(pending, set(component), buchi, streett, first)
        if found is not None:
            return found
    return None


def _cycle(pending: nx.DiGraph, part: set[Node], entry: Node, targets: list[Node],
           first: Callable[[Node], tuple[int, int]]) -> list[Node]:
    """A cycle from ``entry`` back to it inside ``part``, through every target."""
    inside = _induced(pending, part, first)
    cycle = [entry]
    here = entry
    for target in targets:
        if target != here:
            cycle.extend(nx.shortest_path(inside, here, target)[1:])
            here = target
    if here != entry:
        cycle.extend(nx.shortest_path(inside, here, entry)[1:])
    if len(cycle) == 1:
        if inside.has_edge(entry, entry):
            cycle.append(entry)
        else:
            best: list[Node] | None = None
            for after in inside.successors(entry):
                back: list[Node] = nx.shortest_path(inside, after, entry)
                if best is None or len(back) < len(best):
                    best = back
            assert best is not None
            cycle.extend(best)
    return cycle


def _check_liveness(graph: ExplicitGraph, prop: Property, monitor: Monitor) -> tuple[Verdict, Trace | None, str]:
    search = _Search(graph, monitor)
    status = monitor.status
    pending = nx.DiGraph()
    queue: deque[Node] = deque()
    for node in search.roots():
        queue.append(node)
        if status(node[1]) is MonitorStatus.PENDING:
            pending.add_node(node)
    count = 0
    while queue:
        node = queue.popleft()
        count += 1
        if count % 256 == 0:
            graph.check_time()
        is_pending = status(node[1]) is MonitorStatus.PENDING
        for after in search.successors(node):
            if after not in search.parent:
                search.parent[after] = node
                search.depth[after] = search.depth[node] + 1
                queue.append(after)
                if status(after[1]) is MonitorStatus.PENDING:
                    pending.add_node(after)
            if is_pending and status(after[1]) is MonitorStatus.PENDING:
                pending.add_edge(node, after)
    buchi, streett = _fairness(graph, prop)
    # Ties are broken by the order of discovery, never by a set's order (which hash
    # randomisation changes from run to run): the same input gives the same lasso.
    found = {node: index for index, node in enumerate(search.depth)}

    def first(node: Node) -> tuple[int, int]:
        return search.depth[node], found[node]

    best: list[Node] | None = None
    loop_start = 0
    components = sorted((sorted(c, key=first) for c in nx.strongly_connected_components(pending)),
                        key=lambda c: first(c[0]))
    for component in components:
        graph.check_time()
        part = _fair_part(pending, set(component), buchi, streett, first)
        if part is None:
            continue
        targets: list[Node] = []
        for holds in buchi:
            targets.append(min((n for n in part if holds(n)), key=first))
        for _ticked, succeeded in streett:
            successes = [n for n in part if succeeded(n)]
            if successes:
                targets.append(min(successes, key=first))
        # the shortest lasso among the entries closest to the initial states
        for entry in sorted(part, key=first)[:_ENTRIES]:
            if best is not None and search.depth[entry] + 2 >= len(best):
                break
            prefix = search.path(entry)
            path = prefix + _cycle(pending, part, entry, targets, first)[1:]
            if best is None or len(path) < len(best):
                best, loop_start = path, len(prefix) - 1
    if best is None:
        return Verdict.PROVED, None, "no reachable fair loop keeps the property pending"
    path = best
    if path[-1][0].observation.diverged:  # the loop is a tick that never returns
        path = path[:loop_start + 1]
        trace = _trace(graph, prop, path, Verdict.VIOLATED)
        return Verdict.VIOLATED, trace, f"tick {loop_start} never returns (BT.CPP loops in it forever) while " \
                                        "the property is pending"
    trace = _trace(graph, prop, path, Verdict.VIOLATED, loop_start)
    return Verdict.VIOLATED, trace, f"a fair loop from tick {loop_start} to tick {len(path) - 1} keeps it pending"


def _check(graph: ExplicitGraph, prop: Property) -> CheckResult:
    started = time.monotonic()
    monitor = monitor_for(prop)
    search: _Search | None = None
    try:
        if _liveness(prop):
            verdict, trace, reason = _check_liveness(graph, prop, monitor)
        elif prop.kind is PropertyKind.REACHABLE:
            search = _Search(graph, monitor)
            found = search.find(MonitorStatus.SATISFIED)
            if found is None:
                verdict, trace, reason = Verdict.VIOLATED, None, "no reachable state satisfies the formula"
            else:
                verdict = Verdict.PROVED
                trace = _trace(graph, prop, search.path(found), verdict)
                reason = f"reachable at tick {search.depth[found]} (witness trace)"
        else:
            search = _Search(graph, monitor)
            found = search.find(MonitorStatus.VIOLATED)
            if found is None:
                verdict, trace, reason = Verdict.PROVED, None, "holds in every reachable state"
            else:
                verdict = Verdict.VIOLATED
                trace = _trace(graph, prop, search.path(found), verdict)
                reason = f"violated at tick {search.depth[found]}"
                detail = violation_detail(graph.system, prop, found[0])
                if detail:
                    reason += f": {detail}"
    except LimitReached as limit:
        graph.gave_up = limit.reason
        bound = search.checked if search is not None else None
        detail = f"; no violation within the first {bound} ticks" if bound is not None else ""
        if prop.kind is PropertyKind.REACHABLE and bound is not None:
            detail = f"; not reached within the first {bound} ticks"
        return CheckResult(prop, Verdict.UNKNOWN, ENGINE, None, bound, limit.reason + detail,
                           time.monotonic() - started, graph.states)
    return CheckResult(prop, verdict, ENGINE, trace, None, reason, time.monotonic() - started, graph.states)


def check_explicit(system: System, prop: Property, *, timeout_s: float = DEFAULT_TIMEOUT_S,
                   max_states: int = DEFAULT_MAX_STATES, graph: ExplicitGraph | None = None) -> CheckResult:
    """Decide ``prop`` on ``system`` by exploring its states (reusing ``graph`` if given: its
    system must keep what ``prop`` observes). States keep only what ``prop`` observes.
    UNKNOWN when ``tick`` cannot be saturated for ``prop`` (:mod:`carve.check.tick_bound`)."""
    try:
        needed = model_tick_cap(system.tree, system.bound, [prop])
    except UnboundedTick as unbounded:
        return CheckResult(prop, Verdict.UNKNOWN, ENGINE, None, None, str(unbounded), 0.0, None)
    if graph is None or graph.system.tick_cap < needed:
        observed = Observed.by(system.tree, [prop])
        graph = ExplicitGraph(system.with_tick_cap(max(system.tick_cap, needed)).with_observed(observed), max_states)
    graph.timeout_s = timeout_s
    graph.deadline = time.monotonic() + timeout_s
    try:
        return _check(graph, prop)
    finally:
        graph.deadline = None


def check_all(system: System, props: Sequence[Property], *, timeout_s: float = DEFAULT_TIMEOUT_S,
              max_states: int = DEFAULT_MAX_STATES, give_up: bool = False,
              tick_timeout_s: float | None = None,
              used: list[ExplicitGraph | None] | None = None) -> list[CheckResult]:
    """Decide every property, sharing one graph among the properties that need the same
    tick cap (those that do not mention ``tick`` share the smallest graph), whose states
    keep what any of them observes; ``timeout_s`` applies to each property. With
    ``give_up``, once a search on a graph reached a limit, the later properties on that
    graph are UNKNOWN at once (for a portfolio that tries another engine next). ``used``
    gets the graph of each property, in order (None: none), for a search to go on later."""
    observed = Observed.by(system.tree, props)
    graphs: dict[int, ExplicitGraph] = {}
    results = []
    for prop in props:
        try:
            cap = max(system.tick_cap, model_tick_cap(system.tree, system.bound, [prop]))
        except UnboundedTick as unbounded:
            results.append(CheckResult(prop, Verdict.UNKNOWN, ENGINE, None, None, str(unbounded), 0.0, None))
            if used is not None:
                used.append(None)
            continue
        graph = graphs.get(cap)
        if graph is None:
            graph = graphs[cap] = ExplicitGraph(system.with_tick_cap(cap).with_observed(observed), max_states,
                                                tick_timeout_s)
        if used is not None:
            used.append(graph)
        if give_up and graph.gave_up is not None:
            results.append(CheckResult(prop, Verdict.UNKNOWN, ENGINE, None, None, graph.gave_up, 0.0, graph.states))
            continue
        results.append(check_explicit(graph.system, prop, timeout_s=timeout_s, max_states=max_states, graph=graph))
    return results
