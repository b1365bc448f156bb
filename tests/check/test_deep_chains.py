"""``auto`` on a deep chain (a counter that must climb 2^L ticks): when the explicit
engine's share runs out deep in a graph of few states per tick, the symbolic engines get
a share for a proof, then the explicit search goes on along the chain it kept."""

from __future__ import annotations

from pathlib import Path

import pytest

import carve.check.verify as verify_module
from carve.check.verdict import CheckResult, Verdict
from carve.check.explicit import ExplicitGraph
from carve.check.system import Observed, System
from carve.check.verify import _deep_chain, _on_along_the_chain
from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree
from tests.check.test_timeouts import families
from tests.check import prop
from carve.model.properties import PropertyKind


def _result(bound: int | None, states: int | None, reason: str) -> CheckResult:
    return CheckResult(prop(PropertyKind.INVARIANT, formula_text="true"), Verdict.UNKNOWN, "explicit", None, bound,
                       reason, 1.0, states)


def test_a_chain_is_a_search_that_timed_out_deep_with_few_states_per_tick() -> None:
    assert _deep_chain(_result(955, 1912, "timeout after 15 s (1912 states explored)"))
    assert not _deep_chain(_result(955, 9000, "timeout after 15 s (9000 states explored)"))  # a wide graph
    assert not _deep_chain(_result(20, 40, "timeout after 15 s (40 states explored)"))  # shallow
    assert not _deep_chain(_result(955, 1912, "the state limit max_states=20000 was reached"))
    assert not _deep_chain(_result(None, None, "one tick has more ways to go than 1.5 s could enumerate"))


def test_the_explicit_search_goes_on_along_a_deep_chain_after_the_symbolic_engines_had_their_share(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    module = families()
    path = module.write(module.binary_tree(7), tmp_path)  # type: ignore[attr-defined]
    tree = load_tree(path)
    bound, props = load_for_tree(tmp_path / "properties.yaml", tree)
    [below_top] = [p for p in props.properties if p.name == "below_top"]  # violated at tick 2^7
    graph = ExplicitGraph(System(tree, bound).with_observed(Observed.by(tree, [below_top])))
    first = _result(100, 200, "timeout after 0.1 s (200 states explored)")  # as a search cut short would say
    monkeypatch.setattr(verify_module, "DEEP_SYMBOLIC_SHARE", 0.0)  # the symbolic engines: 1 s, too short
    result = _on_along_the_chain(tree, bound, below_top, first, graph, 60.0, None, 100)
    assert (result.verdict, result.engine) == (Verdict.VIOLATED, "auto:explicit")
    assert result.trace is not None and len(result.trace.steps) - 1 == 128
    assert "the graph is a deep chain: the explicit engine went on after" in result.reason
