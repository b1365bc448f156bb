"""Every BT.CPP 4.10 conformance case, in both tick modes, reproduced line for line.

The corpus (``core/``, ``scripting/``) was printed by BehaviorTree.CPP 4.10.0 itself;
its README gives the formats.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from carve.model.xml_loader import load_tree
from carve.runtime.machine import TickMode
from carve.runtime.scripted import load_script
from carve.runtime.tick_trace import scripted_trace

CORPUS = Path(__file__).parent
CASES = sorted(CORPUS.glob("*/case*.xml"))


def _reference(trace: Path) -> tuple[int, list[str]]:
    text = trace.read_text().splitlines()
    header = next(line for line in text if line.startswith("# ticks="))
    ticks = int(re.search(r"ticks=(\d+)", header).group(1))  # type: ignore[union-attr]
    return ticks, [line for line in text if line and not line.startswith("#")]


@pytest.mark.parametrize("mode", [TickMode.ONCE, TickMode.EXACTLY], ids=lambda m: m.value)
@pytest.mark.parametrize("case", CASES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_trace_matches_behaviortree_cpp_4_10(case: Path, mode: TickMode) -> None:
    ticks, expected = _reference(case.with_suffix(f".{mode.value}.trace"))
    actual = scripted_trace(load_tree(case), load_script(case.with_suffix(".script")), ticks, mode)
    assert actual == expected


def test_corpus_is_complete() -> None:
    assert len(CASES) == 300
