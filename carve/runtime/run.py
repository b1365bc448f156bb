"""``carve run TREE``: the tree against its skills, with the contracts and properties monitored live.

On embedded defaults nothing is started by hand: ``carve run trees/fetch_bottle.xml``

1. loads the tree, its blackboard file (``--blackboard``, else the one the skills
   configuration names, else ``<tree>.ini`` next to the tree), its properties
   (``--properties``, else ``properties/<tree stem>.yaml`` when it exists, in the
   current directory or beside the tree's directory) with their contracts, and its skills
   configuration (``--skills-config``, else ``<tree>.skills.yaml`` next to the tree, else
   the seed skills, ``carve/skills/seed/skills.yaml``);
2. makes the robot of the blackboard's world (``--robot mujoco``, the default: the
   MuJoCo kitchen of ``sim/kitchen.xml`` or ``--scene``, :mod:`carve.sim`; ``--robot
   kinematic``: the kinematic robot, no physics) and starts the skills on it: in-process
   (``--skills local``, the default) or one process per server over Thrift (``--skills
   remote``; the robot stays here, behind a robot service). ``--skills scripted`` takes
   the leaves' answers from a leaf script instead (``--script``, default ``<tree>.script``
   next to the tree; :mod:`carve.runtime.scripted`): no skills, no robot and no world to
   observe, the same trace and the monitors of what the nodes did. ``--skills remote
   --registry FILE|HOST:PORT`` starts nothing: it finds servers that already run
   (``carve skills serve``, here or on another computer) through a registry file or a
   name service, ticks on the wall clock (their world moves on its own), and observes the
   world through their robot service and the blackboard server;
3. ticks the tree every ``--period-ms`` [ms] on simulated time in lock-step with the
   robot (``--realtime``: on the wall clock), with every runtime monitor
   (:mod:`carve.runtime.monitoring`) after every tick;
4. writes the run's trace (JSON lines, the schema of counterexamples, flushed every tick)
   to ``--trace-out`` (default ``<tree stem>.run.jsonl``) and ends with a summary.

With the MuJoCo robot, ``--fault`` injects a fault (:mod:`carve.sim.faults`),
``--record`` writes a video (``.mp4``, ``.gif``) or PNG frames (a directory) rendered
offscreen, and ``--plot`` (default with ``--record``: the recording's path with
``.png``) the base's path and the skills' timeline.

``--on-violation`` says what a violated monitor does: ``log`` (report it and go on),
``halt`` (stop: the executor halts the tree, every running skill is told to stop and its
acknowledgement awaited, bounded), ``fail`` (the same, and the run is reported as failed
at once, with the violation as the error). Ctrl-C halts the tree the same way (after the
tick under way), with ``--skills remote`` too: the servers run in sessions of their own,
so a Ctrl-C typed at the terminal reaches carve only, which halts the running skills,
awaits their acknowledgements, then stops the servers. SIGTERM (``timeout``, systemd,
``docker stop``, a cancelled CI job) and SIGHUP (the terminal closed) do the same as
Ctrl-C: the summary, the halt as the trace's last line, the same exit code. A signal
before the first tick, while the skills start, stops them and exits with 130; one while
the skills are stopped at the end is noted and changes nothing (stopping is bounded).

What skills and servers say (error messages, values) is cut where it is printed (at most
2,000 characters of one message) and traced (10,000), with the number of characters cut
(:mod:`carve.runtime.elide`). Every trace line is flushed when written: a run that is
killed leaves the trace of every tick it printed.

Exit code: 0 when the tree returned SUCCESS and no monitor was violated; 1 otherwise
(the tree failed or was stopped, or a monitor was violated, whatever ``--on-violation``
says); 2 for bad input (a file that does not load, a leaf whose server is unknown...).
The same command gives the same trace, local or remote, unless a wall-clock bound
(``--tick-bound-ms``, ``--halt-bound-ms``, ``--realtime``) is broken.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Callable, Sequence

from carve.errors import CarveError, SourceLocation
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.model.semantics import Semantics
from carve.model.xml_loader import load_tree
from carve.runtime.clock import Clock, SimulatedClock, WallClock
from carve.runtime.elide import PRINTED, elide, printable
from carve.runtime.executor import Executor, RunSummary, TickObserver
from carve.runtime.stop_signals import OnStopSignals
from carve.runtime.machine import TickMode
from carve.runtime.monitoring.facts import RecordingLeaves
from carve.runtime.monitoring.propagation import tree_servers
from carve.runtime.monitoring.run_monitor import MonitorSettings, RunMonitor
from carve.runtime.monitoring.verdicts import PENDING, VIOLATED, Violation
from carve.runtime.monitoring.world import WorldObserver
from carve.runtime.skill_setup import AttachedSkills, LocalSkills, RemoteSkills, ScriptedSkills, with_blackboard
from carve.runtime.trace import Trace, TraceStep, TraceWriter, format_step
from carve.skills.blackboard import load_ini
from carve.skills.leaves import SkillLeaves
from carve.skills.serve import ServeConfig, blackboard_spec, load_config, uses_robot

if TYPE_CHECKING:
    from carve.groot2.publisher import Groot2Publisher
    from carve.sim.record import Recorder
    from carve.sim.robot import MujocoRobot

POLICIES = ("log", "halt", "fail")
SKILLS = ("local", "remote", "scripted")
ROBOTS = ("mujoco", "kinematic")
DEFAULT_MAX_TICKS = 1000


@dataclass(frozen=True)
class RunOptions:
    """What ``carve run`` was asked (see the module's docstring; times in the names' units)."""

    tree: str
    properties: str | None = None
    no_properties: bool = False
    blackboard: str | None = None
    skills: str = "local"  # or "remote", "scripted"
    skills_config: str | None = None
    script: str | None = None  # the leaf script of --skills scripted (default <tree>.script)
    registry: str | None = None  # remote skills that already run: a registry file, or a name service's host:port
    realtime: bool = False
    period_ms: int = 100
    exactly: bool = False
    semantics: str | None = None  # "3" or "4": the BT.CPP whose semantics the tree gets (default: its file's)
    enums: tuple[str, ...] = ()  # scripting enums, NAME=VALUE (--enum)
    max_ticks: int | None = DEFAULT_MAX_TICKS  # None: until the tree finishes
    trace_out: str | None = None
    on_violation: str = "log"
    tick_bound_ms: float | None = None  # default: the period
    halt_bound_ms: float = 500.0
    timeout_s: float = 0.5  # every remote call
    quiet: bool = False  # no line per tick
    robot: str = "mujoco"  # or "kinematic"
    scene: str | None = None  # the MuJoCo model (default sim/kitchen.xml)
    fault: str | None = None  # a fault of the MuJoCo world (carve.sim.faults.FAULTS)
    record: str | None = None  # video (.mp4, .gif) or a directory for PNG frames
    plot: str | None = None  # base path and skills timeline (.png); default with record: <record>.png
    groot2_port: int | None = None  # publish the run over Groot2's protocol on this port and the next (carve.groot2)
    groot2_linger_s: float = 0.0  # with groot2_port: keep serving the run's last state this long after it ends [s]


@dataclass
class RunResult:
    summary: RunSummary
    exit_code: int
    trace_path: str
    steps: list[TraceStep]  # the last 10 000 steps (the trace file has them all)
    violations: list[Violation]
    failed: str = ""  # with --on-violation fail: the violation that failed the run


def _seed_config() -> Path:
    return Path(str(importlib.resources.files("carve.skills.seed").joinpath("skills.yaml")))


def find_inputs(options: RunOptions) -> tuple[Path | None, Path]:
    """(properties file, skills configuration), defaults resolved."""
    tree = Path(options.tree)
    stem = tree.stem
    properties: Path | None = None
    if options.properties is not None:
        properties = Path(options.properties)
    elif not options.no_properties:
        for candidate in (Path("properties") / f"{stem}.yaml", tree.parent.parent / "properties" / f"{stem}.yaml"):
            if candidate.is_file():
                properties = candidate
                break
    config = Path(options.skills_config) if options.skills_config else tree.with_name(f"{stem}.skills.yaml")
    if not options.skills_config and not config.is_file():
        config = _seed_config()
    return properties, config


class Run:
    """One ``carve run``: ``prepare()`` (inputs), ``with run:`` (skills up), ``execute()``.

    ``observers`` are told about every tick too (after the monitors); ``setup`` runs once
    the skills are up, before the first tick (tests use both to inject faults).
    """

    def __init__(self, options: RunOptions, out: IO[str] | None = None, err: IO[str] | None = None) -> None:
        if options.skills not in SKILLS:
            raise CarveError(f"unknown --skills '{options.skills}'", choices=SKILLS)
        if options.script is not None and options.skills != "scripted":
            raise CarveError("--script gives the answers of scripted leaves", expected="--skills scripted",
                             found=f"--skills {options.skills}")
        if options.registry is not None:
            if options.skills != "remote":
                raise CarveError("--registry finds skill servers that already run", expected="--skills remote",
                                 found=f"--skills {options.skills}")
            for flag, value in (("--skills-config", options.skills_config), ("--fault", options.fault),
                                ("--record", options.record), ("--plot", options.plot), ("--scene", options.scene)):
                if value is not None:
                    raise CarveError(f"{flag} is about the skills and robot carve run starts; with --registry the "
                                     "servers already run, with their robot", found=f"{flag} {value}",
                                     expected=f"--registry without {flag}, or {flag} without --registry")
            options = dataclasses.replace(options, realtime=True)  # their world moves on its own: wall time
        if options.on_violation not in POLICIES:
            raise CarveError(f"unknown --on-violation '{options.on_violation}'", choices=POLICIES)
        if options.period_ms <= 0:
            raise CarveError("--period-ms must be positive", found=str(options.period_ms))
        if options.max_ticks is not None and options.max_ticks < 0:
            raise CarveError("--max-ticks must be positive (0: no limit)", found=str(options.max_ticks))
        if options.robot not in ROBOTS:
            raise CarveError(f"unknown --robot '{options.robot}'", found=options.robot, choices=ROBOTS)
        if options.robot != "mujoco" or options.skills == "scripted":
            for flag, value in (("--fault", options.fault), ("--record", options.record), ("--plot", options.plot),
                                ("--scene", options.scene)):
                if value is not None:
                    raise CarveError(f"{flag} needs the MuJoCo robot, driven by skills",
                                     expected="--robot mujoco with --skills local or remote",
                                     found=f"--skills {options.skills}" if options.skills == "scripted" else
                                     f"--robot {options.robot}")
        if options.fault is not None:
            from carve.sim.faults import check_fault

            check_fault(options.fault)
        if options.record is not None and Path(options.record).suffix.lower() not in ("", ".mp4", ".gif"):
            raise CarveError(f"--record {options.record}: not a video file nor a directory",
                             expected="a .mp4 or .gif file, or a directory (PNG frames)",
                             found=Path(options.record).suffix, choices=(".mp4", ".gif"))
        if options.plot is not None and Path(options.plot).suffix.lower() not in (".png", ".svg", ".pdf"):
            raise CarveError(f"--plot {options.plot}: not an image file", expected="a .png, .svg or .pdf file",
                             found=Path(options.plot).suffix or "(no suffix)", choices=(".png", ".svg", ".pdf"))
        if options.groot2_port is not None:
            from carve.groot2 import zmq_missing

            missing = zmq_missing()
            if missing is not None:
                raise CarveError(missing)
            if not 0 < options.groot2_port < 65535:
                raise CarveError("--groot2 PORT: Groot2Publisher binds PORT and PORT + 1",
                                 expected="a port from 1 to 65534", found=str(options.groot2_port))
        if options.groot2_linger_s < 0 or (options.groot2_linger_s and options.groot2_port is None):
            raise CarveError("--groot2-linger-s keeps the --groot2 publisher up after the run",
                             expected="a time >= 0 [s], with --groot2", found=str(options.groot2_linger_s))
        self.options = options
        self.out = out or sys.stdout
        self.err = err or sys.stderr
        self.observers: list[TickObserver] = []
        self.setup: Callable[[Run], None] | None = None
        self.skills: LocalSkills | RemoteSkills | AttachedSkills | ScriptedSkills | None = None
        self.executor: Executor | None = None
        self.monitor: RunMonitor | None = None
        self.groot2: Groot2Publisher | None = None  # with --groot2, from execute() on; closed on the way out
        self._failed = ""

    # -- inputs -----------------------------------------------------------------------------

    def prepare(self) -> None:
        """Loads every input; a CarveError (exit code 2) at the first problem."""
        from carve.model.contracts_yaml import load_enums
        from carve.model.enums import enums_from_options, with_enums
        from carve.model.properties_yaml import contract_paths, load_for_tree
        from carve.skills.seed.kinematic import KinematicRobot
        from carve.skills.seed.world import seed_world

        options = self.options
        self.tree: Tree = load_tree(options.tree).with_semantics(
            Semantics.parse(options.semantics) if options.semantics else None)
        self.mode = TickMode.for_semantics(self.tree.semantics, TickMode.EXACTLY if options.exactly else None)
        properties, config_path = find_inputs(options)
        declared = load_enums(*contract_paths(properties)) if properties is not None else ()
        self.tree = with_enums(self.tree, declared + enums_from_options(options.enums))
        board = Path(options.blackboard) if options.blackboard else None
        self.properties_path = properties
        self.bound: BoundModel | None = None
        self.property_list: Sequence[Property] = ()
        if properties is not None:
            self.bound, props = load_for_tree(properties, self.tree)
            self.property_list = props.properties
        self.trace_path = options.trace_out or f"{Path(options.tree).stem}.run.jsonl"
        self.robot: KinematicRobot | MujocoRobot | None = None
        self.contents: dict[str, dict[str, str]] = {}
        if options.skills == "scripted":
            self.script_path = Path(options.script) if options.script else Path(options.tree).with_suffix(".script")
            if not self.script_path.is_file():
                raise CarveError(f"no leaf script for {options.tree}", SourceLocation(str(self.script_path)),
                                 expected=f"--script FILE, or {self.script_path}")
            return
        if options.registry is not None:
            if board is not None:  # the flags to observe; else the blackboard server's own at the start
                self.contents = load_ini(board)
            return
        config: ServeConfig = load_config(config_path)
        spec = blackboard_spec(config)
        if board is None and spec is not None and "ini" in spec.args:
            board = Path(spec.args["ini"])
        if board is None and Path(options.tree).with_suffix(".ini").is_file():
            board = Path(options.tree).with_suffix(".ini")
        self.config = with_blackboard(config, board.resolve() if board is not None else None)
        self.contents = load_ini(board) if board is not None else {}
        if uses_robot(self.config):
            if board is None:
                raise CarveError(f"no blackboard file for {options.tree}: the robot's world (places, "
                                 "objects, parameters) is read from it",
                                 expected=f"--blackboard FILE.ini, or {Path(options.tree).with_suffix('.ini')}")
            world = seed_world(self.contents, str(board))
            if options.robot == "kinematic":
                self.robot = KinematicRobot(world)
            else:
                from carve.sim.robot import MujocoRobot

                self.robot = MujocoRobot(world, Path(options.scene) if options.scene else None, options.fault)

    # -- skills -------------------------------------------------------------------------------

    def __enter__(self) -> Run:
        options = self.options
        if options.skills == "scripted":
            self.skills = ScriptedSkills(self.script_path)
            self.skills.leaves.check(self.tree)  # a script naming a leaf the tree lacks is an error
            return self
        if options.registry is not None:
            self.skills = AttachedSkills(options.registry, timeout_s=options.timeout_s)
        elif options.skills == "local":
            self.skills = LocalSkills(self.config, self.robot)
        else:
            self.skills = RemoteSkills(self.config, self.robot, timeout_s=options.timeout_s)
        try:
            self.skills.leaves.check(self.tree)
        except BaseException:
            self.skills.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        if self.groot2 is not None:
            self.groot2.close()
        if self.skills is not None:
            self.skills.close()

    # -- the run ------------------------------------------------------------------------------

    def _observer(self) -> WorldObserver | None:
        from carve.skills.seed.observers import SeedObserver, boolean_flags

        assert self.skills is not None
        if isinstance(self.skills, AttachedSkills):
            return self.skills.observer(self.contents)
        if self.robot is None:
            return None
        if self.options.robot == "mujoco":
            from carve.sim.observers import PhysicsObserver
            from carve.sim.robot import MujocoRobot

            assert isinstance(self.robot, MujocoRobot)
            return PhysicsObserver(self.robot, self.skills.blackboard(), boolean_flags(self.contents))
        return SeedObserver(self.robot, self.robot.world, self.skills.blackboard(), boolean_flags(self.contents))

    def execute(self) -> RunResult:
        """Runs the tree (the skills must be up: ``with run:``) and prints the summary."""
        assert self.skills is not None, "start the skills first: with run: run.execute()"
        options = self.options
        if options.groot2_port is not None:  # an observer after the monitor: a tick is published once traced
            self.observers.append(self._groot2(options.groot2_port))
        mode = self.mode
        tick_bound_ms = options.tick_bound_ms if options.tick_bound_ms is not None else options.period_ms
        settings = MonitorSettings(options.period_ms, mode, options.realtime, tick_bound_ms / 1000,
                                   options.halt_bound_ms / 1000, free_world=options.registry is not None)
        leaves = self.skills.leaves
        skill_leaves = leaves if isinstance(leaves, SkillLeaves) else None  # their timings and faults
        recording = RecordingLeaves(leaves)
        writer = TraceWriter(self.trace_path)
        writer.header(Trace(self.tree.files[0] if self.tree.files else options.tree, self.tree.main_tree_id,
                            mode.value, options.period_ms,
                            properties=str(self.properties_path) if self.properties_path else None))
        servers = tree_servers(self.tree, skill_leaves.blackboard) if skill_leaves is not None else []
        if not options.quiet:
            print(f"{options.tree}: {self.tree.semantics_text()}, {mode.label}", file=self.out, flush=True)

        def on_step(step: TraceStep) -> None:
            writer.step(step)
            if not options.quiet:
                print(_tick_line(step), file=self.out, flush=True)

        self.monitor = monitor = RunMonitor(self.tree, self.bound, self.property_list, recording, skill_leaves,
                                            self._observer(), settings, servers=servers, on_step=on_step,
                                            on_violation=self._on_violation)
        clock: Clock = WallClock() if options.realtime else SimulatedClock()
        robot = self.robot

        def advance(dt_s: float) -> None:
            if robot is not None:
                robot.advance(dt_s)
            monitor.before_tick()

        self.executor = Executor(self.tree, recording, options.period_ms, mode, clock, [monitor, *self.observers],
                                 options.max_ticks, advance)
        recorder = self._recorder()
        try:
            if self.setup is not None:
                self.setup(self)
            monitor.start()
            unobserved = monitor.unobserved()
            if unobserved:
                print(f"note: no observer reports {', '.join(unobserved)}: the monitors cannot read "
                      f"{'it' if len(unobserved) == 1 else 'them'}", file=self.err)
            for server, why in (skill_leaves.connect(servers) if skill_leaves is not None else {}).items():
                print(f"note: the skill server {printable(server)} cannot be reached yet ({printable(why)}): its "
                      f"leaves fail until it answers", file=self.err)
            summary = self.executor.run()
            # the end record says the trace is whole (a trace without one was cut)
            writer.end(summary.outcome, summary.reason or None, summary.ticks)
        finally:
            writer.close()
            if recorder is not None:
                recorder.close()
        violations = list(monitor.board.events)
        succeeded = summary.outcome == "SUCCESS" and not monitor.board.violated()
        result = RunResult(summary, 0 if succeeded else 1, self.trace_path, list(monitor.steps), violations,
                           self._failed)
        self._print_summary(result)
        if self.groot2 is not None and options.groot2_linger_s > 0:
            print(f"groot2: serving the run's last state for {options.groot2_linger_s:g} s more (Ctrl-C ends it)",
                  file=self.err, flush=True)
            self.groot2.linger(options.groot2_linger_s)
        if recorder is not None:
            self._save_recording(recorder, result)
        return result

    def _groot2(self, port: int) -> Groot2Publisher:
        from carve.groot2.publisher import Groot2Publisher

        self.groot2 = Groot2Publisher(self.tree, port)
        note = "" if self.options.realtime else (": without --realtime the run may end in milliseconds; "
                                                 "--realtime to watch it, --groot2-linger-s S to look at its end")
        print(f"groot2: publishing the run on port {port} (and {port + 1}) for Groot2 or btview{note}",
              file=self.err, flush=True)
        return self.groot2

    def _recorder(self) -> Recorder | None:
        options = self.options
        if options.robot != "mujoco" or (options.record is None and options.plot is None):
            return None
        from carve.sim.record import Recorder
        from carve.sim.robot import MujocoRobot

        assert isinstance(self.robot, MujocoRobot)
        return Recorder(self.robot, options.record)

    def _save_recording(self, recorder: Recorder, result: RunResult) -> None:
        from carve.sim.record import plot_run

        options = self.options
        if options.record is not None:
            print(f"recording: {recorder.save()}", file=self.out)
        plot = options.plot or str(Path(options.record or "run").with_suffix(".png"))
        if options.record is not None and not options.plot and Path(options.record).suffix == "":
            plot = str(Path(options.record) / "plot.png")
        title = f"{options.tree}: {result.summary.outcome} after {result.summary.ticks} ticks" + \
            (f" (fault {options.fault})" if options.fault else "")
        assert recorder.robot is self.robot
        print(f"plot: {plot_run(plot, recorder.robot, recorder.poses, result.steps, options.period_ms / 1000, title)}",
              file=self.out, flush=True)

    def _on_violation(self, events: list[Violation]) -> None:
        for event in events:
            print(f"       !! {event.shown()}", file=self.out, flush=True)
        policy = self.options.on_violation
        if policy == "log":
            return
        if policy == "fail" and not self._failed:
            self._failed = str(events[0])
            print(f"error: the run failed: {events[0].shown()}", file=self.err, flush=True)
        if self.executor is not None:
            self.executor.request_stop(f"--on-violation {policy}: {events[0].monitor} violated at tick "
                                       f"{events[0].tick}")

    def _print_summary(self, result: RunResult) -> None:
        assert self.monitor is not None
        out, summary = self.out, result.summary
        verdicts = list(self.monitor.board.verdicts.values())
        counts = {state: sum(v.state == state for v in verdicts) for state in ("satisfied", PENDING, VIOLATED)}
        reason = f" ({summary.reason})" if summary.reason and summary.outcome == "STOPPED" else ""
        print(f"\n{summary.outcome}{reason} after {summary.ticks} ticks: {summary.simulated_s:.1f} s "
              f"{'on the wall clock' if self.options.realtime else 'simulated'}, {summary.wall_s:.3f} s wall time, "
              f"{summary.missed_periods} missed periods"
              + (f" (ticks started at most {summary.max_start_late_s * 1000:.1f} ms after their period)"
                 if self.options.realtime else ""), file=out)
        print(f"monitors: {counts['satisfied']} satisfied, {counts[VIOLATED]} violated, {counts[PENDING]} pending",
              file=out)
        properties = self.monitor.properties
        liveness = {p.name for p in properties.liveness()} - set(properties.undecided()) if properties else set()
        for verdict in verdicts:
            print(verdict.summary_line(pending_at_end=verdict.name in liveness), file=out)
        stats = [s for s in self.monitor.propagation.stats.values() if s.latencies_s or s.faults]
        if stats:
            print("tick propagation (sent -> answered):", file=out)
            for s in stats:
                print(f"  {s.summary()}", file=out)
        if self.options.skills == "scripted":
            where = f" (scripted leaves {self.script_path}"
        elif self.options.registry is not None:
            where = f" (remote skills found through {self.options.registry}"
        else:
            where = f" ({self.options.skills} skills, {self.options.robot} robot"
        where += f", fault {self.options.fault}" if self.options.fault else ""
        where += f", properties {self.properties_path})" if self.properties_path else ", no properties)"
        print(f"trace: {result.trace_path}{where}", file=out)
        print(f"exit code {result.exit_code}: " + ("the tree succeeded and no monitor was violated"
                                                   if result.exit_code == 0 else
                                                   "the tree did not succeed or a monitor was violated"), file=out,
              flush=True)


def _tick_line(step: TraceStep) -> str:
    if step.tick == 0:
        return "   0 initial state: " + printable(", ".join(f"{name}={_show(value)}" for name, value in step.world))
    text = format_step(step)
    return f"{step.tick:>4} {text[len(str(step.tick)) + 1:]}" + (" (halt)" if step.root == "IDLE" else "")


def _show(value: object) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def run_command(options: RunOptions, out: IO[str] | None = None, err: IO[str] | None = None) -> int:
    """``carve run``: the exit code (CarveError propagates: exit code 2).

    SIGTERM, SIGHUP and Ctrl-C stop the run alike (:class:`_StopSignals`)."""
    run = Run(options, out, err)
    try:
        with _StopSignals(run):
            run.prepare()
            with run:
                return run.execute().exit_code
    except Interrupted as exc:
        print(f"{exc} before the first tick: nothing ran; the skills that had started are stopped", file=run.err,
              flush=True)
        raise
    except CarveError as exc:
        raise _bounded(exc) from None


class Interrupted(KeyboardInterrupt):
    """A stop signal before the first tick: the skills are stopped, then the run ends as on Ctrl-C (exit code 130)."""


class _StopSignals(OnStopSignals):
    """On the main thread, SIGTERM, SIGHUP and SIGINT all stop ``run`` as Ctrl-C does.

    While the skills start (before the executor exists): :class:`Interrupted` (once: a
    later signal does not interrupt the stopping), so the skills that started are stopped
    on the way out. From then on: the executor's stop
    request (the executor takes the signals itself while it ticks; between its creation and
    its first tick, and while the tree halts, it stops at its next chance). Once the run
    is over a signal is noted and nothing more: the skills are being stopped, with bounds.
    """

    def __init__(self, run: Run) -> None:
        self.run = run
        self.received: list[str] = []

    def on_signal(self, reason: str) -> None:
        self.received.append(reason)
        executor = self.run.executor
        if executor is None:
            if len(self.received) == 1:  # once: a second signal must not cut the stopping of the skills short
                raise Interrupted(reason)
            return
        executor.request_stop(reason)
        if self.run.groot2 is not None:  # and --groot2-linger-s ends
            self.run.groot2.stop_lingering()


def _bounded(exc: CarveError) -> CarveError:
    """``exc`` with what it quotes (a skill's or a server's words) cut to be printed."""
    exc.message = elide(exc.message, PRINTED)
    for name in ("expected", "found", "source_line"):
        value = getattr(exc, name)
        if isinstance(value, str):
            setattr(exc, name, elide(value, PRINTED))
    exc.args = (printable(exc.render(), 4 * PRINTED),)
    return exc


