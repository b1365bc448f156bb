"""Effect induction: an invariant over world variables that every initial state and every
write of the world keep holds whatever the tree does; one that some write breaks is left
to the other engines."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carve.check.effects import prove, writers
from carve.check.explicit import check_explicit
from carve.check.portfolio import check
from carve.check.system import System
from carve.check.verdict import Verdict
from carve.model.properties import PropertyKind
from tests.check import bind, boolean, contract, enum, integer, prop, update
from tests.check.test_explicit import FORMULAS, hangs_allowed, random_system, random_tree
from tests.runtime.trees import tree

K = PropertyKind


def battery_system(drain: str = "battery > 0 ? battery - 1 : 0") -> System:
    t = tree('<Sequence><Drive name="drive"/><Charge name="charge"/></Sequence>')
    drive = contract("Drive", outcomes=(("SUCCESS", None, (("battery", drain),)), ("FAILURE", None, ())),
                     halt_effects=(("parked", "true"),))
    charge = contract("Charge", outcomes=(("SUCCESS", "parked", (("battery", "min(battery + 20, 100)"),)),))
    variables = [integer("battery", 0, 120, 50), boolean("parked", True)]
    flicker = update("sensor", "battery < 10", [("battery", "any_of(battery, 0)")])
    return System(t, bind(t, {"Drive": drive, "Charge": charge}, variables, [flicker]))


def test_the_writers_are_the_updates_the_outcomes_with_effects_and_the_halt_effects() -> None:
    system = battery_system()
    assert [w.what for w in writers(system.bound)] == ["environment update 'sensor'", "Drive SUCCESS", "Drive halt",
                                                       "Charge SUCCESS"]


def test_a_bound_every_write_keeps_is_proved_whatever_the_tree() -> None:
    system = battery_system()
    proof = prove(system.bound, prop(K.INVARIANT, formula_text="battery <= 100"))
    assert proof is not None and "4 writers" in proof


def test_a_write_that_can_break_the_invariant_gives_no_proof() -> None:
    system = battery_system(drain="battery + 30")  # 100 + 30 fits the domain but breaks the bound
    assert prove(system.bound, prop(K.INVARIANT, formula_text="battery <= 100")) is None


def test_an_initial_state_outside_the_invariant_gives_no_proof() -> None:
    system = battery_system()
    assert prove(system.bound, prop(K.NEVER, formula_text="parked")) is None  # parked initially


def test_properties_of_node_observables_or_of_the_blackboard_are_not_for_effect_induction() -> None:
    t = tree('<Work name="w"/>')
    system = System(t, bind(t, {}, [boolean("ok", True), integer("count", 0, 3, blackboard=True)]))
    assert prove(system.bound, prop(K.INVARIANT, formula_text="ticked(w) || ok")) is None
    assert prove(system.bound, prop(K.INVARIANT, formula_text="count <= 3")) is None  # the tree writes entries


def test_enum_writes_are_kept_apart_by_name() -> None:
    t = tree('<Go name="go"/>')
    go = contract("Go", outcomes=(("SUCCESS", None, (("at", "kitchen"),)),))
    system = System(t, bind(t, {"Go": go}, [enum("at", ["home", "kitchen", "garage"])]))
    assert prove(system.bound, prop(K.NEVER, formula_text="at == garage")) is not None
    assert prove(system.bound, prop(K.NEVER, formula_text="at == kitchen")) is None


def test_auto_credits_effect_induction_when_the_explicit_engine_is_not_used() -> None:
    system = battery_system()
    result = check(system.tree, system.bound, prop(K.INVARIANT, formula_text="battery <= 100"), "auto", 30,
                   explicit=False)
    assert (result.verdict, result.engine) == (Verdict.PROVED, "auto:effects")


COUNTER_EFFECTS = (("c", "c < 2 ? c + 1 : c"), ("c", "0"), ("c", "c == 2 ? 0 : c + 1"), ("c", "any_of(0, 1)"),
                   ("c", "c + 1"), ("c", "min(c + 2, 2)"), ("a", "!a"), ("a", "c == 0"))
COUNTER_FORMULAS = ("c <= 2", "c != 3", "!(a && c == 2)", "c < 4", "a || c <= 1")


@st.composite
def counter_system(draw: st.DrawFn) -> System:
    """A random tree whose leaves count ``c`` (declared 0..4) up and down in random ways."""
    t = draw(random_tree())
    contracts = {leaf: contract(leaf, can_run=draw(st.booleans()), outcomes=tuple(
        (status, draw(st.sampled_from((None, "a", "c < 2"))), draw(st.lists(st.sampled_from(COUNTER_EFFECTS),
                                                                              max_size=2)))
        for status in ("SUCCESS", "FAILURE")), halt_effects=draw(st.lists(st.sampled_from(COUNTER_EFFECTS),
                                                                           max_size=1)))
        for leaf in ("A1", "A2", "A3")}
    updates = [update("reset", "a", [("c", "0")])] if draw(st.booleans()) else []
    return System(t, bind(t, contracts, [integer("c", 0, 4, 0), boolean("a", False, True)], updates))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.one_of(random_system(), counter_system()), st.sampled_from(FORMULAS + COUNTER_FORMULAS),
       st.sampled_from((K.INVARIANT, K.NEVER)))
def test_on_random_trees_what_effect_induction_proves_holds_in_the_explicit_graph(system: System, formula: str,
                                                                                   kind: PropertyKind) -> None:
    p = prop(kind, formula_text=formula)
    if prove(system.bound, p) is None:  # (a formula naming a variable the system lacks is never proved)
        return
    with hangs_allowed():
        reference = check_explicit(system, p, timeout_s=20)
    assert reference.verdict in (Verdict.PROVED, Verdict.UNKNOWN), reference.reason
