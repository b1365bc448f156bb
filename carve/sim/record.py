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
from carve.sim.timeline import skill_bars, verdict_marks, world_spans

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


def plot_run(path: str, robot: MujocoRobot, poses: Sequence[tuple[float, float, float]],
             steps: Sequence[TraceStep], period_s: float, title: str) -> str:
    """The base's path (left) and the leaves' timeline (right), as an image at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig, (plan, times) = plt.subplots(1, 2, figsize=(13, 5), gridspec_kw={"width_ratios": [1, 1.8]})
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
    _draw_timeline(times, steps, period_s)
    fig.suptitle(title)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=100)
    except OSError as exc:
        raise CarveError(f"cannot write the plot: {exc}", SourceLocation(path)) from None
    finally:
        plt.close(fig)
    return path


_OUTCOME_COLORS = {"S": "tab:green", "F": "tab:red", "H": "tab:gray", "R": "tab:blue"}
_OUTCOME_NAMES = {"S": "running, then SUCCESS", "F": "running, then FAILURE", "H": "running, then halted",
                  "R": "still running at the end"}


def _draw_timeline(axes: Any, steps: Sequence[TraceStep], period_s: float) -> None:
    """The monitors' verdicts (a violation also as a line across), the skills (a bar per
    run, ending in the tick it ended), then the world values that change (the grippers'
    and the base's state), with a legend."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    bars, spans, marks = skill_bars(steps), world_spans(steps), verdict_marks(steps)
    # the monitors have the first row: one marker per property, at the tick its verdict was reached
    rows = (["monitors"] if marks else []) + list(dict.fromkeys([bar.name for bar in bars] +
                                                                [f"{span.name} =" for span in spans]))
    for bar in bars:
        left, width = bar.span_s(period_s)
        axes.barh(rows.index(bar.name), width, left=left, color=_OUTCOME_COLORS[bar.outcome], edgecolor="black",
                  linewidth=0.5)
    for span in spans:
        row = rows.index(f"{span.name} =")
        left, width = (span.first_tick - 1) * period_s, (span.end_tick - span.first_tick) * period_s
        axes.barh(row, width, left=left, color="white", edgecolor="0.4", linewidth=0.5)
        axes.text(left + width / 2, row, str(span.value), ha="center", va="center", fontsize=7, clip_on=True)
    handles: list[Any] = [Patch(color=_OUTCOME_COLORS[k], label=_OUTCOME_NAMES[k]) for k in _OUTCOME_COLORS
                          if any(bar.outcome == k for bar in bars)]
    for mark in marks:
        at_s, color = (mark.tick - 1) * period_s, "tab:red" if mark.state == "violated" else "tab:green"
        axes.plot([at_s], [0], marker="v" if mark.state == "violated" else "o", color=color, markersize=6,
                  linestyle="none")
        if mark.state == "violated":
            axes.axvline(at_s, color=color, linestyle="--", linewidth=1)
            axes.annotate(mark.property, (at_s, 0), textcoords="offset points", xytext=(5, -3), fontsize=7,
                          color=color)
    for state, marker, color in (("violated", "v", "tab:red"), ("satisfied", "o", "tab:green")):
        if any(mark.state == state for mark in marks):
            handles.append(Line2D([], [], marker=marker, color=color, linestyle="none",
                                  label=f"a property {state} (monitor)"))
    axes.set_yticks(range(len(rows)), rows)
    axes.set_ylim(len(rows) - 0.5, -0.5)
    axes.set_xlabel("simulated time [s]")
    axes.set_title("skills, world values and the monitors' verdicts")
    if handles:
        axes.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=7,
                    frameon=False)
