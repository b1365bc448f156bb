"""Looking rather than reading: a video of the run, a plot of the base's path and the skills' timeline.

:class:`Recorder` listens to a :class:`~carve.sim.robot.MujocoRobot`: every
``1 / fps`` [s] of simulated time it renders a frame offscreen (``MUJOCO_GL=egl`` by
default, which works on the CPU with Mesa's software renderer; ``osmesa`` needs
libosmesa6) from the model's ``overview`` camera, with the head camera's view inset,
and it samples the base's pose. :meth:`Recorder.save` writes the frames as a video
(``.mp4``, ``.gif``: imageio, its ffmpeg plugin for mp4) or as PNG files in a directory
(any other path). :func:`plot_run` draws the base's path over the kitchen's plan and
the timeline of the leaves (which skill ran when, how it ended) with matplotlib.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from carve.errors import CarveError, SourceLocation
from carve.runtime.trace import TraceStep
from carve.sim.robot import MujocoRobot

VIDEO_SUFFIXES = (".mp4", ".gif")
WIDTH, HEIGHT = 480, 360
INSET = 4  # the head camera's view is 1/INSET of the frame's width


class Recorder:
    """Frames and base poses of ``robot``, sampled on its simulated time."""

    def __init__(self, robot: MujocoRobot, path: str | None, fps: int = 20) -> None:
        self.robot = robot
        self.path = path
        self.fps = fps
        self.frames: list[np.ndarray] = []
        self.poses: list[tuple[float, float, float]] = []  # (t [s], x [m], y [m])
        self._every = max(1, round(1.0 / fps / robot.scene.timestep_s))  # physics steps between frames
        self._next = robot.steps
        self._renderer: Any = None  # mujoco.Renderer (mujoco has no type stubs)
        self._head: Any = None
        if path is not None:
            self._renderer = self._make_renderer(WIDTH, HEIGHT)
            self._head = self._make_renderer(WIDTH // INSET, HEIGHT // INSET)
        self.sample(robot)
        robot.listeners.append(self.sample)

    def _make_renderer(self, width: int, height: int) -> Any:
        import mujoco

        try:
            return mujoco.Renderer(self.robot.scene.model, height, width)
        except Exception as exc:
            backend = os.environ.get("MUJOCO_GL", "(unset)")
            raise CarveError(f"cannot render offscreen with MUJOCO_GL={backend}: {exc}",
                             expected="MUJOCO_GL=egl with Mesa's EGL (Debian: libegl1 libgl1-mesa-dri), or "
                                      "MUJOCO_GL=osmesa with libosmesa6") from None

    def sample(self, robot: MujocoRobot) -> None:
        if robot.steps < self._next:
            return
        self._next += self._every
        x, y, _ = robot.base.pose()
        self.poses.append((robot.time_s, x, y))
        if self._renderer is not None:
            self.frames.append(self._frame())

    def _frame(self) -> np.ndarray:
        renderer, head = self._renderer, self._head
        scene = self.robot.scene
        renderer.update_scene(scene.data, camera="overview")
        image = np.array(renderer.render())
        head.update_scene(scene.data, camera="head_camera")
        inset = np.array(head.render())
        h, w = inset.shape[:2]
        image[4:4 + h, -4 - w:-4] = inset
        return image

    def save(self) -> str:
        """Writes the frames; what was written (a file, or a directory of PNGs)."""
        assert self.path is not None
        path = Path(self.path)
        try:
            if path.suffix.lower() in VIDEO_SUFFIXES:
                import imageio.v2 as imageio

                path.parent.mkdir(parents=True, exist_ok=True)
                if path.suffix.lower() == ".mp4":
                    imageio.mimwrite(path, self.frames, fps=self.fps, macro_block_size=8)  # type: ignore[arg-type]
                else:
                    imageio.mimwrite(path, self.frames, duration=1000 / self.fps)  # type: ignore[arg-type]
                return f"{path} ({len(self.frames)} frames, {WIDTH}x{HEIGHT}, {self.fps} fps)"
            import imageio.v2 as imageio

            path.mkdir(parents=True, exist_ok=True)
            for i, frame in enumerate(self.frames):
                imageio.imwrite(path / f"frame_{i:05d}.png", frame)
            return f"{path}/frame_*.png ({len(self.frames)} frames, {WIDTH}x{HEIGHT})"
        except OSError as exc:
            raise CarveError(f"cannot write the recording: {exc}", SourceLocation(str(path))) from None

    def close(self) -> None:
        for renderer in (self._renderer, self._head):
            if renderer is not None:
                renderer.close()
        self._renderer = self._head = None


def timeline(steps: Sequence[TraceStep]) -> list[tuple[str, int, int, str]]:
    """(leaf, first tick, last tick, how it ended: S F H or R) for every run of a leaf, in order."""
    runs: list[tuple[str, int, int, str]] = []
    open_runs: dict[str, int] = {}
    for step in steps:
        for event in step.events:
            start = open_runs.get(event.name, step.tick)
            if event.outcome == "R":
                open_runs.setdefault(event.name, step.tick)
            else:
                open_runs.pop(event.name, None)
                runs.append((event.name, start, step.tick, event.outcome))
    last = steps[-1].tick if steps else 0
    runs.extend((name, start, last, "R") for name, start in open_runs.items())
    return sorted(runs, key=lambda run: (run[1], run[2]))


def plot_run(path: str, robot: MujocoRobot, poses: Sequence[tuple[float, float, float]],
             steps: Sequence[TraceStep], period_s: float, title: str) -> str:
    """The base's path (left) and the leaves' timeline (right), as an image at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig, (plan, times) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1, 1.6]})
    model = robot.scene.model
    for name in ("counter", "table_top", "obstacle"):
        geom = model.geom(name)
        centre = robot.scene.data.geom_xpos[geom.id]
        if centre[2] < -0.5:
            continue  # the obstacle, out of the way
        sx, sy = float(geom.size[0]), float(geom.size[1])
        plan.add_patch(Rectangle((float(centre[0]) - sx, float(centre[1]) - sy), 2 * sx, 2 * sy,
                                 color="0.75" if name != "obstacle" else "tab:red", alpha=0.7, label=name))
    for i, (name, pose) in enumerate(sorted(robot.world.places.items())):
        plan.plot(pose.x_m, pose.y_m, "o", color="tab:blue")
        plan.annotate(name, (pose.x_m, pose.y_m), textcoords="offset points", xytext=(4, 6 if i % 2 else -14))
    for name, body in robot.scene.objects.items():
        x, y = (float(v) for v in robot.scene.data.xpos[body][:2])
        plan.plot(x, y, "s", color="tab:green")
        plan.annotate(f"{name} (end)", (x, y), textcoords="offset points", xytext=(4, -12))
    if poses:
        xs, ys = [p[1] for p in poses], [p[2] for p in poses]
        plan.plot(xs, ys, "-", color="tab:orange", label="base path")
        plan.plot(xs[-1], ys[-1], "x", color="tab:orange")
    plan.set_aspect("equal")
    plan.set_xlabel("x [m]")
    plan.set_ylabel("y [m]")
    plan.set_title("base path (map frame)")
    plan.set_xlim(-1.0, 1.2)
    plan.set_ylim(-1.0, 1.4)
    colors = {"S": "tab:green", "F": "tab:red", "H": "tab:gray", "R": "tab:blue"}
    runs = timeline(steps)
    names: list[str] = []
    for name, *_ in runs:
        if name not in names:
            names.append(name)
    for name, first, last, outcome in runs:
        row = names.index(name)
        times.barh(row, (last - first + 1) * period_s, left=(first - 1) * period_s, color=colors[outcome],
                   edgecolor="black", linewidth=0.5)
    times.set_yticks(range(len(names)), names)
    times.invert_yaxis()
    times.set_xlabel("simulated time [s]")
    times.set_title("skills: running, then S (green) / F (red) / halted (grey)")
    fig.suptitle(title)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=100)
    except OSError as exc:
        raise CarveError(f"cannot write the plot: {exc}", SourceLocation(path)) from None
    finally:
        plt.close(fig)
    return path
