"""Test helpers: small trees written inline, ticked with scripted leaves."""

from __future__ import annotations

from carve.model.ir import Tree
from carve.model.xml_loader import load_tree_string
from carve.runtime.machine import TickMode
from carve.runtime.scripted import parse_script_text
from carve.runtime.tick_trace import scripted_trace


def tree(body: str, *subtrees: str) -> Tree:
    """A v4 document whose main tree is ``body``; ``subtrees`` are further <BehaviorTree>s."""
    return load_tree_string(
        '<root BTCPP_format="4" main_tree_to_execute="Main">'
        f'<BehaviorTree ID="Main">{body}</BehaviorTree>{"".join(subtrees)}</root>'
    )


def trace(body: str, script: str, ticks: int, mode: str = "once", *subtrees: str, period_ms: int = 100) -> list[str]:
    """The conformance-format trace of ``ticks`` root ticks."""
    return scripted_trace(tree(body, *subtrees), parse_script_text(script), ticks, TickMode(mode), period_ms)
