"""``--timeout`` is the time a property gets, translation included, on every engine.

The big tree is the random family of ``benchmarks/families.py`` at 1,200 nodes: its
translation to Z3 alone takes several seconds, so a symbolic engine can only honour a
1 s timeout by giving up while it translates. Spacer, which does not always heed z3's
interrupt, runs in a child process killed at the deadline.
"""

from __future__ import annotations

import gc
import importlib.util
import sys
import time
from pathlib import Path
from typing import Iterator

import pytest

from carve.check import pdr as pdr_module
from carve.check.pdr import pdr
from carve.check.portfolio import check
from carve.check.solver import Answer, Deadline
from carve.check.verdict import ENGINES, Verdict
from carve.check.verify import verify
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree
from carve.translate import translate
from carve.translate.budget import TranslationTimeout, translating_until

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 1.0
#: what a property may take past its timeout: 10 % and half a second
MARGIN = TIMEOUT_S * 0.1 + 0.5


def families() -> object:
    """``benchmarks/families.py`` (benchmarks is no package)."""
    name = "carve_benchmark_families"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / "families.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # its dataclasses look their module up
        spec.loader.exec_module(module)
    return sys.modules[name]


@pytest.fixture(scope="module")
def big_tree(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Tree, BoundModel, tuple[Property, ...]]]:
    module = families()
    directory = tmp_path_factory.mktemp("random")
    path = module.write(module.random_tree(1200, 1), directory)  # type: ignore[attr-defined]
    tree = load_tree(path)
    bound, props = load_for_tree(directory / "properties.yaml", tree)
    # the heap of a whole test session, not of one carve verify: its garbage collections
    # must not be what the measured times show
    gc.collect()
    gc.freeze()
    try:
        yield tree, bound, tuple(p for p in props.properties if p.name in ("safe", "planted"))
    finally:
        gc.unfreeze()


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
def test_every_property_of_a_big_tree_takes_at_most_its_timeout_on_every_engine(
        engine: str, big_tree: tuple[Tree, BoundModel, tuple[Property, ...]]) -> None:
    tree, bound, props = big_tree
    for prop in props:
        started = time.monotonic()
        [result] = verify(tree, bound, [prop], engine=engine, timeout_s=TIMEOUT_S)
        wall = time.monotonic() - started
        assert wall <= TIMEOUT_S + MARGIN, f"{prop.name} took {wall:.2f} s: {result.reason}"
        assert result.verdict is Verdict.UNKNOWN and result.seconds <= wall
        if engine in ("bmc", "kind", "pdr"):
            assert result.reason == "timed out after 1 s (translating)"


@pytest.mark.slow
def test_the_translation_stops_at_its_deadline(big_tree: tuple[Tree, BoundModel, tuple[Property, ...]]) -> None:
    tree, bound, props = big_tree
    started = time.monotonic()
    with pytest.raises(TranslationTimeout), translating_until(started + 0.3):
        translate(tree, bound, props[0])
    assert time.monotonic() - started <= 0.3 + MARGIN


def test_a_spent_deadline_makes_the_translation_stop_at_once_and_no_deadline_changes_nothing() -> None:
    path = ROOT / "trees" / "fetch_bottle.xml"
    tree = load_tree(path)
    bound, props = load_for_tree(ROOT / "properties" / "fetch_bottle.yaml", tree)
    with pytest.raises(TranslationTimeout), translating_until(time.monotonic() - 1.0):
        translate(tree, bound, props.properties[0])
    with translating_until(None):
        assert translate(tree, bound, props.properties[0]).state
    result = check(tree, bound, props.properties[0], "bmc", timeout_s=0.0)
    assert result.verdict is Verdict.UNKNOWN and result.reason == "timed out after 0 s (translating)"


def test_a_failing_spacer_process_is_reported_with_its_last_words(monkeypatch: pytest.MonkeyPatch,
                                                                    tmp_path: Path) -> None:
    module = families()
    path = module.write(module.binary_tree(2), tmp_path)  # type: ignore[attr-defined]
    tree = load_tree(path)
    bound, props = load_for_tree(tmp_path / "properties.yaml", tree)
    ts = translate(tree, bound, props.properties[0])
    monkeypatch.setattr(pdr_module, "child_deadline", lambda remaining_s: "not a time")
    outcome, proof = pdr(ts, deadline=Deadline(10.0), lemmas=[])
    assert outcome.answer is Answer.UNKNOWN and outcome.reason.startswith("Spacer failed: the Spacer process failed: ")
    assert "TypeError" in outcome.reason and proof is None


@pytest.mark.slow
def test_spacer_is_stopped_at_the_deadline_even_when_it_heeds_neither_timeout_nor_interrupt(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    module = families()
    path = module.write(module.binary_tree(5), tmp_path)  # type: ignore[attr-defined]
    tree = load_tree(path)
    bound, props = load_for_tree(tmp_path / "properties.yaml", tree)
    ts = translate(tree, bound, props.properties[0])  # below_top: violated after 32 ticks, hard for Spacer
    # the Spacer process is told it has all the time in the world: neither z3's timeout nor an interrupt
    monkeypatch.setattr(pdr_module, "child_deadline", lambda remaining_s: None)
    started = time.monotonic()
    outcome, proof = pdr(ts, deadline=Deadline(2.0), lemmas=[])
    assert time.monotonic() - started <= 2.0 + MARGIN
    assert (outcome.answer, outcome.reason, proof) == (Answer.UNKNOWN, "Spacer: timeout", None)
