"""The ``carve`` command line. Every input problem exits with code 2 and a located message."""

from __future__ import annotations

import argparse
import io
import os
import sys
from typing import Sequence

from typing import TYPE_CHECKING

from carve import DISTRIBUTION, __version__
from carve.check.verdict import ENGINES
from carve.errors import CarveError

if TYPE_CHECKING:
    from carve.batch.session import TreeReport
    from carve.model.ir import Tree
    from carve.runtime.machine import TickMode

_SEMANTICS_HELP = ("the BT.CPP whose tick semantics the tree gets: 3 (BT.CPP 3.8) or 4 (BT.CPP 4.10); default: "
                   "the file's (BTCPP_format=\"4\": 4.10; \"3\" or none: 3.8)")


def _load(path: str, semantics: str | None, enums: Sequence[str] = (), properties: str | None = None) -> Tree:
    """The tree at ``path``, ticked with ``--semantics`` when given (else its format's),
    with the scripting enums of its contracts and of ``--enum``; its loader warnings go to
    standard error."""
    from carve.model.semantics import Semantics
    from carve.model.xml_loader import load_tree

    tree = load_tree(path).with_semantics(Semantics.parse(semantics) if semantics else None)
    for warning in tree.warnings:
        print(warning, file=sys.stderr)
    return _with_enums(tree, enums, properties)


def _with_enums(tree: Tree, enums: Sequence[str], properties: str | None) -> Tree:
    from carve.model.contracts_yaml import load_enums
    from carve.model.enums import enums_from_options, with_enums
    from carve.model.properties_yaml import contract_paths

    declared = load_enums(*contract_paths(properties)) if properties else ()
    return with_enums(tree, declared + enums_from_options(enums))


def _mode(tree: Tree, requested: str | None) -> TickMode:
    from carve.runtime.machine import TickMode

    return TickMode.for_semantics(tree.semantics, TickMode(requested) if requested else None)


def _version() -> str:
    """The installed distribution's version; the source's own when carve is not installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return f"{__version__} (not installed as {DISTRIBUTION})"


def _check_output(option: str, path: str | None, makes_directories: bool = False) -> None:
    """Refuses an output path that cannot be written before any work is done (not after a
    long verification or run). ``makes_directories``: the writer creates missing ones."""
    if path is None:
        return
    from pathlib import Path

    target = Path(path)
    if target.is_dir() and not makes_directories:
        raise CarveError(f"{option} {path}: cannot write the file: it is a directory", expected="a file's path")
    if target.exists():
        if not os.access(target, os.W_OK):
            raise CarveError(f"{option} {path}: cannot write the file: it is not writable",
                             expected="a file this user may write")
        return
    directory = target.parent
    while makes_directories and not directory.exists() and directory != directory.parent:
        directory = directory.parent
    if not directory.exists():
        raise CarveError(f"{option} {path}: cannot write the file: the directory {directory} does not exist",
                         expected="a path in an existing directory")
    if not directory.is_dir():
        raise CarveError(f"{option} {path}: cannot write the file: {directory} is a file, not a directory",
                         expected="a path in a directory")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise CarveError(f"{option} {path}: cannot write the file: the directory {directory} is not writable",
                         expected="a path in a directory this user may write")


def _tick(args: argparse.Namespace) -> int:
    from carve.runtime.scripted import load_script
    from carve.runtime.tick_trace import scripted_trace

    tree = _load(args.tree, args.semantics, args.enum)
    script = load_script(args.script)
    script.check(tree)
    mode = _mode(tree, "exactly" if args.exactly else None)
    print(f"# {tree.semantics_text()}, {mode.label}", flush=True)
    for line in scripted_trace(tree, script, args.ticks, mode, args.period_ms):
        print(line, flush=True)
    return 0


def _is_tree_file(path: str) -> bool:
    """For ``lint --only-bt``: False, with a note, for an XML file of another kind (a ROS
    package.xml, a URDF, a launch file: their document element is not BT.CPP's <root>).
    A file that cannot be read or parsed counts as a tree: loading it says what is wrong."""
    from carve.check.lints import document_element

    element = document_element(path)
    if element is None or element == "root":
        return True
    print(f"{path}: skipped: not a BehaviorTree.CPP file (its document element is <{element}>, not <root>)",
          file=sys.stderr)
    return False


def _lint(args: argparse.Namespace) -> int:
    from carve.check.lints import load_errors, tree_lints
    from carve.model.xml_loader import load_models_file, load_tree

    status = 0
    for path in args.trees:
        if args.only_bt and not _is_tree_file(path):
            continue
        try:
            models = load_models_file(path)
            if models is not None:  # Groot's file of node models: checked as a tree's would be, nothing to tick
                count = len(models.models)
                print(f"{path}: ok: models of {count} node{'s' if count != 1 else ''}, no tree")
                for model_warning in models.warnings:
                    print(model_warning)
                continue
            tree = _with_enums(load_tree(path), args.enum, None)
        except CarveError as exc:
            print(exc, file=sys.stderr)
            status = 2
            continue
        errors = load_errors(tree)  # every one ticking would stop at, not only the first
        for error in errors:
            print(error, file=sys.stderr)
        if errors:
            status = 2
            print(f"{path}: {len(errors)} error{'s' if len(errors) != 1 else ''}: ticking it would stop at "
                  f"{'each of them' if len(errors) != 1 else 'it'}", file=sys.stderr)
        external = sorted({n.id for n in tree.nodes if n.external and tree.model(n.id) is None})
        if not errors:
            print(f"{path}: ok: {len(tree.nodes)} nodes, main tree '{tree.main_tree_id}'")
        for load_warning in tree.warnings:
            print(load_warning)
        if external:
            print(f"{path}: note: leaves without a model, behaviour from contracts or skills: {', '.join(external)}")
        for warning in tree_lints(tree):
            print(warning)
    return status


def _verify(args: argparse.Namespace) -> int:
    from carve.batch import output
    from carve.batch.jobs import collect
    from carve.batch.session import VerifySettings, verify_all
    from carve.batch.shard import EVERYTHING, Shard

    jobs = collect(args.paths)
    _check_output("--output", args.output)
    _check_output("--trace-out", args.trace_out, makes_directories=len(jobs.pairs) > 1)  # many trees: a directory
    _check_output("--html", args.html, makes_directories=len(jobs.pairs) > 1)
    chatter = io.StringIO() if args.quiet else sys.stderr  # --quiet: no notes, warnings nor lints
    for tree in jobs.unpaired:
        print(f"note: {tree} is left out: no properties file of its name beside it", file=chatter)
    settings = VerifySettings(engine=args.engine, timeout_s=args.timeout, mode=args.mode, period_ms=args.period_ms,
                              semantics=args.semantics, enums=tuple(args.enum), properties=tuple(args.property or ()),
                              strict=args.strict, jobs=args.jobs,
                              shard=Shard.parse(args.shard) if args.shard else EVERYTHING, cache=args.cache)
    outcome = verify_all(jobs.pairs, settings, chatter)
    for report in outcome:
        for warning in report.lints:
            print(warning, file=chatter)
    text = _quiet_text(outcome) if args.quiet and args.format == "text" else output.render(outcome, args.format)
    if args.output:
        with open(args.output, "w") as out:
            out.write(text)
    else:
        print(text)
    if args.trace_out:
        output.write_traces(outcome, args.trace_out)
    if args.html:
        output.write_html(outcome, args.html)
    return output.exit_code(outcome, args.allow_bounded)


def _quiet_text(outcome: Sequence[TreeReport]) -> str:
    """``verify --quiet``: each property's verdict line (after its tree's name when there
    are many trees), each tree that could not be loaded, and the summary."""
    from carve.batch.output import summary
    from carve.check.reports import summary_line

    lines = []
    for report in outcome:
        if report.error is not None:
            lines.append(str(report.error))
        prefix = f"{report.job.label}: " if len(outcome) > 1 else ""
        lines += [prefix + summary_line(result) for result in report.results]
    return "\n".join(lines + [summary(outcome)])


def _replay(args: argparse.Namespace) -> int:
    from pathlib import Path

    from carve.check.replay import replay
    from carve.check.system import System
    from carve.errors import SourceLocation
    from carve.model.properties_yaml import load_for_tree
    from carve.model.semantics import Semantics
    from carve.model.xml_loader import load_tree
    from carve.runtime.machine import TickMode
    from carve.runtime.trace import incomplete, locate, read_jsonl

    _check_output("--html", args.html)
    trace = read_jsonl(args.trace)
    for note in incomplete(trace, args.trace):
        print(f"note: {note}")
    if not trace.steps:
        print("nothing to replay: no tick recorded")
        return 1

    def found(written: str, what: str) -> str:
        path = locate(written, args.trace, trace.base)
        if path is None:
            places = ([f"the trace's base {trace.base}"] if trace.base else []) + \
                ["the current directory", "the trace's directory and its parents"]
            raise CarveError(f"the {what} the trace names is not found: {written}", SourceLocation(args.trace, 1),
                             expected=f"the {what} at {written}, relative to " + ", ".join(places),
                             found="no such file")
        recorded = [Path(written).absolute()] + ([Path(trace.base) / written] if trace.base else [])
        if path not in recorded:  # found next to the trace, not where the run started
            print(f"note: the {what} {written} is read from {path}, next to the trace", file=sys.stderr)
        return str(path)

    properties = args.properties or (found(trace.properties, "properties file") if trace.properties else None)
    if not properties:
        raise CarveError("the trace does not name its properties file", expected="--properties FILE")
    mode = TickMode(trace.mode)  # tickRoot: the run was made with BT.CPP 3.8's semantics
    tree = load_tree(found(trace.tree, "tree")).with_semantics(
        Semantics.BTCPP_3_8 if mode is TickMode.ROOT else Semantics.BTCPP_4_10)
    tree = _with_enums(tree, args.enum, properties)
    bound, props = load_for_tree(properties, tree)
    if args.html:  # the page shows the trace as recorded, whether it replays or not
        from carve.report.html_view import render_html

        described = [p.description for p in props.properties if p.name == trace.property]
        Path(args.html).write_text(render_html(trace, tree, description=described[0] if described else ""),
                                   encoding="utf-8")
    if trace.property is None:  # a run's trace (carve run --trace-out): step it through the model
        from carve.runtime.run_replay import replay_run

        replayed = replay_run(trace, System(tree, bound, mode, trace.period_ms))
        print(replayed.message())
        return 0 if replayed.replayed else 1
    matching = [p for p in props.properties if p.name == trace.property]
    if not matching:
        raise CarveError(f"the trace's property '{trace.property}' is not in {properties}",
                         found=str(trace.property), choices=[p.name for p in props.properties])
    system = System(tree, bound, mode, trace.period_ms)
    result = replay(trace, system, matching[0])
    print(result.message)
    return 0 if result.confirmed else 1


def _skills(args: argparse.Namespace) -> int:
    from carve.skills.serve import main as serve

    return serve(args.rest)


def _run(args: argparse.Namespace) -> int:
    from carve.runtime.run import RunOptions, run_command

    _check_output("--trace-out", args.trace_out)
    _check_output("--record", args.record, makes_directories=True)  # PNG frames: a directory it creates
    _check_output("--plot", args.plot)
    return run_command(RunOptions(
        args.tree, properties=args.properties, no_properties=args.no_properties, blackboard=args.blackboard,
        skills=args.skills, skills_config=args.skills_config, script=args.script, registry=args.registry,
        realtime=args.realtime,
        period_ms=args.period_ms,
        exactly=args.exactly, semantics=args.semantics, enums=tuple(args.enum), max_ticks=args.max_ticks or None, trace_out=args.trace_out,
        on_violation=args.on_violation, tick_bound_ms=args.tick_bound_ms, halt_bound_ms=args.halt_bound_ms,
        timeout_s=args.timeout, quiet=args.quiet, robot=args.robot, scene=args.scene, fault=args.fault,
        record=args.record, plot=args.plot, groot2_port=args.groot2, groot2_linger_s=args.groot2_linger_s))


def _monitor(args: argparse.Namespace) -> int:
    from carve.monitor.session import MonitorOptions, monitor_command

    _check_output("--trace-out", args.trace_out)
    return monitor_command(MonitorOptions(
        args.address, args.tree, args.properties, period_ms=args.period_ms, gap_ms=args.gap_ms, poll_ms=args.poll_ms,
        duration_s=args.duration_s, trace_out=args.trace_out, on_violation=args.on_violation, exactly=args.exactly,
        semantics=args.semantics, enums=tuple(args.enum), timeout_s=args.timeout, quiet=args.quiet))


_MONITOR_EXIT_CODES = """\
exit codes:
  0  no monitor violated, and the executor's ticks followed to the end (the root finished,
     the executor halted the tree, --duration-s, Ctrl-C)
  1  some monitor violated (whatever --on-violation says)
  2  bad input: a file that does not load, the executor's tree differs from TREE.xml (the
     first differing uid is shown), no Groot2 publisher answers at the address
  3  no monitor violated in the ticks followed, but the stream could not be followed to the
     end: transitions lost, a tick carve's model of BT.CPP does not reproduce, the executor
     stopped answering"""


def _show(args: argparse.Namespace) -> int:
    from carve.model.outline import outline

    print(outline(_load(args.tree, args.semantics)))
    return 0


def _init(args: argparse.Namespace) -> int:
    from carve.init import write_starter

    written = write_starter(_load(args.tree, args.semantics), args.tree, args.output, args.force)
    print(written.summary(args.tree))
    return 0


def _nodes_export(args: argparse.Namespace) -> int:
    from carve.model.contracts_yaml import load_contracts, resolve_path
    from carve.model.nodes_model_export import contract_models, library_models, models_xml

    _check_output("--output", args.output)
    version = int(args.semantics)
    contracts = load_contracts(*(resolve_path(path, None) for path in args.contracts))
    models = library_models(version, args.include_builtin) + contract_models(contracts)
    text = models_xml(models, version)
    if args.output is None:
        sys.stdout.write(text)
        return 0
    with open(args.output, "w", encoding="utf-8") as out:
        out.write(text)
    print(f"{args.output}: the models of {len({m.id for m in models})} node types (BTCPP_format {version})",
          file=sys.stderr)
    return 0


def _tick_count(text: str) -> int:
    """A number of root ticks: a positive integer (argparse reports the error and exits with 2)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer number of root ticks, found '{text}'")
    return value


def _positive_count(text: str) -> int:
    """A count of at least 1 (argparse reports the error and exits with 2)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number of at least 1, found '{text}'")
    return value


def _positive_ms(text: str) -> int:
    """A period in [ms]: a positive integer (argparse reports the error and exits with 2)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer number of milliseconds, found '{text}'")
    return value


_SCRIPT_FORMAT = ("one line per leaf, 'NAME: R, R, S' (its successive results; the last repeats), 'R*3' for "
                  "R, R, R, a trailing '*' to cycle, 'default: S' for the leaves not listed")
_SCRIPT_HELP = "leaf script: " + _SCRIPT_FORMAT
_VERIFY_EXIT_CODES = """\
exit codes:
  0  every property proved (a reachable one: reached)
  1  some property violated (a reachable one: unreachable)
  2  bad input: a file, option or value carve cannot use, or a tree that cannot be loaded
  3  none violated, but some undecided: UNKNOWN (a timeout or a solver's unknown is never
     a pass), or HOLDS UP TO K TICKS (no proof) without --allow-bounded
  4  carve itself failed (a bug; the message says so): nothing was decided"""


def _command(commands: argparse._SubParsersAction[argparse.ArgumentParser], name: str, summary: str,
             epilog: str | None = None) -> argparse.ArgumentParser:
    """A subcommand whose own --help starts with its summary (and ends with ``epilog``,
    kept as written: exit codes)."""
    return commands.add_parser(name, help=summary, description=summary[0].upper() + summary[1:] + ".",
                               epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="carve", description="Verify and run BehaviorTree.CPP trees.")
    parser.add_argument("--version", action="version", version=f"carve {_version()}",
                        help="print carve's version and exit")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                     help="one of these ('carve COMMAND --help' for its own):")

    tick = _command(commands, "tick", "tick a tree with scripted leaves and print the trace")
    tick.add_argument("tree", help="BehaviorTree.CPP XML file")
    tick.add_argument("--script", required=True, help=_SCRIPT_HELP)
    tick.add_argument("--ticks", type=_tick_count, required=True, help="number of root ticks (at least 1)")
    tick.add_argument("--exactly", action="store_true", help="tickExactlyOnce instead of tickOnce (BT.CPP 4.10)")
    tick.add_argument("--semantics", choices=("3", "4"), help=_SEMANTICS_HELP)
    tick.add_argument("--period-ms", type=_positive_ms, default=100,
                      help="simulated time per tick in [ms] (default 100)")
    tick.set_defaults(run=_tick)

    lint = _command(commands, "lint", "load trees and report problems without running anything",
                    "exit codes:\n  0  every tree loads (warnings may be printed)\n"
                    "  2  some tree has errors, or cannot be read")
    lint.add_argument("trees", nargs="+", help="BehaviorTree.CPP XML files")
    lint.add_argument("--only-bt", action="store_true",
                      help="skip (with a note) XML files that are not BehaviorTree.CPP files: those whose document "
                           "element is not <root>, as a ROS package.xml, a URDF or a launch file (the pre-commit "
                           "hook's choice)")
    lint.set_defaults(run=_lint)

    verify = _command(commands, "verify", "prove or refute the properties of a tree with its contracts",
                      _VERIFY_EXIT_CODES)
    verify.add_argument("paths", nargs="+", metavar="PATH",
                        help="TREE.xml PROPS.yaml (the properties file names the contracts it uses); or, to "
                             "verify many trees at once, directories (every TREE.xml with a TREE.yaml beside it) "
                             "and list files (.yaml: entries 'tree: ...' and 'properties: ...')")
    verify.add_argument("--engine", default="auto", choices=ENGINES,
                        help="auto (explicit states, then BMC, PDR and k-induction), explicit, bmc (bounded: "
                             "shortest counterexamples), kind (k-induction), pdr (Z3 Spacer) (default: auto)")
    verify.add_argument("--timeout", type=float, default=30.0, help="time limit per property in [s] (default 30)")
    verify.add_argument("--jobs", type=_positive_count, default=1,
                        help="processes that decide properties with the symbolic engines at once (default 1; "
                             "the number of CPUs is a good choice for many properties)")
    verify.add_argument("--mode", choices=("once", "exactly", "root"),
                        help="how the root is ticked: once (tickOnce) or exactly (tickExactlyOnce) under BT.CPP "
                             "4.10, root (tickRoot) under 3.8; default: once, or root for 3.8")
    verify.add_argument("--semantics", choices=("3", "4"), help=_SEMANTICS_HELP)
    verify.add_argument("--period-ms", type=_positive_ms, default=100,
                        help="simulated time between root ticks in [ms], what timers (Timeout, Delay, Sleep, "
                             "RateController) count (default 100)")
    verify.add_argument("--format", default="text", choices=("text", "sarif", "junit"),
                        help="report format: text (default), sarif (SARIF 2.1.0, for code scanning) or junit")
    verify.add_argument("--output", help="write the report to this file instead of standard output")
    verify.add_argument("--trace-out", help="write the first counterexample (or witness) as JSON lines; with many "
                                            "trees a directory, one file per tree")
    verify.add_argument("--html", metavar="FILE",
                        help="write the first counterexample (or witness) as a self-contained HTML page: the "
                             "tree coloured tick by tick, with a slider; with many trees a directory, one file "
                             "per tree")
    verify.add_argument("--cache", metavar="DIR",
                        help="keep definite verdicts in DIR and reuse them while the tree, its includes, "
                             "properties, contracts, settings and carve itself are byte for byte the same")
    verify.add_argument("--shard", metavar="K/N",
                        help="check only the K-th of N equal shares of the (tree, property) pairs, for a CI "
                             "matrix of N machines")
    verify.add_argument("--property", action="append", help="check only this property (repeatable)")
    verify.add_argument("--strict", action="store_true", help="fail when a leaf has no contract")
    verify.add_argument("--allow-bounded", action="store_true",
                        help="let HOLDS UP TO K (no proof) pass the exit code")
    verify.add_argument("--quiet", action="store_true",
                        help="print only each property's verdict line and the summary: no counterexamples, "
                             "notes, warnings nor lints (a SARIF or JUnit report is unchanged)")
    verify.set_defaults(run=_verify)

    replay = _command(commands, "replay", "re-run a counterexample on the runtime core and confirm it",
                      "exit codes:\n  0  the trace replays: the counterexample, witness or run is confirmed\n"
                      "  1  it does not replay, or has no tick\n  2  bad input")
    replay.add_argument("trace", help="trace file written by carve verify --trace-out or carve run (JSON lines); a "
                                      "trace cut by a killed run replays as far as it goes, and says so")
    replay.add_argument("--properties", help="properties file (default: the one named in the trace)")
    replay.add_argument("--html", metavar="FILE", help="also write the trace as a self-contained HTML page (the "
                                                       "tree coloured tick by tick, with a slider)")
    replay.set_defaults(run=_replay)

    skills = _command(commands, "skills", "skill servers: 'carve skills serve CONFIG'")
    skills.add_argument("action", choices=("serve",), help="serve: start the servers CONFIG lists and serve until "
                                                           "interrupted")
    skills.add_argument("rest", nargs=argparse.REMAINDER, metavar="CONFIG ...",
                        help="the servers' YAML configuration and serve's options ('carve skills serve --help')")
    skills.set_defaults(run=_skills)

    run = commands.add_parser("run", help="run a tree against its skills, monitoring its contracts and properties",
                              description="Run a tree against its skills (seed skills on a MuJoCo robot by "
                                          "default) while runtime monitors check its contracts and properties. "
                                          "Exit code 0: the tree succeeded and no monitor was violated; 1: "
                                          "otherwise; 2: bad input.")
    run.add_argument("tree", help="BehaviorTree.CPP XML file")
    run.add_argument("--properties", help="properties YAML file (default: properties/<tree stem>.yaml if it exists)")
    run.add_argument("--no-properties", action="store_true", help="monitor no contracts nor properties")
    run.add_argument("--blackboard", help="blackboard .ini (default: the skills configuration's, else <tree>.ini)")
    run.add_argument("--skills", default="local", choices=("local", "remote", "scripted"),
                     help="skills in this process (default), as Thrift servers, one process each, or the "
                          "answers of a leaf script (no skills, no robot)")
    run.add_argument("--registry", metavar="FILE|HOST:PORT",
                     help="with --skills remote: start nothing, find skill servers that already run (carve skills "
                          "serve) through this registry file or name service, and tick on the wall clock")
    run.add_argument("--script", help="the leaf script of --skills scripted (default: <tree>.script next to the "
                                      "tree), as carve tick's: " + _SCRIPT_FORMAT)
    run.add_argument("--skills-config", help="carve skills serve configuration (default: <tree>.skills.yaml next to "
                                              "the tree, else the seed skills)")
    run.add_argument("--realtime", action="store_true", help="tick on the wall clock instead of simulated time")
    run.add_argument("--period-ms", type=int, default=100, help="time between root ticks in [ms] (default 100)")
    run.add_argument("--exactly", action="store_true", help="tickExactlyOnce instead of tickOnce (BT.CPP 4.10)")
    run.add_argument("--semantics", choices=("3", "4"), help=_SEMANTICS_HELP)
    run.add_argument("--max-ticks", type=int, default=1000, help="stop (halting the tree) after N ticks "
                                                                 "(default 1000; 0: no limit)")
    run.add_argument("--trace-out", help="run trace, JSON lines (default: <tree stem>.run.jsonl)")
    run.add_argument("--on-violation", default="log", choices=("log", "halt", "fail"),
                     help="on a violated monitor: log it and go on (default), halt the tree, or fail the run")
    run.add_argument("--tick-bound-ms", type=float, help="how long a skill may take to answer a tick in [ms] "
                                                         "(default: the period)")
    run.add_argument("--halt-bound-ms", type=float, default=500.0,
                     help="how long a skill may take to acknowledge a halt in [ms] (default 500)")
    run.add_argument("--timeout", type=float, default=0.5, help="remote skills: time limit of every call in [s]")
    run.add_argument("--quiet", action="store_true", help="no line per tick, only violations and the summary")
    run.add_argument("--robot", default="mujoco", help="the robot the seed skills drive: mujoco (default: the MuJoCo "
                                                        "kitchen carve ships, as sim/kitchen.xml) or kinematic (no "
                                                        "physics)")
    run.add_argument("--scene", help="the MuJoCo model (default: the kitchen carve ships; sim/kitchen.xml in "
                                     "carve's repository is a copy to start from)")
    run.add_argument("--fault", help="inject a fault into the MuJoCo world: bottle_moved, grasp_slip or base_blocked")
    run.add_argument("--record", metavar="PATH", help="render the run offscreen: a video (.mp4, .gif) or PNG frames "
                                                      "(a directory); with a plot (PATH with .png)")
    run.add_argument("--plot", metavar="FILE.png", help="plot the base's path and the skills' timeline")
    run.add_argument("--groot2", nargs="?", const=1667, type=int, metavar="PORT",
                     help="publish the run live over the Groot2 protocol, as BT.CPP 4's Groot2Publisher, on PORT "
                          "(default 1667) and PORT+1, for Groot2 or btview (needs pyzmq: pip install '.[groot2]')")
    run.add_argument("--groot2-linger-s", type=float, default=0.0, metavar="S",
                     help="with --groot2: keep serving the run's last state for S seconds after it ends (Ctrl-C "
                          "ends it early)")
    run.set_defaults(run=_run)

    monitor = _command(commands, "monitor", "attach to a running BT.CPP 4 executor (its Groot2Publisher) and "
                                            "monitor its tree's contracts and properties live", _MONITOR_EXIT_CODES)
    monitor.add_argument("address", metavar="groot2://HOST:PORT",
                         help="the executor's Groot2Publisher (ZeroMQ REQ/REP; the port defaults to 1667)")
    monitor.add_argument("tree", help="the BehaviorTree.CPP XML file the executor runs (checked against its "
                                      "FULLTREE answer, node by node)")
    monitor.add_argument("properties", help="properties YAML file (it names the contracts it uses)")
    monitor.add_argument("--period-ms", type=_positive_ms, default=100,
                         help="the executor's tick period in [ms] (default 100): the ticks that change no status "
                              "leave no transition and are counted from the time between the others")
    monitor.add_argument("--gap-ms", type=float,
                         help="transitions more than this far apart in [ms] are in different ticks (default: half "
                              "the period)")
    monitor.add_argument("--poll-ms", type=float, default=5.0,
                         help="how often the transitions (and blackboard) are asked for in [ms] (default 5; the "
                              "publisher keeps at most 1,000 transitions between two polls)")
    monitor.add_argument("--duration-s", type=float, help="stop monitoring after S seconds (default: until the "
                                                          "root finishes, the tree is halted, or Ctrl-C)")
    monitor.add_argument("--trace-out", help="the trace, JSON lines, replayable with carve replay (default: <tree "
                                             "stem>.monitor.jsonl)")
    monitor.add_argument("--on-violation", default="log", choices=("log", "stop"),
                         help="on a violated monitor: log it and go on (default), or stop monitoring (the executor "
                              "goes on: carve cannot halt its tree)")
    monitor.add_argument("--exactly", action="store_true",
                         help="the executor ticks with tickExactlyOnce instead of tickOnce")
    monitor.add_argument("--semantics", choices=("4",), help="the BT.CPP whose tick semantics the tree gets: 4 "
                                                             "(BT.CPP 4.10; Groot2Publisher is BT.CPP 4's)")
    monitor.add_argument("--timeout", type=float, default=1.0,
                         help="time limit of every request in [s] (default 1; 3 in a row unanswered: the executor "
                              "is gone)")
    monitor.add_argument("--quiet", action="store_true", help="no line per tick, only violations and the summary")
    monitor.set_defaults(run=_monitor)

    for command in (tick, lint, verify, replay, run, monitor):
        command.add_argument("--enum", action="append", default=[], metavar="NAME=VALUE",
                             help="a scripting enum value, as BT.CPP's registerScriptingEnum (repeatable)")

    show = _command(commands, "show", "print a tree as an outline with uids and lines")
    show.add_argument("tree", help="BehaviorTree.CPP XML file")
    show.add_argument("--semantics", choices=("3", "4"), help=_SEMANTICS_HELP)
    show.set_defaults(run=_show)

    init = _command(commands, "init", "write starter contracts and properties for a tree, which carve verify "
                                      "checks at once",
                    "exit codes:\n  0  both files written\n  2  bad input: the tree does not load, or a file "
                    "exists (--force replaces it)")
    init.add_argument("tree", help="BehaviorTree.CPP XML file (Nav2's nodes get carve:contracts/nav2.yaml, every "
                                   "other leaf a permissive contract)")
    init.add_argument("-o", "--output", metavar="DIR",
                      help="directory for TREE_STEM.contracts.yaml and TREE_STEM.yaml (the properties), created "
                           "when missing (default: the tree's directory)")
    init.add_argument("--force", action="store_true", help="replace the starter files when they exist")
    init.add_argument("--semantics", choices=("3", "4"), help=_SEMANTICS_HELP)
    init.set_defaults(run=_init)

    for command in (tick, lint, verify, replay, run, monitor, show, init):
        command.add_argument("--plugin", action="append", default=[], metavar="MODULE|FILE",
                             help="a plugin of control nodes and decorators: a module on the Python path, or a "
                                  "Python file, whose CARVE_NODES lists them (repeatable; installed plugins of the "
                                  "entry point group carve.nodes are used too; see docs/plugins.md)")
        command.add_argument("--nodes", action="append", default=[], metavar="FILE.xml",
                             help="a palette of node models (a TreeNodesModel file, as Groot2 and carve nodes "
                                  "export write it): its leaves are known, with exactly its ports (repeatable)")

    nodes = _command(commands, "nodes", "the node types carve knows: 'carve nodes export' writes them for Groot2")
    node_actions = nodes.add_subparsers(dest="action", required=True, metavar="ACTION",
                                        help="one of these ('carve nodes ACTION --help' for its own):")
    export = _command(node_actions, "export", "write the node types carve knows as a TreeNodesModel file (Groot2's "
                                              "palette): Nav2's nodes and the leaves of the contracts files, with "
                                              "their ports and descriptions")
    export.add_argument("--contracts", nargs="+", action="extend", default=[], metavar="FILE",
                        help="contracts files (YAML) whose leaves to add, each an Action or Condition whose input "
                             "ports are the $port references of its contract (repeatable; carve:PATH is a file of "
                             "the installed carve, e.g. carve:skills/contracts/seed.yaml)")
    export.add_argument("--semantics", choices=("3", "4"), default="4",
                        help="the BT.CPP the file is for: 4 (BT.CPP 4.10, BTCPP_format=\"4\", the default) or 3 "
                             "(BT.CPP 3.8): which built-in nodes there are and how their ports are spelt")
    export.add_argument("--include-builtin", action="store_true",
                        help="also write BT.CPP's own nodes (Sequence, Fallback, Repeat, ...), which BT.CPP's "
                             "writeTreeNodesModelXML leaves out unless asked, as Groot2 knows them already")
    export.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of standard output")
    export.set_defaults(run=_nodes_export)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if not hasattr(args, "plugin"):  # a command that loads no tree
            return int(args.run(args))
        from carve.plugins import node_sources

        with node_sources(args.plugin, args.nodes) as sources:
            for warning in sources.warnings:
                print(warning, file=sys.stderr)
            return int(args.run(args))
    except CarveError as exc:
        print(exc, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader went away (carve ... | head): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a file that went away or could not be written mid-way: bad input, no traceback
        if exc.filename is None:
            return _internal_error(exc)
        print(CarveError(f"cannot use {exc.filename}: {exc.strerror}"), file=sys.stderr)
        return 2
    except Exception as exc:  # a bug of carve's: an exit code of its own, never one that reads as a verdict
        return _internal_error(exc)


#: The exit code of a failure of carve itself (not of the input, not a verdict).
INTERNAL_ERROR = 4


def _internal_error(exc: BaseException) -> int:
    import traceback

    traceback.print_exception(exc, file=sys.stderr)
    print(f"carve: internal error ({type(exc).__name__}): a bug in carve, not in the input; nothing was decided. "
          f"Please report it with the command and its files. Exit code {INTERNAL_ERROR}.", file=sys.stderr)
    return INTERNAL_ERROR


if __name__ == "__main__":
    sys.exit(main())
