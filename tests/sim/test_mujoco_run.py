"""``carve run`` on the MuJoCo robot: the kitchen mission end to end, its faults, its monitors, its trace.

Every run is headless and in lock-step with the physics (a few seconds each); a watchdog
ends a hung test.
"""

from __future__ import annotations

import faulthandler
import io
import sys
from pathlib import Path
from typing import Iterator

import pytest

from carve.runtime.executor import TickRecord
from carve.runtime.machine import LeafEvent
from carve.runtime.run import Run, RunOptions, RunResult
from carve.runtime.trace import read_jsonl
from carve.sim.predicates import LIFTED_M
from carve.sim.robot import MujocoRobot
from tests.cli import run_carve

pytestmark = pytest.mark.mujoco

ROOT = Path(__file__).resolve().parents[2]
TREE = "trees/fetch_bottle.xml"
INI = ROOT / "trees" / "fetch_bottle.ini"
EARLY = {"carve.skills.seed.skills:GraspingModule": "tests.sim.skills:EarlyGrasping"}
WATCHDOG_S = 120.0


@pytest.fixture(autouse=True)
def at_the_root(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.chdir(ROOT)
    faulthandler.dump_traceback_later(WATCHDOG_S, exit=True, file=sys.stderr)
    yield
    faulthandler.cancel_dump_traceback_later()


def carve(*args: str) -> tuple[int, str, str]:
    return run_carve(*args)


def ini_with_bottle_at(tmp_path: Path, y_m: float) -> Path:
    """trees/fetch_bottle.ini with the bottle at ``y_m`` on the counter."""
    text = INI.read_text()
    assert "\ny 0.25\n" in text
    path = tmp_path / "fetch_bottle.ini"
    path.write_text(text.replace("\ny 0.25\n", f"\ny {y_m}\n"))
    return path


def skills_config(tmp_path: Path, replace: dict[str, str]) -> Path:
    text = (ROOT / "trees" / "fetch_bottle.skills.yaml").read_text()
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "skills.yaml"
    path.write_text(text.replace("ini: fetch_bottle.ini", f"ini: {INI}"))
    return path


class Phases:
    """After every tick: the phase of each arm's controller (what the physics was doing)."""

    def __init__(self) -> None:
        self.run: Run | None = None
        self.by_tick: dict[int, dict[str, str]] = {}

    def on_tick(self, record: TickRecord) -> None:
        assert self.run is not None and isinstance(self.run.robot, MujocoRobot)
        self.by_tick[record.tick] = {arm: c.phase for arm, c in self.run.robot.arm_controllers.items()}

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
        pass


def run(tmp_path: Path, phases: Phases | None = None, **options: object) -> tuple[RunResult, str]:
    out = io.StringIO()
    settings = RunOptions(TREE, trace_out=str(tmp_path / "run.jsonl"), quiet=True, **options)  # type: ignore[arg-type]
    the_run = Run(settings, out, out)
    the_run.prepare()
    with the_run:
        if phases is not None:
            phases.run = the_run
            the_run.observers.append(phases)
        result = the_run.execute()
    return result, out.getvalue()


def leaf_events(result: RunResult) -> list[tuple[int, str]]:
    return [(step.tick, str(event)) for step in result.steps for event in step.events]


def world(result: RunResult) -> dict[str, object]:
    return dict(result.steps[-1].world)


# --- the mission -----------------------------------------------------------------------------------------

def test_the_mission_fetches_the_bottle_with_the_left_arm_when_the_right_cannot_reach_it(tmp_path: Path) -> None:
    result, out = run(tmp_path)
    assert result.exit_code == 0 and result.summary.outcome == "SUCCESS", out
    events = [event for _, event in leaf_events(result)]
    assert "grasp_right:F" in events and events[-1] == "grasp_left:S"
    assert world(result)["holding"] == "left_arm" and world(result)["bottle_held"] is True
    assert not result.violations and "0 violated, 0 pending" in out
    assert 15 <= result.summary.ticks <= 35  # the physics takes its time: more than the kinematic robot's 10


def test_the_mission_fetches_the_bottle_with_the_right_arm_when_it_stands_on_the_right(tmp_path: Path) -> None:
    result, out = run(tmp_path, blackboard=str(ini_with_bottle_at(tmp_path, -0.25)))
    assert result.exit_code == 0, out
    events = [event for _, event in leaf_events(result)]
    assert events[-1] == "grasp_right:S" and not any(event.startswith("grasp_left") for event in events)
    assert world(result)["holding"] == "right_arm" and not result.violations


def test_the_base_holds_its_pose_while_the_arm_grasps(tmp_path: Path) -> None:
    the_run = Run(RunOptions(TREE, trace_out=str(tmp_path / "run.jsonl"), quiet=True), io.StringIO(), io.StringIO())
    the_run.prepare()
    with the_run:
        the_run.execute()
    robot = the_run.robot
    assert isinstance(robot, MujocoRobot)
    x, y, theta = robot.base.pose()
    kitchen = robot.world.places["kitchen"]
    assert abs(x - kitchen.x_m) < 0.005 and abs(y - kitchen.y_m) < 0.005 and abs(theta) < 0.01
    bottle = robot.scene.data.xpos[robot.scene.objects["bottle"]]
    assert bottle[2] >= 0.8 + LIFTED_M  # lifted off the counter (its centre stood at 0.8 m)


# --- faults ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize(("fault", "failing"), [
    ("bottle_moved", ["grasp_right:F", "grasp_left:F"]),
    ("grasp_slip", ["grasp_right:F", "grasp_left:F"]),
    ("base_blocked", ["go_kitchen:F"]),
])
def test_each_fault_ends_with_help_asked_as_the_tree_and_contracts_predict(tmp_path: Path, fault: str,
                                                                         failing: list[str]) -> None:
    result, out = run(tmp_path, fault=fault)
    events = [event for _, event in leaf_events(result)]
    assert result.summary.outcome == "SUCCESS" and events[-1] == "ask_help:S", out
    assert [e for e in events if e.endswith(":F") and not e.startswith("bottle_found")] == failing
    assert world(result)["help_asked"] is True and world(result)["bottle_held"] is False
    assert not result.violations, out  # every failure is one the contracts allow
    if fault == "base_blocked":
        assert world(result)["path_blocked"] is True and world(result)["robot_at"] == "home"


def test_an_unknown_fault_or_robot_is_bad_input_naming_the_choices() -> None:
    code, _, err = carve("run", TREE, "--fault", "grasp_slp")
    assert code == 2 and "did you mean 'grasp_slip'?" in err and "base_blocked, bottle_moved, grasp_slip" in err
    code, _, err = carve("run", TREE, "--robot", "mujo")
    assert code == 2 and "valid choices: kinematic, mujoco" in err
    code, _, err = carve("run", TREE, "--robot", "kinematic", "--record", "x.mp4")
    assert code == 2 and "--record needs the MuJoCo robot" in err
    code, _, err = carve("run", TREE, "--record", "run.avi")
    assert code == 2 and "not a video file nor a directory" in err and "valid choices: .gif, .mp4" in err
    code, _, err = carve("run", TREE, "--plot", "plot.txt")
    assert code == 2 and "not an image file" in err
    code, _, err = carve("run", TREE, "--scene", "sim/nowhere.xml")
    assert code == 2 and "no MuJoCo model at sim/nowhere.xml" in err and "Traceback" not in err


def test_a_blackboard_place_that_disagrees_with_the_model_is_bad_input(tmp_path: Path) -> None:
    board = tmp_path / "moved.ini"
    board.write_text(INI.read_text().replace("[kitchen]\nx 0.3", "[kitchen]\nx 0.4"))
    code, _, err = carve("run", TREE, "--blackboard", str(board))
    assert code == 2 and "the place 'kitchen' is at x=0.4" in err and "place_kitchen" in err


# --- monitors -------------------------------------------------------------------------------------------------

def test_a_grasp_reporting_success_before_lifting_is_caught_by_its_contract_at_that_tick(tmp_path: Path) -> None:
    phases = Phases()
    result, out = run(tmp_path, phases, skills_config=str(skills_config(tmp_path, EARLY)))
    closing = min(tick for tick, arms in phases.by_tick.items() if arms["left_arm"] == "close")
    assert (closing, "grasp_left:S") in leaf_events(result)  # the lie: SUCCESS with the gripper still closing
    found = [v for v in result.violations if v.monitor == "contract:grasp_left"]
    assert found and found[0].tick == closing, out
    assert "holding is nothing, not left_arm" in found[0].detail
    assert result.exit_code == 1


# --- traces ------------------------------------------------------------------------------------------------------

def test_the_same_command_twice_gives_the_same_trace(tmp_path: Path) -> None:
    for name in ("a", "b"):
        carve("run", TREE, "--trace-out", str(tmp_path / f"{name}.jsonl"), "--quiet")
    assert (tmp_path / "a.jsonl").read_text() == (tmp_path / "b.jsonl").read_text()


def test_remote_skills_drive_the_same_robot_to_the_same_trace(tmp_path: Path) -> None:
    code, out, err = carve("run", TREE, "--skills", "remote", "--trace-out", str(tmp_path / "remote.jsonl"), "--quiet")
    assert code == 0, out + err
    carve("run", TREE, "--trace-out", str(tmp_path / "local.jsonl"), "--quiet")
    assert (tmp_path / "remote.jsonl").read_text() == (tmp_path / "local.jsonl").read_text()


def test_a_run_trace_replays_through_carve_replay_to_the_same_leaf_events(tmp_path: Path) -> None:
    trace = tmp_path / "run.jsonl"
    carve("run", TREE, "--fault", "grasp_slip", "--trace-out", str(trace), "--quiet")
    code, out, _ = carve("replay", str(trace))
    ticks = read_jsonl(trace).steps[-1].tick
    assert code == 0 and f"the run replays on the model carve verify checks: {ticks} ticks" in out


def test_the_replay_of_a_run_stops_at_the_tick_a_skill_broke_its_contract(tmp_path: Path) -> None:
    result, _ = run(tmp_path, skills_config=str(skills_config(tmp_path, EARLY)))
    lie = next(v.tick for v in result.violations if v.monitor == "contract:grasp_left")
    code, out, _ = carve("replay", result.trace_path)
    assert code == 1 and f"the run replays for {lie - 1} of" in out and f"tick {lie}:" in out


# --- looking ------------------------------------------------------------------------------------------------------

@pytest.mark.render
def test_record_writes_a_video_and_a_plot_of_the_path_and_the_skills(tmp_path: Path) -> None:
    video = tmp_path / "run.mp4"
    code, out, err = carve("run", TREE, "--record", str(video), "--trace-out", str(tmp_path / "t.jsonl"), "--quiet")
    assert code == 0, out + err
    assert video.stat().st_size > 10_000 and (tmp_path / "run.png").stat().st_size > 10_000
    assert f"recording: {video} (" in out and f"plot: {tmp_path / 'run.png'}" in out
    import imageio.v2 as imageio

    frames = imageio.mimread(video)
    assert len(frames) >= 30 and frames[0].shape == (360, 480, 3)
    assert len({frame.tobytes() for frame in frames}) > 10  # things move


@pytest.mark.render
def test_record_to_a_directory_writes_png_frames(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    code, out, err = carve("run", TREE, "--fault", "base_blocked", "--record", str(frames),
                           "--trace-out", str(tmp_path / "t.jsonl"), "--quiet")
    assert code == 0, out + err
    assert len(list(frames.glob("frame_*.png"))) >= 10 and (frames / "plot.png").is_file()


def test_plot_alone_renders_nothing_but_draws_the_path_and_the_timeline(tmp_path: Path) -> None:
    plot = tmp_path / "plot.png"
    code, out, _ = carve("run", TREE, "--plot", str(plot), "--trace-out", str(tmp_path / "t.jsonl"), "--quiet")
    assert code == 0 and plot.stat().st_size > 10_000 and "recording:" not in out


def test_the_robot_carries_the_bottle_home_and_lets_go_of_it_in_the_tick_release_succeeds(tmp_path: Path) -> None:
    out = io.StringIO()
    the_run = Run(RunOptions("tests/sim/trees/fetch_and_release.xml", blackboard=str(INI),
                             skills_config="trees/fetch_bottle.skills.yaml",
                             properties="tests/sim/trees/fetch_and_release.yaml", trace_out=str(tmp_path / "r.jsonl"),
                             quiet=True), out, out)
    the_run.prepare()
    with the_run:
        result = the_run.execute()
    assert result.exit_code == 0 and not result.violations, out.getvalue()
    worlds = {step.tick: dict(step.world) for step in result.steps}
    release = next(tick for tick, event in leaf_events(result) if event == "release:S")
    assert worlds[release - 1]["holding"] == "left_arm" and worlds[release - 1]["robot_at"] == "home"
    assert worlds[release]["holding"] == "nothing" and worlds[release]["bottle_held"] is False


def test_served_skills_with_their_own_mujoco_robot_on_the_wall_clock_fetch_the_bottle(tmp_path: Path) -> None:
    """The robot carve skills serve hosts moves on its own; its grasps keep their physical timing."""
    from carve.skills.serve import load_config, serve_config

    trace = tmp_path / "free.jsonl"
    with serve_config(load_config("trees/fetch_bottle.skills.yaml"), "mujoco") as serving:
        code, out, err = run_carve("run", TREE, "--skills", "remote", "--registry", str(serving.nameserver),
                                   "--trace-out", str(trace), "--quiet")
    steps = read_jsonl(trace).steps
    assert steps[-1].root == "SUCCESS" and [(c.uid, c.outcome) for c in steps[-1].leaves] == [(11, "S")], out + err
    # uid 11 is grasp_left: the right arm cannot reach, the left one holds the bottle
    contracts = [record for record in steps[-1].monitors if record.property.startswith("contract:")]
    assert len(contracts) == 7 and all(record.state == "satisfied" for record in contracts), out
