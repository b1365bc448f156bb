"""Real-time factor of ``carve run`` on the MuJoCo robot, and what carve adds over bare physics.

For each round, measured in one process:

- carve run: ``trees/fetch_bottle.xml`` with the seed skills in-process, every monitor
  on (contracts, world, properties, propagation), no rendering, no line per tick: the
  wall time of the run (``Run.execute``; the scene is loaded before, as it is once per
  run) against the simulated time of its ticks -> the real-time factor (goal: >= 20x);
  the part spent in the robot's ``advance`` (physics and the controllers, IK included);
- bare physics: ``mj_step`` alone on the same model for the same number of physics
  steps (no controllers, no tree) -> the ratio of the carve run's wall time over it.

Figures are medians over the rounds (``--rounds``); ``--fault`` runs a faulted mission.

    python benchmarks/sim_rtf.py [--rounds N] [--fault NAME]
"""

from __future__ import annotations

import argparse
import io
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from carve.runtime.run import Run, RunOptions  # noqa: E402
from carve.sim.robot import MujocoRobot  # noqa: E402

TREE = "trees/fetch_bottle.xml"
GOAL_RTF = 20.0


def one_run(fault: str | None) -> tuple[float, float, float, int, str]:
    """(wall [s], simulated [s], in advance [s], physics steps, outcome) of one carve run."""
    out = io.StringIO()
    the_run = Run(RunOptions(TREE, trace_out=str(Path("/tmp") / "sim_rtf.run.jsonl"), quiet=True, fault=fault),
                  out, out)
    the_run.prepare()
    robot = the_run.robot
    assert isinstance(robot, MujocoRobot)
    spent = [0.0]
    advance = robot.advance

    def timed(dt_s: float) -> None:
        start = time.perf_counter()
        advance(dt_s)
        spent[0] += time.perf_counter() - start

    robot.advance = timed  # type: ignore[method-assign]
    with the_run:
        start = time.perf_counter()
        result = the_run.execute()
        wall = time.perf_counter() - start
    return wall, robot.time_s, spent[0], robot.steps, result.summary.outcome


def bare_physics(steps: int) -> float:
    """Wall time [s] of ``steps`` mj_step calls on the kitchen model from its rest pose."""
    import mujoco

    from carve.sim.scene import DEFAULT_SCENE

    model = mujoco.MjModel.from_xml_path(str(DEFAULT_SCENE))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--fault", default=None)
    args = parser.parse_args(argv)
    import os

    os.chdir(ROOT)
    one_run(args.fault)  # warm up: imports, first compilation of the model
    walls, advances, bares = [], [], []
    simulated, steps, outcome = 0.0, 0, ""
    for _ in range(args.rounds):
        wall, simulated, in_advance, steps, outcome = one_run(args.fault)
        walls.append(wall)
        advances.append(in_advance)
        bares.append(bare_physics(steps))
    wall, in_advance, bare = (statistics.median(v) for v in (walls, advances, bares))
    rtf = simulated / wall
    print(f"mission {TREE}{' (fault ' + args.fault + ')' if args.fault else ''}: {outcome}, "
          f"{simulated:.1f} s simulated, {steps} physics steps of "
          f"{simulated / steps * 1000:.0f} ms, median of {args.rounds} rounds")
    print(f"carve run    {wall * 1000:7.1f} ms wall   real-time factor {rtf:5.1f}x "
          f"(goal: >= {GOAL_RTF:.0f}x: {'met' if rtf >= GOAL_RTF else 'NOT met'})")
    print(f"  robot      {in_advance * 1000:7.1f} ms in advance() (physics + base/arm controllers, IK), "
          f"{(wall - in_advance) * 1000:.1f} ms in the tree, skills and monitors")
    print(f"bare physics {bare * 1000:7.1f} ms for the same {steps} mj_step calls ({steps / bare:,.0f} steps/s, "
          f"real-time factor {simulated / bare:.0f}x)")
    print(f"ratio        carve run costs {wall / bare:.1f}x bare physics stepping "
          f"(robot alone {in_advance / bare:.1f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
