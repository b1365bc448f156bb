"""Which runner gives each node type its semantics, under BT.CPP 4.10 and under 3.8.

The tables are explicit: BT.CPP 4.10's built-ins, the node types BT.CPP 3.8 has and
ticks differently (or 4.10 does not have), and the node libraries (Nav2's). A node type
missing from a semantics' table does not exist in that BT.CPP.

A project's own control nodes and decorators come from a plugin (:mod:`carve.plugins`):
:func:`extended` gives them their runners for one command, as
:func:`carve.model.registry.extended` makes the loader accept them.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Callable, Iterator, Mapping

from carve.model.ir import Node
from carve.runtime.machine import Machine
from carve.model.semantics import Semantics
from carve.runtime.nodes import branching, decorators, leaves, loops, nav2, parallel, sequences, timers
from carve.runtime.nodes.base import Runner

RunnerFactory = Callable[[Node, Machine, list[Runner]], Runner]

_BTCPP_4_10: dict[str, RunnerFactory] = {
    "Sequence": sequences.SequenceRunner,
    "SequenceWithMemory": sequences.SequenceWithMemoryRunner,
    "AsyncSequence": sequences.AsyncSequenceRunner,
    "ReactiveSequence": sequences.ReactiveSequenceRunner,
    "Fallback": sequences.FallbackRunner,
    "FallbackStar": sequences.FallbackRunner,  # v3: a Fallback whose halt resets the index
    "AsyncFallback": sequences.AsyncFallbackRunner,
    "ReactiveFallback": sequences.ReactiveFallbackRunner,
    "Parallel": parallel.ParallelRunner,
    "ParallelAll": parallel.ParallelAllRunner,
    "IfThenElse": branching.IfThenElseRunner,
    "WhileDoElse": branching.WhileDoElseRunner,
    "TryCatch": branching.TryCatchRunner,
    "Inverter": decorators.InverterRunner,
    "ForceSuccess": decorators.ForceSuccessRunner,
    "ForceFailure": decorators.ForceFailureRunner,
    "Repeat": decorators.RepeatRunner,
    "RetryUntilSuccessful": decorators.RetryRunner,
    "KeepRunningUntilFailure": decorators.KeepRunningUntilFailureRunner,
    "RunOnce": decorators.RunOnceRunner,
    "Precondition": decorators.PreconditionRunner,
    "SubTree": decorators.SubTreeRunner,
    "Timeout": timers.TimeoutRunner,
    "Delay": timers.DelayRunner,
    "Sleep": timers.SleepRunner,
    "AlwaysSuccess": leaves.AlwaysSuccessRunner,
    "AlwaysFailure": leaves.AlwaysFailureRunner,
    "Script": leaves.ScriptRunner,
    "ScriptCondition": leaves.ScriptRunner,
    "SetBlackboard": leaves.SetBlackboardRunner,
    "UnsetBlackboard": leaves.UnsetBlackboardRunner,
}
for _n in range(2, 7):
    _BTCPP_4_10[f"Switch{_n}"] = branching.SwitchRunner

#: BT.CPP 3.8's node types: 4.10's, less those 3.8 does not have, with its own ticks.
_BTCPP_3_8: dict[str, RunnerFactory] = {
    node_id: factory for node_id, factory in _BTCPP_4_10.items()
    if node_id not in ("SequenceWithMemory", "AsyncSequence", "AsyncFallback", "ParallelAll", "TryCatch",
                       "RunOnce", "Precondition", "Sleep", "Script", "ScriptCondition", "UnsetBlackboard")
} | {
    "SequenceWithMemory": sequences.SequenceStarRunner,
    "ReactiveSequence": sequences.ReactiveSequenceV3Runner,
    "ReactiveFallback": sequences.ReactiveFallbackV3Runner,
    "Repeat": decorators.RepeatV3Runner,
    "RetryUntilSuccessful": decorators.RetryV3Runner,
    "BlackboardCheckInt": decorators.BlackboardCheckRunner,
    "BlackboardCheckDouble": decorators.BlackboardCheckRunner,
    "BlackboardCheckString": decorators.BlackboardCheckRunner,
    "BlackboardCheckBool": decorators.BlackboardCheckRunner,
    "Delay": timers.DelayV3Runner,
}

# BT.CPP 4's loops and entry-update nodes (3.8 has none of them).
_BTCPP_4_10.update(loops.RUNNERS)
# Node libraries: Nav2's nodes exist under both (Humble runs BT.CPP 3.8, Jazzy 4.x).
for _table in (_BTCPP_4_10, _BTCPP_3_8):
    _table.update(nav2.RUNNERS)

_TABLES = {Semantics.BTCPP_4_10: _BTCPP_4_10, Semantics.BTCPP_3_8: _BTCPP_3_8}


def register_runner(node_id: str, factory: RunnerFactory, semantics: Semantics | None = None) -> None:
    """Give the node type ``node_id`` its tick semantics (replacing an earlier one) under
    ``semantics`` (None: under both)."""
    for which, table in _TABLES.items():
        if semantics is None or semantics is which:
            table[node_id] = factory


@contextmanager
def extended(runners: Mapping[str, RunnerFactory]) -> Iterator[None]:
    """Within the block ``runners`` (a plugin's, by node ID) tick their node types under
    every semantics; after it, only the runners there were before."""
    saved = {which: dict(table) for which, table in _TABLES.items()}
    for node_id, factory in runners.items():
        register_runner(node_id, factory)
    try:
        yield
    finally:
        for which, table in _TABLES.items():
            table.clear()
            table.update(saved[which])


def runner_factory(node_id: str, semantics: Semantics = Semantics.BTCPP_4_10) -> RunnerFactory | None:
    return _TABLES[semantics].get(node_id)


def semantics_of(node_id: str) -> tuple[Semantics, ...]:
    """The semantics under which ``node_id`` can be ticked."""
    return tuple(which for which, table in _TABLES.items() if node_id in table)
