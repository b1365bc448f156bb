"""In-process skills: the same TickServer classes and the same trace as over the network."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from carve.runtime.status import Status
from carve.skills.blackboard import BlackboardServer, parse_ini
from carve.skills.client import RemoteLeaves
from carve.skills.faults import FaultKind
from carve.skills.local import IN_PROCESS, LocalLeaves
from carve.skills.registry import UnknownServer
from carve.skills.registry import FileRegistry
from carve.skills.serve import Serving
from carve.skills.interface import thrift
from carve.skills.tick_server import TickServer
from tests.skills.conftest import BLACKBOARD_INI
from tests.skills.example_skills import Countdown, Echo, Explode, GoTo
from tests.skills.helpers import Context, call, leaf, run, tree

MISSION = tree("""
  <Sequence>
    <Fallback>
      <CheckCondition serverPort="/blackboard" target="bottle" flag="found"/>
      <Sequence>
        <GoTo serverPort="/go" target="bedroom" resources="base" _onFailure="lost := true"/>
        <SetCondition serverPort="/blackboard" target="bottle" flag="found"/>
      </Sequence>
      <Sequence>
        <Countdown serverPort="/countdown" target="bottle" resources="right_arm"/>
        <SetCondition serverPort="/blackboard" target="bottle" flag="found"/>
      </Sequence>
    </Fallback>
    <Echo serverPort="/echo" answer="SUCCESS"/>
    <Explode serverPort="/explode" _skipIf="lost != true" _onFailure="lost := false"/>
  </Sequence>""")


def local_skills() -> dict[str, TickServer]:
    return {"/blackboard": BlackboardServer(parse_ini(BLACKBOARD_INI)), "/go": GoTo(), "/countdown": Countdown(n=3),
            "/explode": Explode(), "/echo": Echo()}


def test_local_and_remote_skills_give_the_same_trace_and_the_same_faults(registry: FileRegistry,
                                                                        served: Serving) -> None:
    local = LocalLeaves(local_skills())
    with RemoteLeaves(registry) as remote:
        remote.check(MISSION)
        local.check(MISSION)
        remote_trace = run(MISSION, remote, 5)
        remote_faults = remote.take_faults()
    local_trace = run(MISSION, local, 5)
    assert local_trace == remote_trace == [
        "1 RUNNING CheckCondition:F GoTo:F Countdown:R",
        "2 RUNNING Countdown:R",
        "3 FAILURE Countdown:S SetCondition:S Echo:S Explode:F",
        "4 SUCCESS CheckCondition:S Echo:S",
        "5 SUCCESS CheckCondition:S Echo:S",
    ]
    local_faults = local.take_faults()
    assert [(f.server, f.uid, f.kind, f.message.replace("/explode", "Explode")) for f in remote_faults] == \
        [(f.server, f.uid, f.kind, f.message) for f in local_faults]
    assert {f.address for f in local_faults} == {IN_PROCESS}
    call(thrift.BlackBoardWrapper, served.addresses["/blackboard"], "resetData")


def test_local_skills_get_the_blackboard_properties_and_the_leaf_ports_as_params() -> None:
    seen: list[dict[str, str]] = []

    class Spy(TickServer):
        def on_tick(self, action: object, params: dict[str, str]) -> Status:  # type: ignore[override]
            seen.append(dict(params))
            params.clear()  # a copy: the halt still gets the tick's params
            return Status.RUNNING

        def on_halt(self, action: object, params: dict[str, str]) -> None:  # type: ignore[override]
            seen.append(dict(params))

    board = BlackboardServer({"bottle": {"found": "false", "speed": "1"}})
    leaves = LocalLeaves({"/spy": Spy(), "/blackboard": board})
    context = Context(leaf('<Grasp serverPort="/spy" target="bottle" resources="arm" speed="{speed}" fast="true"/>'),
                      {"speed": 0.5})
    assert leaves.tick(context) is Status.RUNNING
    leaves.halt(context)
    expected = {"found": "false", "speed": "0.5", "fast": "true", "_node_id": "Grasp"}
    assert seen == [expected, expected]


def test_a_local_skill_that_blocks_is_timed_like_a_remote_one() -> None:
    leaves = LocalLeaves({"/echo": Echo()}, blackboard=None)
    leaves.tick(Context(leaf('<Echo serverPort="/echo" delay_s="0.02"/>')))
    (timing,) = leaves.take_timings()
    assert timing.server_s is not None and timing.server_s >= 0.02 and timing.latency_s >= timing.server_s


def test_an_unknown_local_server_is_a_fault_listing_the_known_names() -> None:
    leaves = LocalLeaves({"/go": GoTo()}, blackboard=None)
    assert leaves.tick(Context(leaf('<GoTo serverPort="/og"/>'))) is Status.FAILURE
    (fault,) = leaves.take_faults()
    assert fault.kind is FaultKind.UNKNOWN_SERVER and "did you mean '/go'?" in fault.message
    assert time.time_ns() >= fault.at_ns


def test_check_finds_every_server_of_the_seed_mission_before_it_runs() -> None:
    from carve.model.xml_loader import load_tree

    path = Path(__file__).resolve().parents[2] / "trees" / "fetch_bottle.xml"
    mission = load_tree(path)
    names = ("/blackboard", "/perception_module", "/navigation_module", "/grasping_module", "/speech_module")
    LocalLeaves({name: GoTo() for name in names}).check(mission)
    with pytest.raises(UnknownServer) as error:
        LocalLeaves({name: GoTo() for name in names[:-1]}).check(mission)
    assert str(error.value).startswith(f"{path}:22: error: no skill server is registered as '/speech_module'")


def test_a_server_port_may_be_the_default_of_the_tree_nodes_model() -> None:
    from carve.model.xml_loader import load_tree_string

    mission = load_tree_string(
        '<root BTCPP_format="4"><BehaviorTree ID="Main"><GoTo target="kitchen"/></BehaviorTree>'
        '<TreeNodesModel><Action ID="GoTo"><input_port name="target"/>'
        '<input_port name="serverPort" default="/navigation_module"/></Action></TreeNodesModel></root>')
    with pytest.raises(UnknownServer, match="'/navigation_module'"):
        LocalLeaves({"/go": GoTo()}, blackboard=None).check(mission)
    leaves = LocalLeaves({"/navigation_module": GoTo()}, blackboard=None)
    leaves.check(mission)
    assert run(mission, leaves, 1) == ["1 SUCCESS GoTo:S"]
