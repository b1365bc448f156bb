"""The explicit-state engine on small hand-made systems, and on random ones (hypothesis)."""

from __future__ import annotations

import contextlib
import time
import os
from pathlib import Path
from typing import Iterator

import networkx as nx  # type: ignore[import-untyped, unused-ignore]
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from carve.check.explicit import ExplicitGraph, check_all, check_explicit
from carve.runtime.property_monitors import monitor_for
from carve.check.replay import replay
from carve.check.system import System, SystemState
from carve.check.verdict import Verdict
from carve.errors import CarveError, SourceLocation
from carve.model.contracts import BoundModel, Contract, LeafKind
from carve.model.expr import Name
from carve.model.ir import Tree
from carve.model.xml_loader import load_tree_string
from carve.model.properties import Property, PropertyKind
from carve.runtime.machine import TickMode
from carve.runtime.trace import render_text
from tests.check import bind, boolean, contract, integer, prop, update
from tests.runtime.trees import tree

EXPECTED = Path(__file__).parent / "expected"
K = PropertyKind


def expect_trace(name: str, text: str) -> None:
    """Compare with tests/check/expected/<name>.txt (written when CARVE_UPDATE_EXPECTED is set)."""
    path = EXPECTED / f"{name}.txt"
    if os.environ.get("CARVE_UPDATE_EXPECTED"):
        path.write_text(text + "\n")
    assert text + "\n" == path.read_text()


def document(*lines: str) -> Tree:
    """A tree written over several lines, so that traces show real XML line numbers."""
    return load_tree_string("\n".join(['<root BTCPP_format="4" main_tree_to_execute="Main">',
                                        '  <BehaviorTree ID="Main">', *lines, "  </BehaviorTree>", "</root>"]),
                            "mission.xml")


def two_grasps() -> tuple[Tree, System]:
    t = document('    <Parallel success_count="2">',
                 '      <Grasp name="grasp_left"/>',
                 '      <Grasp name="grasp_right"/>',
                 '    </Parallel>')
    return t, System(t, bind(t, {"Grasp": contract("Grasp", resources=["right_arm"])}))


def retry_loop() -> tuple[Tree, BoundModel]:
    """A fallback retried by the root forever: grasp, else ask for help and fail."""
    t = document('    <Fallback>',
                 '      <Grasp name="grasp"/>',
                 '      <ForceFailure>',
                 '        <AskForHelp name="ask"/>',
                 '      </ForceFailure>',
                 '    </Fallback>')
    return t, bind(t, {"Grasp": contract("Grasp", outcomes=[("SUCCESS", None, [("holding", "true")]),
                                                            ("FAILURE", None, [])]),
                       "AskForHelp": contract("AskForHelp", can_run=False)}, [boolean("holding")])


def test_two_running_leaves_holding_the_right_arm_violate_resource_exclusion_at_tick_1() -> None:
    t, system = two_grasps()
    result = check_explicit(system, prop(K.RESOURCE_EXCLUSION, "one_arm_user"))
    assert result.verdict is Verdict.VIOLATED and result.engine == "explicit"
    assert result.trace is not None and len(result.trace.steps) == 2
    record = result.trace.steps[1].monitor("one_arm_user")
    assert record is not None and record.state == "violated" and record.tick == 1
    assert record.node == "grasp_left, grasp_right"
    assert result.trace.steps[1].statuses == ((1, "RUNNING"), (2, "RUNNING"), (3, "RUNNING"))
    expect_trace("resource_exclusion", render_text(result.trace, t))
    assert replay(result.trace, system, result.property).confirmed


def test_a_retry_loop_without_fairness_violates_eventually_with_a_lasso() -> None:
    t, bound = retry_loop()
    system = System(t, bound)
    result = check_explicit(system, prop(K.EVENTUALLY, "grasps", formula_text="holding"))
    assert result.verdict is Verdict.VIOLATED
    trace = result.trace
    assert trace is not None and trace.loop_start == 1 and len(trace.steps) == 3
    expect_trace("retry_lasso", render_text(trace, t))
    confirmed = replay(trace, system, result.property)
    assert confirmed.confirmed, confirmed.message


def test_a_retry_loop_with_eventually_succeeds_fairness_is_proved() -> None:
    t, bound = retry_loop()
    result = check_explicit(System(t, bound), prop(K.EVENTUALLY, "grasps", formula_text="holding",
                                                   fairness=[("eventually_succeeds", "grasp")]))
    assert result.verdict is Verdict.PROVED and result.trace is None


def test_a_loop_that_never_ticks_the_fair_leaf_is_still_a_counterexample() -> None:
    # grasp runs only after `go` succeeded; `go` may fail forever, so grasp is never ticked
    t = tree('<Sequence><Go name="go"/><Grasp name="grasp"/></Sequence>')
    bound = bind(t, {"Go": contract("Go", can_run=False, outcomes=[("SUCCESS", "ready", []), ("FAILURE", None, [])]),
                     "Grasp": contract("Grasp", can_run=False, outcomes=[("SUCCESS", None, [("holding", "true")]),
                                                                         ("FAILURE", None, [])])},
                 [boolean("holding"), boolean("ready")])
    result = check_explicit(System(t, bound), prop(K.EVENTUALLY, formula_text="holding",
                                                   fairness=[("eventually_succeeds", "grasp")]))
    assert result.verdict is Verdict.VIOLATED and result.trace is not None
    loop = result.trace.steps[result.trace.loop_start + 1:]  # type: ignore[operator]
    assert all(c.uid != 3 for step in loop for c in step.leaves)


def test_infinitely_often_fairness_restricts_the_loops_considered() -> None:
    # the environment may keep the door shut forever; assuming it opens infinitely often
    # the robot gets through
    t = tree('<Sequence><Condition ID="DoorOpen" name="door_open"/><Pass name="pass"/></Sequence>')
    bound = bind(t, {"DoorOpen": contract("DoorOpen", kind=LeafKind.CONDITION, returns="door"),
                     "Pass": contract("Pass", can_run=False, outcomes=[("SUCCESS", None, [("through", "true")])])},
                 [boolean("door"), boolean("through")], [update("toggle", None, [("door", "!door")])])
    system = System(t, bound)
    assert check_explicit(system, prop(K.EVENTUALLY, formula_text="through")).verdict is Verdict.VIOLATED
    fair = prop(K.EVENTUALLY, formula_text="through", fairness=[("infinitely_often", "door")])
    assert check_explicit(system, fair).verdict is Verdict.PROVED


def test_an_invariant_that_holds_is_proved_with_the_number_of_states() -> None:
    t, bound = retry_loop()
    result = check_explicit(System(t, bound), prop(K.INVARIANT, formula_text="!running(ask)"))
    assert result.verdict is Verdict.PROVED and result.trace is None
    # states keep only what the property observes (ask's last status): the initial
    # state; per value of `holding`, the grasp RUNNING and the tree done with FAILURE (ask
    # returned SUCCESS inside its ForceFailure); with holding, the tree done with
    # SUCCESS: 1 + 2 + 2 + 1
    assert result.states == 6 and result.passed


def test_a_violated_precedence_gives_a_shortest_trace() -> None:
    # "no place before grasp": the place may be tried once the search fails
    t = document('    <Fallback>',
                 '      <Sequence>',
                 '        <Find name="find"/>',
                 '        <Grasp name="grasp"/>',
                 '      </Sequence>',
                 '      <Place name="place"/>',
                 '    </Fallback>')
    bound = bind(t, {name: contract(name, can_run=True, outcomes=[("SUCCESS", None, []), ("FAILURE", None, [])])
                     for name in ("Find", "Grasp", "Place")})
    result = check_explicit(System(t, bound), prop(K.PRECEDENCE, "grasp_first", trigger="ticked(place)",
                                                   response="status(grasp) == SUCCESS"))
    assert result.verdict is Verdict.VIOLATED and result.trace is not None
    assert [step.tick for step in result.trace.steps] == [0, 1]
    assert [str(e) for e in result.trace.steps[1].events] == ["find:S", "grasp:F", "place:S"]
    expect_trace("precedence", render_text(result.trace, t))


def test_never_and_reachable_are_decided_on_the_same_graph() -> None:
    t, bound = retry_loop()
    results = check_all(System(t, bound), [
        prop(K.NEVER, "never_both", formula_text="holding && ticked(ask)"),
        prop(K.REACHABLE, "holds_at_3", formula_text="holding && tick == 3"),
        prop(K.REACHABLE, "fails_to_success", formula_text="status(grasp) == FAILURE && root == SUCCESS"),
    ])
    assert [r.verdict for r in results] == [Verdict.VIOLATED, Verdict.PROVED, Verdict.VIOLATED]
    witness = results[1].trace
    assert witness is not None and witness.verdict == "proved" and len(witness.steps) == 4
    assert results[2].trace is None and "no reachable state" in results[2].reason


def test_bounded_response_and_termination_are_safety_properties() -> None:
    t = tree('<Move name="move"/>')
    bound = bind(t, {"Move": contract("Move", min_ticks=2, max_ticks=2)})
    system = System(t, bound)
    within_2 = check_explicit(system, prop(K.TERMINATION, within=2))
    within_3 = check_explicit(system, prop(K.TERMINATION, within=3))
    assert within_2.verdict is Verdict.VIOLATED and within_3.verdict is Verdict.PROVED
    assert within_2.trace is not None and within_2.trace.loop_start is None and len(within_2.trace.steps) == 3
    response = prop(K.RESPONSE, trigger="started(move)", response="status(move) == SUCCESS", within=2)
    assert check_explicit(system, response).verdict is Verdict.PROVED
    tight = prop(K.RESPONSE, trigger="started(move)", response="status(move) == SUCCESS", within=1)
    tight_result = check_explicit(system, tight)
    assert tight_result.verdict is Verdict.VIOLATED
    assert tight_result.trace is not None and replay(tight_result.trace, system, tight).confirmed


def test_unbounded_termination_and_response_need_a_fair_loop() -> None:
    t, bound = retry_loop()
    system = System(t, bound)
    assert check_explicit(system, prop(K.TERMINATION)).verdict is Verdict.VIOLATED  # grasp may run forever
    t2 = tree('<Move name="move"/>')
    finite = System(t2, bind(t2, {"Move": contract("Move", max_ticks=3)}))
    assert check_explicit(finite, prop(K.TERMINATION)).verdict is Verdict.PROVED
    response = prop(K.RESPONSE, trigger="started(move)", response="root == SUCCESS || root == FAILURE")
    assert check_explicit(finite, response).verdict is Verdict.PROVED


def test_preconditions_are_checked_when_a_leaf_starts() -> None:
    t = tree('<Sequence><Find name="find"/><Grasp name="grasp"/></Sequence>')
    bound = bind(t, {"Find": contract("Find", can_run=False, outcomes=[("SUCCESS", None, [("seen", "true")]),
                                                                       ("SUCCESS", None, [])]),
                     "Grasp": contract("Grasp", requires="seen", can_run=False)}, [boolean("seen")])
    result = check_explicit(System(t, bound), prop(K.PRECONDITIONS, "requires"))
    assert result.verdict is Verdict.VIOLATED and result.trace is not None
    record = result.trace.steps[-1].monitor("requires")
    assert record is not None and record.node == "grasp"


def test_a_timeout_is_unknown_never_a_pass() -> None:
    t = tree('<Sequence><Count name="count"/><Count name="again"/></Sequence>')
    bound = bind(t, {"Count": contract("Count", outcomes=[("SUCCESS", None, [("n", "any_of(0, 1, 2, 3, 4, 5)")])])},
                 [integer("n", 0, 5)])
    result = check_explicit(System(t, bound), prop(K.INVARIANT, formula_text="n >= 0"), timeout_s=0.0)
    assert result.verdict is Verdict.UNKNOWN and not result.passed
    assert "timeout" in result.reason


def test_the_state_limit_is_unknown_with_the_ticks_checked_so_far() -> None:
    t = tree('<Sequence><Count name="count"/><Count name="again"/></Sequence>')
    bound = bind(t, {"Count": contract("Count", outcomes=[("SUCCESS", None, [("n", "any_of(0, 1, 2, 3, 4, 5)")])])},
                 [integer("n", 0, 5)])
    result = check_explicit(System(t, bound), prop(K.INVARIANT, formula_text="n >= 0"), max_states=15)
    assert result.verdict is Verdict.UNKNOWN and "max_states=15" in result.reason and not result.passed
    assert result.bound == 1 and result.states is not None and result.states <= 15


# --- random systems ----------------------------------------------------------------------------

GUARDS = ("a", "!a", "b", "a && !b", "c == 0", "c < 2", "c != 1")
EFFECTS = (("a", "true"), ("a", "false"), ("b", "!b"), ("c", "any_of(0, 1)"), ("c", "c == 2 ? 0 : c + 1"),
           ("b", "any_of(true, false)"))
FORMULAS = ("a", "!a || b", "c < 2", "a && b", "c == 2 && !b", "root == FAILURE", "status(L1) != RUNNING",
            "running(L2) || !a", "ticked(L1)", "started(L2) || c == 1", "halted(L1)")
KINDS = (K.INVARIANT, K.NEVER, K.REACHABLE, K.PRECEDENCE, K.RESOURCE_EXCLUSION, K.PRECONDITIONS, K.EVENTUALLY,
         K.RESPONSE, K.TERMINATION)


@st.composite
def random_tree(draw: st.DrawFn) -> Tree:
    count = [0]

    def leaf() -> str:
        count[0] += 1
        return f'<A{draw(st.integers(1, 3))} name="L{count[0]}"/>'

    def node(depth: int) -> str:
        if depth >= 3 or count[0] >= 4 or draw(st.integers(0, 2)) == 0:
            return leaf()
        kind = draw(st.sampled_from(("Sequence", "Fallback", "ReactiveSequence", "ReactiveFallback",
                                     "SequenceWithMemory", "Parallel", "Inverter", "RetryUntilSuccessful", "Repeat",
                                     "Timeout")))
        if kind == "Inverter":
            return f"<Inverter>{node(depth + 1)}</Inverter>"
        if kind == "RetryUntilSuccessful":
            attempts = draw(st.sampled_from((2, -1)))
            return f'<RetryUntilSuccessful num_attempts="{attempts}">{node(depth + 1)}</RetryUntilSuccessful>'
        if kind == "Repeat":
            return f'<Repeat num_cycles="{draw(st.sampled_from((2, -1)))}">{node(depth + 1)}</Repeat>'
        if kind == "Timeout":
            return f'<Timeout msec="{draw(st.sampled_from((150, 300)))}">{node(depth + 1)}</Timeout>'
        children = "".join(node(depth + 1) for _ in range(draw(st.integers(1, 2))))
        if kind == "Parallel":
            return f'<Parallel success_count="1" failure_count="1">{children}</Parallel>'
        return f"<{kind}>{children}</{kind}>"

    body = node(0)
    while count[0] < 2:  # every formula may name L1 and L2
        body = f"<Sequence>{body}{leaf()}</Sequence>"
    return tree(body)


@st.composite
def random_contract(draw: st.DrawFn, leaf_id: str) -> Contract:
    outcomes = draw(st.lists(st.tuples(st.sampled_from(("SUCCESS", "FAILURE")), st.sampled_from((None,) + GUARDS),
                                       st.lists(st.sampled_from(EFFECTS), max_size=2)), max_size=2))
    return contract(leaf_id, resources=draw(st.sampled_from(((), ("arm",), ("arm", "base")))),
                    can_run=draw(st.booleans()), min_ticks=draw(st.integers(0, 1)),
                    max_ticks=draw(st.sampled_from((None, 1, 2))), requires=draw(st.sampled_from((None,) + GUARDS)),
                    outcomes=outcomes, halt_effects=draw(st.lists(st.sampled_from(EFFECTS), max_size=1)))


@st.composite
def random_property(draw: st.DrawFn) -> Property:
    kind = draw(st.sampled_from(KINDS))
    text = st.sampled_from(FORMULAS)
    fairness = draw(st.lists(st.sampled_from((("eventually_succeeds", "L1"), ("infinitely_often", "a"))),
                             max_size=1))
    if kind in (K.INVARIANT, K.NEVER, K.REACHABLE, K.EVENTUALLY):
        return prop(kind, formula_text=draw(text), fairness=fairness)
    if kind in (K.PRECEDENCE, K.RESPONSE):
        within = draw(st.sampled_from((None, 0, 2))) if kind is K.RESPONSE else None
        return prop(kind, trigger=draw(text), response=draw(text), within=within, fairness=fairness)
    if kind is K.TERMINATION:
        return prop(kind, within=draw(st.sampled_from((None, 1, 3))), fairness=fairness)
    return prop(kind)


@st.composite
def random_system(draw: st.DrawFn) -> System:
    t = draw(random_tree())
    contracts = {"A1": draw(random_contract("A1")), "A2": draw(random_contract("A2"))}
    variables = [boolean("a", *draw(st.sampled_from(((False,), (False, True))))), boolean("b"), integer("c", 0, 2)]
    updates = [update("flip", "c == 0", [("a", "!a")])] if draw(st.booleans()) else []
    mode = draw(st.sampled_from((TickMode.ONCE, TickMode.EXACTLY)))
    return System(t, bind(t, contracts, variables, updates), mode)


@contextlib.contextmanager
def hangs_allowed() -> Iterator[None]:
    """A random tree may hang in tickOnce (Repeat -1 over a synchronous success): carve
    reports it as an error, and the example proves nothing else."""
    try:
        yield
    except CarveError as error:
        if "never returns" not in str(error):
            raise
        reject()


def reachable(graph: ExplicitGraph) -> set[SystemState]:
    seen = set(graph.initial)
    frontier = list(seen)
    while frontier:
        for after in graph.successors(frontier.pop()):
            if after not in seen:
                seen.add(after)
                frontier.append(after)
    return seen


SETTINGS = settings(max_examples=int(os.environ.get("CARVE_EXAMPLES", "150")), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(random_system(), st.lists(random_property(), min_size=1, max_size=4))
def test_every_violated_trace_replays_and_every_witness_reaches_its_formula(system: System,
                                                                            props: list[Property]) -> None:
    with hangs_allowed():
        results = check_all(system, props, max_states=3000, timeout_s=10)
    for result in results:
        if result.trace is None:
            continue
        replayed = replay(result.trace, system, result.property)
        assert replayed.confirmed, (result.property.kind, replayed.message, render_text(result.trace, system.tree))
        if result.property.kind is K.REACHABLE:
            assert result.verdict is Verdict.PROVED
        else:
            assert result.verdict is Verdict.VIOLATED


@SETTINGS
@given(random_system(), st.lists(random_property(), min_size=1, max_size=4))
def test_every_proved_safety_property_holds_in_every_reachable_state(system: System, props: list[Property]) -> None:
    graph = ExplicitGraph(system, max_states=3000)
    for p in props:
        with hangs_allowed():
            result = check_explicit(system, p, graph=graph, timeout_s=10)
        if result.verdict is not Verdict.PROVED or p.kind not in (K.INVARIANT, K.NEVER, K.RESOURCE_EXCLUSION,
                                                                 K.PRECONDITIONS):
            continue
        for state in reachable(graph):
            obs = state.observation
            if p.kind is K.INVARIANT:
                assert p.formula is not None and system.holds(p.formula, state)
            elif p.kind is K.NEVER:
                assert p.formula is not None and not system.holds(p.formula, state)
            elif p.kind is K.RESOURCE_EXCLUSION:
                assert obs.conflicts == ()
            else:
                assert obs.violations == ()


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_system(), st.sampled_from(FORMULAS))
def test_an_unreachable_formula_is_violated_only_when_no_state_satisfies_it(system: System, text: str) -> None:
    p = prop(K.REACHABLE, formula_text=text)
    graph = ExplicitGraph(system, max_states=3000)
    with hangs_allowed():
        result = check_explicit(system, p, graph=graph)
    assert p.formula is not None
    assert (result.verdict is Verdict.VIOLATED) == (not any(system.holds(p.formula, s) for s in reachable(graph)))


def fair_simple_cycle(graph: nx.DiGraph, p: Property, system: System) -> bool | None:
    """Brute force: does a simple cycle of ``graph`` meet the (at most one) fairness
    assumption of ``p``? None when there are too many cycles to tell."""
    for count, cycle in enumerate(nx.simple_cycles(graph)):
        if count > 3_000:
            return None
        views = [system.view(state) for state in cycle]
        fair = True
        for f in p.fairness:
            if f.kind == "infinitely_often":
                assert f.formula is not None
                fair = fair and any(view.holds(f.formula) for view in views)
            else:
                uid = system.uid(str(f.leaf))
                fair = fair and (not any(v.ticked(uid) for v in views) or any(v.succeeded(uid) for v in views))
        if fair:
            return True
    return False


EVENTUALLY = st.builds(lambda text, fairness: prop(K.EVENTUALLY, formula_text=text, fairness=fairness),
                       st.sampled_from(FORMULAS),
                       st.lists(st.sampled_from((("eventually_succeeds", "L1"), ("infinitely_often", "a"),
                                                 ("infinitely_often", "!b"))), max_size=1))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_system(), EVENTUALLY)
def test_eventually_agrees_with_a_brute_force_search_for_fair_cycles(system: System, p: Property) -> None:
    graph = ExplicitGraph(system, max_states=3000)
    with hangs_allowed():
        result = check_explicit(system, p, graph=graph)
    assert p.formula is not None
    goal = p.formula
    # the states reachable on paths where the formula has never held
    never = nx.DiGraph()
    frontier = [s for s in graph.initial if not system.holds(goal, s)]
    never.add_nodes_from(frontier)
    while frontier:
        state = frontier.pop()
        for after in graph.successors(state):
            if not system.holds(goal, after):
                if after not in never:
                    frontier.append(after)
                never.add_edge(state, after)
    expected = fair_simple_cycle(never, p, system) if never.number_of_nodes() <= 60 else None
    if expected is not None:
        assert (result.verdict is Verdict.VIOLATED) == expected, render_text(result.trace, system.tree) \
            if result.trace else result.reason


@pytest.mark.parametrize("mode", [TickMode.ONCE, TickMode.EXACTLY])
def test_successors_of_the_engine_graph_match_the_system(mode: TickMode) -> None:
    t, bound = retry_loop()
    system = System(t, bound, mode)
    graph = ExplicitGraph(system)
    for state in reachable(graph):
        assert set(graph.successors(state)) == {after for _, after in system.successors(state)}


# --- monitors ----------------------------------------------------------------------------------

class FakeView:
    """A state where the formulas P and Q have given truth values."""

    def __init__(self, p: bool, q: bool, root: int = 1, diverged: bool = False) -> None:
        self.values = {"P": p, "Q": q}
        self._root = root
        self.diverged = diverged

    def holds(self, expr: object) -> bool:
        assert isinstance(expr, Name)
        return self.values[expr.key]

    @property
    def root(self) -> int:
        return self._root

    @property
    def precondition_violations(self) -> tuple[int, ...]:
        return ()

    @property
    def resource_conflicts(self) -> tuple[tuple[str, int, int], ...]:
        return ()


def statuses(p: Property, states: str) -> str:
    """Run the monitor over states written as 'pq' pairs (P, Q, '-' neither; 'D' a tick
    that never returns) and return s/v/p per state (satisfied, violated, pending)."""
    monitor = monitor_for(p)
    out = []
    memory: object = None
    for i, token in enumerate(states.split()):
        view = FakeView("P" in token, "Q" in token, diverged=token == "D")
        memory = monitor.initial(view) if i == 0 else monitor.step(memory, view)
        out.append(monitor.status(memory).value[0])
    return "".join(out)


@pytest.mark.parametrize("within, states, expected", [
    (2, "- P - - -", "sppvv"),    # P at tick 1, no Q at ticks 1..3: violated at tick 3
    (2, "- P - Q -", "sppss"),    # answered at the last allowed tick
    (0, "- P -", "svv"),          # within 0: Q in the same state
    (0, "- PQ -", "sss"),
    (2, "P - P - -", "ppvvv"),    # the earliest deadline counts (tick 0 + 2)
    (None, "- P - - Q -", "spppss"),  # unbounded: pending until Q
    (5, "- P D", "spv"),          # a tick that never returns never answers: bounded -> violated
    (None, "- P D", "spp"),       # unbounded: pending forever (the engines see the sink's loop)
    (2, "- PQ D", "sss"),         # nothing owed: nothing to violate
])
def test_a_response_monitor_counts_the_ticks_since_the_trigger(within: int | None, states: str, expected: str) -> None:
    p = Property("r", K.RESPONSE, "", None, Name("P"), Name("Q"), within, (), SourceLocation("p.yaml", 1))
    assert statuses(p, states) == expected


@pytest.mark.parametrize("states, expected", [
    ("- - Q P", "ssss"),   # Q first: P is fine afterwards
    ("- P Q", "svv"),      # P before any Q
    ("PQ P", "ss"),        # P and Q together: not "before"
])
def test_a_precedence_monitor_allows_the_trigger_only_once_the_response_held(states: str, expected: str) -> None:
    p = Property("n", K.PRECEDENCE, "", None, Name("P"), Name("Q"), None, (), SourceLocation("p.yaml", 1))
    assert statuses(p, states) == expected


@pytest.mark.parametrize("kind, states, expected", [
    (K.INVARIANT, "P D", "ss"),    # no formula is read in a tick that never returns
    (K.NEVER, "- D", "ss"),
    (K.EVENTUALLY, "- D", "pp"),
    (K.EVENTUALLY, "P D", "ss"),
])
def test_a_tick_that_never_returns_keeps_what_a_monitor_had_and_owes_what_it_owed(kind: K, states: str,
                                                                                 expected: str) -> None:
    p = Property("d", kind, "", Name("P"), None, None, None, (), SourceLocation("p.yaml", 1))
    assert statuses(p, states) == expected


def test_a_bounded_termination_monitor_is_violated_at_its_deadline() -> None:
    p = Property("t", K.TERMINATION, "", None, None, None, 2, (), SourceLocation("p.yaml", 1))
    monitor = monitor_for(p)
    memory = monitor.initial(FakeView(False, False, root=0))
    memory = monitor.step(memory, FakeView(False, False, root=1))
    assert monitor.status(memory).value == "pending"
    assert monitor.status(monitor.step(memory, FakeView(False, False, root=1))).value == "violated"
    assert monitor.status(monitor.step(memory, FakeView(False, False, root=3))).value == "satisfied"


def test_a_tick_that_branches_beyond_the_tick_time_limit_makes_the_search_give_up_early() -> None:
    # 3^16 ways for the first tick to go: past tick_timeout_s the explicit engine says UNKNOWN, well before timeout_s
    t = tree("<Sequence>" + "".join(f'<ForceSuccess><A1 name="L{i}"/></ForceSuccess>' for i in range(1, 17)) +
             "</Sequence>")
    system = System(t, bind(t, {}, [boolean("a")]))
    start = time.monotonic()
    [result] = check_all(system, [prop(K.INVARIANT, formula_text="!a")], timeout_s=60, tick_timeout_s=0.3)
    assert result.verdict is Verdict.UNKNOWN and "one tick has more ways to go than 0.3 s" in result.reason
    assert time.monotonic() - start < 10
