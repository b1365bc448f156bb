"""Induction on localized abstractions: a proof there is a proof of the full system.

The abstraction keeps only the variables the property depends on and leaves every other
one free at every tick; the base case is the full system's initial states.
"""

from __future__ import annotations

import time

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carve.check.explicit import check_explicit
from carve.check.kinduction import local_induction
from carve.check.portfolio import _Check
from carve.check.solver import Deadline
from carve.check.system import System
from carve.check.verdict import Verdict
from carve.model.properties import Property, PropertyKind
from carve.runtime.machine import TickMode
from tests.check import bind, contract, integer, prop
from tests.check.test_explicit import FORMULAS, hangs_allowed, random_system
from tests.runtime.trees import tree


def counter_tree(skills: int) -> System:
    """``skills`` leaves under Fallbacks and Sequences, each success adding 1 to ``level``
    up to 3 (``level`` is declared 0..5: ``level <= 3`` is not a fact of its range)."""
    leaves = "".join(f'<Fallback><Skill name="s{i}"/><Skill name="t{i}"/></Fallback>' for i in range(skills))
    t = tree(f"<Sequence>{leaves}</Sequence>")
    skill = contract("Skill", max_ticks=1, outcomes=(("SUCCESS", None, (("level", "level < 3 ? level + 1 : level"),)),
                                                     ("FAILURE", None, ())))
    return System(t, bind(t, {"Skill": skill}, [integer("level", 0, 5)]))


def work(system: System, p: Property) -> _Check:
    return _Check(system.tree, system.bound, p, system.mode, system.period_ms, Deadline(60), time.monotonic())


def test_a_saturating_counter_is_proved_1_inductive_keeping_only_the_counter() -> None:
    system = counter_tree(6)
    ts = work(system, prop(PropertyKind.INVARIANT, formula_text="level <= 3")).ts()
    assert local_induction(ts, max_k=2, checked_ticks=0) == (0, 1)


def test_an_invariant_the_free_variables_can_break_is_not_proved_on_the_abstraction() -> None:
    # "level <= 2" fails in the full system after 3 successes: no abstraction may prove it
    system = counter_tree(6)
    ts = work(system, prop(PropertyKind.INVARIANT, formula_text="level <= 2")).ts()
    assert local_induction(ts, max_k=2, checked_ticks=0) is None


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])
@given(random_system(), st.sampled_from(FORMULAS), st.sampled_from((PropertyKind.INVARIANT, PropertyKind.NEVER)))
def test_on_random_trees_an_invariant_proved_on_an_abstraction_holds_in_the_explicit_graph(
        system: System, formula: str, kind: PropertyKind) -> None:
    p = prop(kind, formula_text=formula)
    job = work(system, p)
    initial = job.bmc(max_depth=0)
    if initial.verdict is not Verdict.HOLDS_UP_TO:
        return  # the initial states violate it (or fault): no base case
    proof = local_induction(job.ts(), max_k=2, checked_ticks=0)
    if proof is None:
        return
    with hangs_allowed():
        reference = check_explicit(system, p, timeout_s=20)
    assert reference.verdict in (Verdict.PROVED, Verdict.UNKNOWN), reference.reason


def test_the_mode_does_not_matter_for_a_localized_proof() -> None:
    for mode in (TickMode.ONCE, TickMode.EXACTLY):
        system = counter_tree(3)
        system = System(system.tree, system.bound, mode)
        ts = work(system, prop(PropertyKind.INVARIANT, formula_text="level <= 3")).ts()
        assert local_induction(ts, max_k=2, checked_ticks=0) is not None
