"""Which runner gives each node type its semantics.

Register a custom control node or decorator with both :func:`carve.model.registry.register`
(so the loader accepts it) and :func:`register_runner` (so it can be ticked).
"""

from __future__ import annotations

from typing import Callable

from carve.model.ir import Node
from carve.runtime.machine import Machine
from carve.runtime.nodes import branching, decorators, leaves, parallel, sequences, timers
from carve.runtime.nodes.base import Runner

RunnerFactory = Callable[[Node, Machine, list[Runner]], Runner]

_RUNNERS: dict[str, RunnerFactory] = {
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
    "BlackboardCheckInt": decorators.BlackboardCheckRunner,
    "BlackboardCheckDouble": decorators.BlackboardCheckRunner,
    "BlackboardCheckString": decorators.BlackboardCheckRunner,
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
    _RUNNERS[f"Switch{_n}"] = branching.SwitchRunner


def register_runner(node_id: str, factory: RunnerFactory) -> None:
    """Give the node type ``node_id`` its tick semantics (replacing an earlier one)."""
    _RUNNERS[node_id] = factory


def runner_factory(node_id: str) -> RunnerFactory | None:
    return _RUNNERS.get(node_id)

# Nav2's node library registers its runners on import.
from carve.runtime.nodes import nav2  # noqa: E402,F401
