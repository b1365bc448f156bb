"""Hypothesis strategies: random BT.CPP trees over scripted leaves, and their scripts."""

from __future__ import annotations

from hypothesis import strategies as st

CONTROLS = ("Sequence", "SequenceWithMemory", "ReactiveSequence", "Fallback", "ReactiveFallback", "ParallelAll")
DECORATORS = ("Inverter", "ForceSuccess", "ForceFailure", "KeepRunningUntilFailure")


@st.composite
def tree_xml(draw: st.DrawFn, max_leaves: int = 12) -> tuple[str, list[str]]:
    """A random tree body and the names of its leaves (L1, L2, ...)."""
    names: list[str] = []

    def leaf() -> str:
        names.append(f"L{len(names) + 1}")
        return f'<A{draw(st.integers(1, 3))} name="{names[-1]}"/>'

    def node(depth: int) -> str:
        if depth >= 3 or len(names) >= max_leaves or draw(st.integers(0, 3)) == 0:
            return leaf()
        kind = draw(st.sampled_from(CONTROLS + DECORATORS + ("Parallel", "IfThenElse", "WhileDoElse", "Repeat",
                                                            "RetryUntilSuccessful", "RunOnce")))
        if kind in CONTROLS:
            children = [node(depth + 1) for _ in range(draw(st.integers(1, 3)))]
            return f"<{kind}>{''.join(children)}</{kind}>"
        if kind == "Parallel":
            children = [node(depth + 1) for _ in range(draw(st.integers(1, 3)))]
            success = draw(st.integers(1, len(children)))
            failure = draw(st.integers(1, len(children)))
            return f'<Parallel success_count="{success}" failure_count="{failure}">{"".join(children)}</Parallel>'
        if kind in ("IfThenElse", "WhileDoElse"):
            children = [leaf()] + [node(depth + 1) for _ in range(draw(st.integers(1, 2)))]
            return f"<{kind}>{''.join(children)}</{kind}>"
        if kind == "Repeat":
            return f'<Repeat num_cycles="{draw(st.integers(0, 3))}">{node(depth + 1)}</Repeat>'
        if kind == "RetryUntilSuccessful":
            return f'<RetryUntilSuccessful num_attempts="{draw(st.integers(0, 3))}">{node(depth + 1)}</RetryUntilSuccessful>'
        if kind == "RunOnce":
            return f'<RunOnce then_skip="false">{node(depth + 1)}</RunOnce>'
        return f"<{kind}>{node(depth + 1)}</{kind}>"

    return node(0), names


@st.composite
def leaf_script(draw: st.DrawFn, names: list[str]) -> str:
    lines = []
    for name in names:
        results = draw(st.lists(st.sampled_from("SFR"), min_size=1, max_size=5))
        cycle = " *" if draw(st.booleans()) else ""
        lines.append(f"{name}: {', '.join(results)}{cycle}")
    halt = draw(st.integers(0, 6))
    if halt:
        lines.append(f"@halt {halt}")
    return "\n".join(lines)
