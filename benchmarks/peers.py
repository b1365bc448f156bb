"""carve next to NuSMV 2.5.4 on BehaVerify's benchmark families, in one run.

Problems (``peer_families.py`` writes each once, as carve's XML + YAML and as an SMV
model, so both tools answer the same question):

- ``checklist hold0`` / ``checklist viol0``, n = 50, 100, 200: one invariant that holds /
  one violated at tick 1; ``checklist all 2n``: all 2n of them, at n <= 50 only.
- ``binary below_top`` / ``binary at_most_top``, L = 8..12: ``counter < 2^L`` (violated at
  tick 2^L: a deep counterexample) / ``counter <= 2^L`` (holds).

What is measured: the CPU seconds (user + system) of one whole process per check, from
``resource.getrusage(RUSAGE_CHILDREN)`` deltas around it, so both include start-up,
parsing and printing the counterexamples:

- NuSMV: ``NuSMV model.smv``: plain BDD checking, one INVARSPEC per property (forward
  reachability); ``--ltl`` writes ``LTLSPEC G (...)`` instead, ``--nusmv-flags`` adds
  flags. ``-dynamic -coi`` measured no faster here (L = 11: 27 s against 24 s plain;
  checklist: the same), so the default is plain. NuSMV builds each counterexample with
  the value of every DEFINE in every state: at L >= 11 that is most of its time (L = 11
  with ``-dcx``, no counterexample: 2.5 s instead of 25 s).
- carve: ``carve verify --timeout T --jobs J tree.xml properties.yaml`` (the entry point, or
  ``python -c 'carve.cli.main'`` when it is missing); carve also checks its two built-in
  properties (resource_exclusion, contract_preconditions), as every user gets them. The
  column ``carve checks [s]`` is the sum of the per-property times carve reports (its
  engines, wall clock, in the process: no start-up, parsing or printing).

Each check runs ``--repeat`` times (default 3), NuSMV and carve alternating, and the
median is shown; a run that times out (``--timeout-s``, wall clock, the process group is
killed) or takes longer than ``--once-above`` seconds (default 30) is not repeated
(column ``runs``: NuSMV's/carve's). Verdicts per property: ``holds``, ``viol@K`` (a
counterexample whose last state is tick K; NuSMV's trace of K+1 states), ``viol`` (LTL:
a lasso, no single tick), ``unknown``, ``holds<=K`` (carve's HOLDS UP TO K TICKS),
``timeout``, ``error``. ``agree`` is ``yes`` when every property got the same definite
verdict from both, ``NO`` when one differs, ``n/a`` otherwise (a timeout, UNKNOWN, ...).

The default run takes about 17 minutes on 2 cores (carve's L = 12 runs time out).

usage: python benchmarks/peers.py [--only checklist|binary] [--sizes N ...] [--repeat 3]
       [--timeout-s 120] [--once-above 30] [--nusmv PATH] [--ltl] [--nusmv-flags "..."]
       [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import resource
import shlex
import signal
import statistics
import subprocess
import sys
import shutil
import tempfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from peer_families import BINARY_PROBLEMS, CHECKLIST_PROBLEMS, Problem, problem

#: The NuSMV binary: $NUSMV, else ``NuSMV`` on the PATH (None: not found).
DEFAULT_NUSMV = os.environ.get("NUSMV") or shutil.which("NuSMV")
SIZES = {"checklist": [50, 100, 200], "binary": [8, 9, 10, 11, 12]}
ALL_MAX_N = 50  # "checklist all 2n" only up to this n
BUILTINS = ("resource_exclusion", "contract_preconditions")
LABELS = {"hold0": "hold0", "viol0": "viol0", "all": "all 2n"}

#: A verdict per property name.
Verdicts = dict[str, str]


@dataclass
class Run:
    """One process: its CPU seconds, verdicts, and for carve the engines' own seconds."""

    cpu_s: float
    verdicts: Verdicts
    timed_out: bool = False
    error: str = ""
    inner_s: float | None = None


def timed(command: list[str], timeout_s: float, cwd: Path) -> tuple[float, str, str, int | None]:
    """Run ``command``; (CPU seconds of it and its waited-for children, stdout, stderr,
    return code or None after a timeout)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with subprocess.Popen(command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          start_new_session=True) as proc:
        try:
            out, err = proc.communicate(timeout=timeout_s)
            code: int | None = proc.returncode
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # its own session: the engines' children too
            out, err = proc.communicate()
            code = None
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, out, err, code


# --- NuSMV ------------------------------------------------------------------------------

_NUSMV_RESULT = re.compile(r"^-- (?:invariant|specification) .*\bis (true|false)\s*$")


def parse_nusmv(text: str, names: list[str]) -> Verdicts:
    """Verdicts from NuSMV's output: its results come in the file's order (one kind of
    spec per file), a false one followed by its counterexample's states."""
    results: list[tuple[bool, int, bool]] = []  # (true, states of the trace, lasso)
    for line in text.splitlines():
        match = _NUSMV_RESULT.match(line)
        if match:
            results.append((match.group(1) == "true", 0, False))
        elif results and line.startswith("-> State: "):
            true, states, lasso = results[-1]
            results[-1] = (true, states + 1, lasso)
        elif results and line.startswith("-- Loop starts here"):
            results[-1] = (results[-1][0], results[-1][1], True)
    if len(results) != len(names):
        raise ValueError(f"NuSMV answered {len(results)} specifications, expected {len(names)}")
    return {name: "holds" if true else ("viol" if lasso else f"viol@{states - 1}")
            for name, (true, states, lasso) in zip(names, results)}


def run_nusmv(nusmv: str, flags: list[str], model: Path, names: list[str], timeout_s: float) -> Run:
    cpu, out, err, code = timed([nusmv, *flags, model.name], timeout_s, model.parent)
    if code is None:
        return Run(cpu, {n: "timeout" for n in names}, timed_out=True)
    try:
        return Run(cpu, parse_nusmv(out, names))
    except ValueError as exc:
        return Run(cpu, {n: "error" for n in names}, error=f"{exc}: {(err or out)[-400:]}")


# --- carve ------------------------------------------------------------------------------

_CARVE_LINE = re.compile(r"^(PROVED|VIOLATED|UNKNOWN|HOLDS UP TO (\d+) TICKS|REACHABLE|UNREACHABLE)\s+(\S+)"
                         r"(?: at tick (\d+))?\s+\[[^,\]]*, ([\d.]+) s\]")


def parse_carve(text: str) -> tuple[Verdicts, float]:
    """Verdicts from ``carve verify``'s summary lines, and the sum of their seconds."""
    verdicts: Verdicts = {}
    seconds = 0.0
    for line in text.splitlines():
        match = _CARVE_LINE.match(line)
        if not match:
            continue
        word, bound, name, tick, spent = match.groups()
        seconds += float(spent)
        if word == "PROVED":
            verdicts[name] = "holds"
        elif word == "VIOLATED":
            verdicts[name] = f"viol@{tick}" if tick else "viol"
        elif bound:
            verdicts[name] = f"holds<={bound}"
        else:
            verdicts[name] = word.lower()
    return verdicts, seconds


def carve_command() -> list[str]:
    """The ``carve`` entry point of this interpreter's environment, else the same via -c."""
    entry = Path(sys.executable).with_name("carve")
    if entry.is_file():
        return [str(entry)]
    return [sys.executable, "-c", "import sys; from carve.cli import main; sys.exit(main(sys.argv[1:]))"]


def run_carve(tree: Path, properties: Path, names: list[str], timeout_s: float, jobs: int = 1) -> Run:
    command = carve_command() + ["verify", "--timeout", f"{timeout_s:g}", "--jobs", str(jobs), tree.name,
                                 properties.name]
    cpu, out, err, code = timed(command, timeout_s, tree.parent)
    if code is None:
        return Run(cpu, {n: "timeout" for n in names}, timed_out=True)
    verdicts, inner = parse_carve(out)
    missing = [n for n in names if n not in verdicts]
    if code == 2 or missing:
        return Run(cpu, {n: verdicts.get(n, "error") for n in [*names, *BUILTINS]},
                   error=f"exit {code}: {err.strip()[-400:]}", inner_s=inner)
    return Run(cpu, verdicts, inner_s=inner)


# --- the table --------------------------------------------------------------------------

DEFINITE = re.compile(r"^(holds|viol(@\d+)?)$")


def same(a: str, b: str) -> bool:
    """Two definite verdicts agree; a violation without a tick (LTL) matches any tick."""
    if a.startswith("viol") and b.startswith("viol"):
        return a == b or "@" not in a or "@" not in b
    return a == b


def agree(nusmv: Verdicts, carve: Verdicts, names: list[str]) -> str:
    pairs = [(nusmv.get(n, "error"), carve.get(n, "error")) for n in names]
    if any(DEFINITE.match(a) and DEFINITE.match(b) and not same(a, b) for a, b in pairs):
        return "NO"
    return "yes" if all(DEFINITE.match(a) and DEFINITE.match(b) for a, b in pairs) else "n/a"


def summary(run: Run, names: list[str]) -> str:
    """One property's verdict, or counts ("50 holds, 50 viol@1"); carve's built-ins are
    named only when they are not proved."""
    if run.error or run.timed_out:
        return "error" if run.error else "timeout"
    verdicts = run.verdicts
    counts = Counter(verdicts.get(n, "error") for n in names)
    if len(names) == 1:
        text = verdicts.get(names[0], "error")
    elif len(counts) == 1:
        text = f"all {next(iter(counts))}"
    else:
        text = ", ".join(f"{number} {verdict}" for verdict, number in counts.most_common())
    odd = [f"{b} {verdicts[b]}" for b in BUILTINS if b in verdicts and verdicts[b] != "holds"]
    return text + (f" (+{', '.join(odd)})" if odd else "")


def seconds(runs: list[Run], timeout_s: float) -> tuple[str, float | None]:
    if any(r.timed_out for r in runs):
        return f">{timeout_s:g} wall", None
    value = statistics.median(r.cpu_s for r in runs)
    return f"{value:.3f}", value


def ratio(nusmv: float | None, carve: float | None, timeout_s: float) -> str:
    if nusmv is not None and carve is not None:
        return f"{nusmv / carve:.3g}" if carve > 0 else "-"
    if nusmv is None and carve is not None and carve > 0:
        return f">{timeout_s / carve:.3g}"
    if carve is None and nusmv is not None:
        return f"<{nusmv / timeout_s:.3g}"
    return "-"


COLUMNS = ["problem", "size", "NuSMV [s]", "carve [s]", "NuSMV/carve", "NuSMV verdict", "carve verdict", "agree",
           "carve checks [s]", "runs"]


def row(cells: list[str]) -> str:
    widths = [18, 4, 11, 11, 11, 20, 20, 5, 16, 5]
    return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |"


def measure(p: Problem, work: Path, args: argparse.Namespace) -> list[str]:
    """Run NuSMV and carve on one problem (alternating, ``args.repeat`` times); its row."""
    tree, properties, model = p.write(work / f"{p.family}-{p.name}-{p.size}", args.ltl)
    names = [name for name, _ in p.specs]
    flags = shlex.split(args.nusmv_flags)
    nusmv_runs: list[Run] = []
    carve_runs: list[Run] = []

    def again(runs: list[Run]) -> bool:  # a timeout, an error or a long run is not repeated
        return not runs or not (runs[-1].timed_out or runs[-1].error or runs[-1].cpu_s > args.once_above)

    for _ in range(args.repeat):
        if again(nusmv_runs):
            nusmv_runs.append(run_nusmv(args.nusmv, flags, model, names, args.timeout_s))
        if again(carve_runs):
            carve_runs.append(run_carve(tree, properties, names, args.timeout_s, args.jobs))
    for tool, runs in (("NuSMV", nusmv_runs), ("carve", carve_runs)):
        for r in runs:
            if r.error:
                print(f"  {tool} on {p.family} {p.name} {p.size}: {r.error}", file=sys.stderr)
    n_text, n_s = seconds(nusmv_runs, args.timeout_s)
    c_text, c_s = seconds(carve_runs, args.timeout_s)
    inner = [r.inner_s for r in carve_runs if r.inner_s is not None and not r.timed_out]
    return [f"{p.family} {LABELS.get(p.name, p.name)}", str(p.size), n_text, c_text, ratio(n_s, c_s, args.timeout_s),
            summary(nusmv_runs[-1], names), summary(carve_runs[-1], names),
            agree(nusmv_runs[-1].verdicts, carve_runs[-1].verdicts, names),
            f"{statistics.median(inner):.2f}" if inner else "-", f"{len(nusmv_runs)}/{len(carve_runs)}"]


def problems(only: str | None, sizes: list[int] | None) -> list[Problem]:
    chosen: list[Problem] = []
    for family, names in (("checklist", CHECKLIST_PROBLEMS), ("binary", BINARY_PROBLEMS)):
        if only and family != only:
            continue
        for size in sizes or SIZES[family]:
            chosen += [problem(family, name, size) for name in names
                       if not (name == "all" and size > ALL_MAX_N)]
    return chosen


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument("--only", choices=("checklist", "binary"))
    parser.add_argument("--sizes", type=int, nargs="+", help="n (checklist) or L (binary); needs --only")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--timeout-s", type=float, default=120.0, help="per process, wall clock (and carve's --timeout)")
    parser.add_argument("--once-above", type=float, default=30.0, help="a run longer than this [s] is not repeated")
    parser.add_argument("--nusmv", default=DEFAULT_NUSMV, help="the NuSMV binary (default: $NUSMV, else NuSMV on the PATH)")
    parser.add_argument("--nusmv-flags", default="", help='e.g. "-dynamic -coi" (default: none)')
    parser.add_argument("--ltl", action="store_true", help="LTLSPEC G (...) instead of INVARSPEC")
    parser.add_argument("--keep", type=Path, help="write the models here and keep them")
    parser.add_argument("--jobs", type=int, default=1, help="carve verify --jobs (default 1; NuSMV has one process)")
    args = parser.parse_args(argv)
    if args.sizes and not args.only:
        parser.error("--sizes needs --only (n and L are different sizes)")
    if args.nusmv is None or not (Path(args.nusmv).is_file() and os.access(args.nusmv, os.X_OK)):
        where = f"at {args.nusmv}" if args.nusmv else "on the PATH"
        print(f"no NuSMV binary {where} (give --nusmv PATH or NUSMV=PATH). Build NuSMV 2.5.4 with\n"
              "  bash benchmarks/build_nusmv.sh DIR      (from the repository's root; DIR/NuSMV-2.5.4/nusmv/NuSMV)\n"
              "It needs Debian's bison, flex, libreadline-dev, libexpat1-dev and zlib1g-dev\n"
              "(apt-get install bison flex libreadline-dev libexpat1-dev zlib1g-dev) and takes about 4 minutes.",
              file=sys.stderr)
        return 2
    load_before = os.getloadavg()
    print(row(COLUMNS))
    print(row(["-" * 18, "-" * 4] + ["-" * 11] * 3 + ["-" * 20] * 2 + ["-" * 5, "-" * 16, "-" * 5]))
    with tempfile.TemporaryDirectory(prefix="carve-peers-") as scratch:
        work = args.keep or Path(scratch)
        for p in problems(args.only, args.sizes):
            print(row(measure(p, work, args)), flush=True)
    load = os.getloadavg()
    spec = "LTLSPEC G" if args.ltl else "INVARSPEC"
    print(f"NuSMV 2.5.4 as `{' '.join(['NuSMV', *shlex.split(args.nusmv_flags), 'model.smv'])}` ({spec}); median of "
          f"{args.repeat} (runs > {args.once_above:g} s once); load average {load_before[0]:.2f} at start, "
          f"{load[0]:.2f}/{load[1]:.2f}/{load[2]:.2f} (1/5/15 min) at end; {machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
