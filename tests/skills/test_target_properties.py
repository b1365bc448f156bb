"""The blackboard properties of a leaf's target: fetched once per target and root tick, never stale."""

from __future__ import annotations

from typing import Any

from carve.runtime.executor import Executor, TickRecord
from carve.runtime.machine import LeafEvent
from carve.runtime.status import Status
from carve.skills.blackboard import BlackboardServer
from carve.skills.interface import Action
from carve.skills.local import LocalLeaves
from carve.skills.tick_server import Params, TickServer
from tests.skills.helpers import run, tree


class Seen(TickServer):
    """Notes the ``found`` property each tick was sent; SUCCESS, or RUNNING with the port ``run``."""

    def __init__(self) -> None:
        super().__init__()
        self.found: list[str] = []

    def on_tick(self, action: Action, params: Params) -> Status:
        self.found.append(params.get("found", "?"))
        return Status.RUNNING if params.get("run") == "true" else Status.SUCCESS


class CountingLeaves(LocalLeaves):
    """Notes the targets whose properties the leaves fetch."""

    def __init__(self, board: BlackboardServer, seen: Seen) -> None:
        super().__init__({"/blackboard": board, "/seen": seen})
        self.fetched: list[str] = []

    def _request(self, server: str, method: str, *args: Any) -> Any:
        if method == "getData":
            self.fetched.append(args[0])
        return super()._request(server, method, *args)


def _leaves() -> tuple[CountingLeaves, BlackboardServer, Seen]:
    board, seen = BlackboardServer({"bottle": {"found": "false"}, "cup": {"found": "false"}}), Seen()
    return CountingLeaves(board, seen), board, seen


def test_a_target_is_fetched_once_per_root_tick_and_a_set_condition_is_seen_by_the_next_leaf() -> None:
    leaves, board, seen = _leaves()
    mission = tree("""<Sequence>
      <Seen serverPort="/seen" target="bottle"/>
      <Seen serverPort="/seen" target="cup"/>
      <Seen serverPort="/seen" target="bottle"/>
      <SetCondition serverPort="/blackboard" target="bottle" flag="found"/>
      <Seen serverPort="/seen" target="bottle"/>
      <CheckCondition serverPort="/blackboard" target="bottle" flag="found"/>
      <Seen serverPort="/seen" target="bottle"/>
      <Seen serverPort="/seen" target="cup"/>
    </Sequence>""")
    summary = Executor(mission, leaves).run()
    assert summary.outcome == "SUCCESS" and summary.ticks == 1
    assert seen.found == ["false", "false", "false", "true", "true", "false"]
    assert leaves.fetched == ["bottle", "cup", "bottle", "cup"]  # again after the write, not after the check


def test_a_reset_condition_is_seen_too_and_every_root_tick_fetches_again() -> None:
    leaves, board, seen = _leaves()
    mission = tree("""<ReactiveSequence>
      <Seen serverPort="/seen" target="bottle"/>
      <ResetCondition serverPort="/blackboard" target="bottle" flag="found"/>
      <Seen serverPort="/seen" target="bottle" run="true"/>
    </ReactiveSequence>""")

    class WriteBetweenTicks:
        def on_tick(self, record: TickRecord) -> None:
            board.setData("bottle", {"found": "true"})  # a skill's own write, between two root ticks

        def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
            pass

    Executor(mission, leaves, observers=[WriteBetweenTicks()], max_ticks=2).run()
    assert seen.found == ["false", "false", "true", "false"]
    assert leaves.fetched == ["bottle", "bottle", "bottle", "bottle"]


def test_leaves_ticked_outside_an_executor_fetch_their_target_at_every_tick() -> None:
    leaves, board, seen = _leaves()
    mission = tree("""<Sequence>
      <Seen serverPort="/seen" target="bottle"/>
      <Seen serverPort="/seen" target="bottle"/>
    </Sequence>""")
    assert run(mission, leaves, 1) == ["1 SUCCESS Seen:S Seen:S"]
    assert leaves.fetched == ["bottle", "bottle"]
