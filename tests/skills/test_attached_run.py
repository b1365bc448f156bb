"""``carve run --skills remote --registry``: a tree against skill servers that already run.

The servers are the session's ``carve skills serve`` processes (tests/skills/conftest.py);
the run starts none, finds them through the registry file or the name service, ticks on
the wall clock, and leaves them running.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

import pytest

from carve.runtime.monitoring.world import ObservationError
from carve.runtime.trace import format_step, read_jsonl
from carve.skills.blackboard import BlackboardServer
from carve.skills.interface import thrift
from carve.skills.seed.observers import BlackboardClient, FlagObserver, boolean_flags
from carve.skills.serve import ROBOT_SERVICE, Serving, load_config, serve_config
from carve.skills.transport import Address
from tests.cli import run_carve
from tests.skills.helpers import call, free_port

MISSION = """<root BTCPP_format="4"><BehaviorTree ID="Main"><Sequence>
  <GoTo name="go" serverPort="/go" target="kitchen"/>
  <Walk name="walk" serverPort="/walk" target="kitchen"/>
  <SetCondition name="mark" serverPort="/blackboard" target="bottle" flag="found"/>
  <CheckCondition name="check" serverPort="/blackboard" target="bottle" flag="found"/>
</Sequence></BehaviorTree></root>
"""


@pytest.fixture
def mission(tmp_path: Path, served: Serving) -> Iterator[Path]:
    path = tmp_path / "mission.xml"
    path.write_text(MISSION)
    yield path
    call(thrift.BlackBoardWrapper, served.addresses["/blackboard"], "resetData")


def attached_run(mission: Path, registry: str) -> tuple[int, str, list[str]]:
    trace = mission.with_suffix(".jsonl")
    code, out, err = run_carve("run", str(mission), "--skills", "remote", "--registry", registry,
                               "--trace-out", str(trace), "--period-ms", "50")
    return code, out + err, [format_step(step) for step in read_jsonl(trace).steps[1:]] if trace.exists() else []


def test_a_run_finds_running_servers_through_their_registry_file_and_leaves_them_running(
        mission: Path, served: Serving) -> None:
    assert served.config.registry_file is not None
    code, out, steps = attached_run(mission, str(served.config.registry_file))
    assert code == 0, out
    assert steps[0] == "1 RUNNING go:S walk:R" and steps[-1].endswith("walk:S mark:S check:S")
    assert f"(remote skills found through {served.config.registry_file}, no properties)" in out
    assert "on the wall clock" in out and "satisfied propagation:/walk" in out
    assert "   0 initial state: bedroom_reachable=false, bottle_found=false, kitchen_reachable=true" in out
    assert all(process.is_alive() for process in served.processes.values())
    assert call(thrift.BlackBoardWrapper, served.addresses["/blackboard"], "getData", "bottle") == {"found": "true"}


def test_a_run_finds_running_servers_through_the_name_service(mission: Path, served: Serving) -> None:
    code, out, steps = attached_run(mission, str(served.nameserver))
    assert code == 0, out
    assert steps[-1].endswith("SUCCESS walk:S mark:S check:S")


def test_a_name_service_nobody_answers_and_an_unknown_server_are_bad_input(mission: Path, served: Serving) -> None:
    nowhere = Address("127.0.0.1", free_port())
    code, out, _ = attached_run(mission, str(nowhere))
    assert code == 2 and f"the name service at {nowhere} cannot be reached" in out
    mission.write_text(MISSION.replace('serverPort="/walk"', 'serverPort="/wlak"'))
    code, out, _ = attached_run(mission, str(served.nameserver))
    assert code == 2 and "no skill server is registered as '/wlak'" in out and "did you mean '/walk'?" in out


def test_registry_options_that_do_not_fit_are_bad_input(mission: Path) -> None:
    code, _, err = run_carve("run", str(mission), "--registry", "skills.registry.yaml")
    assert code == 2 and "--registry finds skill servers that already run" in err and "--skills remote" in err
    code, _, err = run_carve("run", str(mission), "--skills", "remote", "--registry", "r.yaml", "--fault",
                             "grasp_slip")
    assert code == 2 and "--fault is about the skills and robot carve run starts" in err


def test_the_flag_observer_reads_the_blackboards_boolean_flags_and_says_when_it_cannot() -> None:
    contents = {"bottle": {"found": "false", "pose": "1 2 0"}, "door": {"open": "TRUE"}}
    board = BlackboardServer(contents)
    observer = FlagObserver(board, boolean_flags(contents))
    assert observer.observe() == {"bottle_found": False, "door_open": True}
    board.setData("bottle", {"found": "true"})
    assert observer.observe()["bottle_found"] is True
    gone = FlagObserver(BlackboardClient(Address("127.0.0.1", free_port()), 0.2), (("bottle", "found"),))
    with pytest.raises(ObservationError, match="cannot read the flags of 'bottle' from the blackboard"):
        gone.observe()


ROOT = Path(__file__).resolve().parents[2]


def test_a_run_against_served_seed_skills_and_their_own_robot_fetches_the_bottle_with_every_monitor_satisfied(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    with serve_config(load_config("trees/fetch_bottle.skills.yaml"), "kinematic") as serving:
        assert ROBOT_SERVICE in serving.addresses and ROBOT_SERVICE not in serving.processes
        first = run_carve("run", "trees/fetch_bottle.xml", "--skills", "remote", "--registry", str(serving.nameserver),
                          "--trace-out", str(tmp_path / "first.jsonl"), "--quiet")
        again = run_carve("run", "trees/fetch_bottle.xml", "--skills", "remote", "--registry", str(serving.nameserver),
                          "--trace-out", str(tmp_path / "again.jsonl"), "--quiet")
    code, out, err = first
    assert code == 0, out + err
    assert "monitors: 23 satisfied, 0 violated, 0 pending" in out and "on the wall clock" in out
    # the robot is the servers': the next run finds it where the last one left it
    code, out, _ = again
    assert code == 1 and "world at tick 0: the run starts with robot_at=kitchen; the contracts start it at home" in out


def test_serving_skills_that_take_the_robot_needs_the_blackboard_file_of_its_world(tmp_path: Path) -> None:
    config = tmp_path / "skills.yaml"
    config.write_text("nameserver: 0\nservers:\n  - {name: /speech, class: \"carve.skills.seed.skills:SpeechModule\", "
                      "args: {robot: \"${robot}\"}}\n")
    code, _, err = run_carve("skills", "serve", str(config), "--robot", "kinematic")
    assert code == 2
    assert f"{config}:3" in err and "a server takes the robot, whose world (places, objects) is read from the " \
                                   "blackboard's file, and there is none" in err
