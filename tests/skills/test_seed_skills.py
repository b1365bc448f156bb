"""The seed skills, the kinematic robot they drive, and the observers of its world."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.runtime.status import Status
from carve.skills.blackboard import BlackboardServer, load_ini, parse_ini
from carve.skills.interface import NODE_ID_PARAM, Action, SkillError, thrift
from carve.skills.seed.kinematic import KinematicRobot
from carve.skills.seed.observers import SeedObserver, boolean_flags
from carve.skills.seed.remote import RemoteRobot, serve_robot
from carve.skills.seed.services import Pose
from carve.skills.seed.skills import GraspingModule, NavigationModule, PerceptionModule, SeedSkills, SpeechModule
from carve.skills.seed.world import seed_world

INI = Path(__file__).resolve().parents[2] / "trees" / "fetch_bottle.ini"
DT_S = 0.1


def robot(**robot_params: str) -> KinematicRobot:
    contents = load_ini(INI)
    contents["robot"].update(robot_params)
    return KinematicRobot(seed_world(contents, str(INI)))


def tick(server: SeedSkills, skill: str, target: str = "", resources: str = "", **params: str) -> Status:
    """One tick through the server's BT_request method, as a leaf would send it."""
    board = load_ini(INI).get(target, {})
    code = server.request_tick(thrift.ActionID(target, resources, 7), {**board, **params, NODE_ID_PARAM: skill})
    return {1: Status.RUNNING, 2: Status.SUCCESS, 3: Status.FAILURE}[code]


def ticks(server: SeedSkills, r: KinematicRobot, skill: str, n: int, **kwargs: str) -> list[str]:
    """``n`` ticks, the robot advancing one period before each but the first."""
    answers = []
    for i in range(n):
        if i:
            r.advance(DT_S)
        answers.append(tick(server, skill, **kwargs).letter)
    return answers


# --- the kinematic robot ---------------------------------------------------------------------------

def test_the_base_drives_straight_to_the_goal_at_its_speed_limit_and_stops_there() -> None:
    r = robot()
    r.base.drive_to(Pose(0.25, 0.0, 0.0))
    r.advance(0.1)
    assert r.base.pose() == Pose(0.1, 0.0, 0.0) and not r.base.reached()
    r.advance(0.1)
    r.advance(0.1)
    assert r.base.pose() == Pose(0.25, 0.0, 0.0) and r.base.reached()


def test_the_base_turns_at_most_its_turn_rate_per_period() -> None:
    r = robot(max_turn_rad_s="1.0")
    r.base.drive_to(Pose(0.0, 0.0, math.pi / 2))
    r.advance(0.5)
    assert r.base.pose().theta_rad == pytest.approx(0.5) and not r.base.reached()


def test_a_blocked_base_does_not_move() -> None:
    r = robot()
    r.base.drive_to(Pose(0.3, 0.0, 0.0))
    r.set_blocked(True)
    r.advance(0.1)
    assert r.base.pose() == Pose(0.0, 0.0, 0.0) and r.base.blocked()


def test_a_grasp_takes_its_time_and_holds_the_object_only_within_the_arms_reach() -> None:
    r = robot()
    r.base.drive_to(Pose(0.3, 0.0, 0.0))
    r.advance(0.3)
    r.arms.grasp("right_arm", "bottle")
    r.arms.grasp("left_arm", "bottle")
    r.advance(0.1)
    assert r.arms.busy("left_arm") and r.arms.holding("left_arm") == ""
    r.advance(0.1)
    assert not r.arms.busy("left_arm")
    assert (r.arms.holding("right_arm"), r.arms.holding("left_arm")) == ("", "bottle")


def test_the_detector_sees_an_object_in_its_field_of_view_and_range_only() -> None:
    r = robot()
    r.perception.look_for("bottle")
    r.advance(0.1)
    assert r.perception.searching() and not r.perception.visible("bottle")
    r.advance(0.1)
    assert not r.perception.searching() and r.perception.visible("bottle")
    turned = robot(max_turn_rad_s="100")
    turned.base.drive_to(Pose(0.0, 0.0, math.pi))
    turned.advance(0.1)
    turned.perception.look_for("bottle")
    turned.advance(0.2)
    assert not turned.perception.visible("bottle")  # behind the robot
    far = robot(camera_range_m="0.5")
    far.perception.look_for("bottle")
    far.advance(0.2)
    assert not far.perception.visible("bottle")


def test_the_same_commands_give_the_same_states_bit_for_bit() -> None:
    def poses() -> list[Pose]:
        r = robot()
        r.base.drive_to(Pose(0.7, -0.35, 1.0))
        out = []
        for _ in range(12):
            r.advance(DT_S)
            out.append(r.base.pose())
        return out

    assert poses() == poses()


# --- the skills ------------------------------------------------------------------------------------

def test_go_to_answers_running_until_the_base_reaches_the_place_then_success() -> None:
    r = robot()
    assert ticks(NavigationModule(r), r, "GoTo", 4, target="kitchen") == ["R", "R", "R", "S"]


def test_go_to_fails_when_the_way_is_blocked_but_never_on_its_first_tick() -> None:
    r = robot()
    r.set_blocked(True)
    assert ticks(NavigationModule(r), r, "GoTo", 2, target="kitchen") == ["R", "F"]


def test_a_halted_go_to_stops_the_base() -> None:
    r = robot()
    server = NavigationModule(r)
    assert ticks(server, r, "GoTo", 2, target="kitchen") == ["R", "R"]
    server.request_halt(thrift.ActionID("kitchen", "", 7), {NODE_ID_PARAM: "GoTo"})
    r.advance(DT_S)
    assert r.base.pose() == Pose(0.1, 0.0, 0.0)
    assert tick(server, "GoTo", target="kitchen") is Status.RUNNING  # the next tick starts again


def test_find_object_succeeds_when_the_detection_saw_the_object() -> None:
    r = robot()
    assert ticks(PerceptionModule(r), r, "FindObject", 3, target="bottle") == ["R", "R", "S"]
    r = robot(camera_range_m="0.1")
    assert ticks(PerceptionModule(r), r, "FindObject", 3, target="bottle") == ["R", "R", "F"]


def test_grasp_succeeds_with_the_arm_that_reaches_the_bottle_and_fails_with_the_other() -> None:
    r = robot()
    r.base.drive_to(Pose(0.3, 0.0, 0.0))
    r.advance(0.3)
    grasping = GraspingModule(r)
    assert ticks(grasping, r, "Grasp", 3, target="bottle", resources="right_arm") == ["R", "R", "F"]
    assert ticks(grasping, r, "Grasp", 3, target="bottle", resources="left_arm") == ["R", "R", "S"]
    assert ticks(grasping, r, "Release", 2, resources="left_arm") == ["R", "S"]
    assert r.arms.holding("left_arm") == ""


def test_ask_for_help_succeeds_once_the_request_is_said() -> None:
    r = robot()
    assert ticks(SpeechModule(r), r, "AskForHelp", 2) == ["R", "S"]
    assert r.speech.help_asked()


def test_a_skill_without_its_parameters_or_arm_answers_a_skill_error() -> None:
    r = robot()
    with pytest.raises(SkillError, match="the place 'nowhere' has no 'x' on the blackboard"):
        tick(NavigationModule(r), "GoTo", target="nowhere")
    with pytest.raises(SkillError, match="Grasp needs resources=right_arm or left_arm, not 'both'"):
        tick(GraspingModule(r), "Grasp", target="bottle", resources="both")


def test_a_server_serves_only_its_skills() -> None:
    with pytest.raises(SkillError, match="serves GoTo, not 'Grasp'"):
        tick(NavigationModule(robot()), "Grasp", target="bottle", resources="right_arm")
    with pytest.raises(ValueError, match="no seed skill 'Fly'"):
        SeedSkills(robot(), ["Fly"])


def test_a_skill_given_no_robot_service_address_says_how_to_get_one() -> None:
    with pytest.raises(ValueError, match=r"carve run fills in \"\$\{robot\}\""):
        NavigationModule("${robot}")


# --- the world: ini, observers, the robot over Thrift ---------------------------------------------

def test_the_world_is_read_from_the_blackboard_file() -> None:
    world = seed_world(load_ini(INI), str(INI))
    assert world.places["kitchen"] == Pose(0.3, 0.0, 0.0) and world.objects["bottle"] == (0.7, 0.25, 0.8)
    assert (world.robot.start, world.robot.max_speed_m_s, world.robot.grasp_s) == ("home", 1.0, 0.2)


@pytest.mark.parametrize("text, message", [
    ("[robot]\nstart attic\n[home]\nx 0\ny 0\ntheta 0\n", "the robot starts at 'attic', which is not a place"),
    ("[home]\nx 0\ny zero\ntheta 0\n", r"\[home\] y is not a number"),
    ("[home]\nx 0\ny 0\ntheta 0\n[robot]\nwarp 9\n", r"\[robot\] has no parameter 'warp'"),
    ("[home]\nx 0\ny 0\ntheta 0\n[robot]\ngrasp_s 0\n", r"\[robot\] grasp_s must be positive"),
])
def test_a_bad_world_is_an_error_naming_the_file(text: str, message: str) -> None:
    with pytest.raises(CarveError, match=message) as caught:
        seed_world(parse_ini(text, "w.ini"), "w.ini")
    assert str(caught.value).startswith("w.ini: error:")


def test_the_observer_reports_the_place_within_tolerance_or_the_one_last_left() -> None:
    r = robot()
    contents = load_ini(INI)
    board = BlackboardServer(contents)
    observer = SeedObserver(r, r.world, board, boolean_flags(contents))
    assert observer.observe() == {"robot_at": "home", "path_blocked": False, "holding": "nothing",
                                  "help_asked": False, "bottle_held": False, "bottle_visible": False,
                                  "bottle_found": False}
    r.base.drive_to(Pose(0.3, 0.0, 0.0))
    r.advance(0.1)
    assert observer.observe()["robot_at"] == "home"  # on the way
    r.advance(0.2)
    board.setData("bottle", {"found": "true"})
    world = observer.observe()
    assert (world["robot_at"], world["bottle_found"]) == ("kitchen", True)


def test_the_observer_says_when_it_cannot_read_the_blackboard() -> None:
    from carve.runtime.monitoring.world import ObservationError

    class Down:
        def getData(self, target: str) -> dict[str, str]:
            raise ConnectionRefusedError("connection refused")

    r = robot()
    with pytest.raises(ObservationError, match="cannot read the flags of 'bottle' from the blackboard"):
        SeedObserver(r, r.world, Down(), (("bottle", "found"),)).observe()


def test_a_remote_robot_answers_as_the_robot_itself() -> None:
    local = robot()
    server = serve_robot(local)
    try:
        remote = RemoteRobot(str(server.address))
        remote.perception.look_for("bottle")
        local.advance(0.2)
        assert remote.perception.visible("bottle") and not remote.perception.searching()
        remote.base.drive_to(Pose(0.3, 0.0, 0.0))
        local.advance(0.3)
        assert remote.base.pose() == local.base.pose() == Pose(0.3, 0.0, 0.0) and remote.base.reached()
        remote.arms.grasp("left_arm", "bottle")
        local.advance(0.2)
        assert remote.arms.holding("left_arm") == "bottle" and not remote.arms.busy("left_arm")
        remote.speech.ask_for_help("help")
        assert remote.speech.speaking() and not remote.speech.help_asked()
        remote.close()
    finally:
        server.close()


def test_a_remote_robot_whose_service_is_gone_raises_a_robot_service_error() -> None:
    from carve.skills.seed.remote import RobotServiceError
    from tests.skills.helpers import free_port

    remote = RemoteRobot(f"127.0.0.1:{free_port()}", timeout_s=0.2)
    with pytest.raises(RobotServiceError, match="did not answer base_pose"):
        remote.base.pose()
    server = NavigationModule(remote)
    with pytest.raises(SkillError, match="on_tick raised RobotServiceError"):
        server.request_tick(Action("kitchen", "", 7).struct(), {"x": "0", "y": "0", "theta": "0"})
