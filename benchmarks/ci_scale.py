"""CI at scale: `carve verify` over many trees, with and without the result cache, --jobs, --shard.

The workload is a list of trees, as a CI job would verify them: carve's shipped missions
and BehaVerify's benchmark families at sizes CI decides in seconds (each problem with all
its properties). Each configuration runs `carve verify LIST` as a fresh process and is
timed on the wall clock (median of --repeat runs):

- cold: no cache, one process; the reference;
- --jobs 2: the symbolic checks of each tree on two processes;
- cache, first run (empty cache; the verdicts are written) and unchanged (all reused);
- one tree edited: only that tree is verified again;
- --shard 1/2 and 2/2: the two halves a CI matrix of two machines would run (the
  matrix's time is the slower half).

Every configuration must give the same verdicts as the cold run; the script says so.

    python benchmarks/ci_scale.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

_HERE = Path(__file__).resolve().parent
if str(_HERE) not in sys.path:  # benchmarks/ is no package: its modules import each other by path
    sys.path.insert(0, str(_HERE))
import peer_families  # noqa: E402
from peers import carve_command, machine  # noqa: E402

ROOT = _HERE.parent
SHIPPED = [("trees/fetch_bottle.xml", "properties/fetch_bottle.yaml"),
           ("trees/unsafe/parallel_same_arm.xml", "trees/unsafe/parallel_same_arm.yaml"),
           ("trees/unsafe/grasp_before_find.xml", "trees/unsafe/grasp_before_find.yaml"),
           ("trees/unsafe/unbounded_retry.xml", "trees/unsafe/unbounded_retry.yaml")]
FAMILIES = [("checklist", 6), ("checklist", 10), ("binary", 4), ("binary", 5)]
VERDICT = re.compile(r"^(PROVED|VIOLATED|REACHABLE|UNREACHABLE|HOLDS UP TO \d+ TICKS|UNKNOWN)\s+(\S+)", re.M)


def workload(work: Path) -> Path:
    """Write the trees and the list file that names them; returns the list file."""
    entries = []
    for tree, props in SHIPPED:
        entries.append((ROOT / tree, ROOT / props))
    for family, size in FAMILIES:
        problem = peer_families.problem(family, "all" if family == "checklist" else "both", size)
        tree, props, _ = problem.write(work / f"{family}{size}")
        entries.append((tree, props))
    listing = work / "ci.yaml"
    listing.write_text("".join(f"- tree: {t}\n  properties: {p}\n" for t, p in entries))
    return listing


def run(args: list[str], cwd: Path) -> tuple[float, dict[tuple[str, str], str], int]:
    """Wall seconds, the verdicts by (tree section, property), and the exit code."""
    started = time.perf_counter()
    done = subprocess.run(carve_command() + ["verify", *args], cwd=cwd, capture_output=True, text=True)
    seconds = time.perf_counter() - started
    if done.returncode == 2:
        raise SystemExit(f"carve verify {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    verdicts: dict[tuple[str, str], str] = {}
    section = ""
    for line in done.stdout.splitlines():
        if line.startswith("== "):
            section = line[3:].split(" with ")[0]
        match = VERDICT.match(line)
        if match:
            verdicts[(section, match.group(2))] = match.group(1)
    return seconds, verdicts, done.returncode


Verdicts = dict[tuple[str, str], str]


def median_run(args: list[str], cwd: Path, repeat: int, before: Callable[[], None] | None = None
               ) -> tuple[float, Verdicts]:
    times: list[float] = []
    verdicts: Verdicts = {}
    for _ in range(repeat):
        if before is not None:
            before()
        seconds, verdicts, _ = run(args, cwd)
        times.append(seconds)
    return statistics.median(times), verdicts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per configuration (the median is shown)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        listing = str(workload(work))
        cache = work / "cache"
        edited = work / "checklist6/tree.xml"
        rows: list[tuple[str, float, Verdicts]] = []

        def clear() -> None:
            shutil.rmtree(cache, ignore_errors=True)

        def edit() -> None:  # a comment: the bytes change, the verdicts do not
            edited.write_text(edited.read_text() + f"\n<!-- edit {time.monotonic_ns()} -->\n")

        cold = median_run([listing], work, args.repeat)
        rows.append(("cold, 1 process (reference)", *cold))
        rows.append(("--jobs 2", *median_run([listing, "--jobs", "2"], work, args.repeat)))
        rows.append(("--cache, empty", *median_run([listing, "--cache", str(cache)], work, args.repeat, clear)))
        rows.append(("--cache, unchanged", *median_run([listing, "--cache", str(cache)], work, args.repeat)))
        rows.append(("--cache, one tree edited", *median_run([listing, "--cache", str(cache)], work, args.repeat,
                                                            edit)))
        halves = [median_run([listing, "--shard", f"{k}/2"], work, args.repeat) for k in (1, 2)]
        merged = {**halves[0][1], **halves[1][1]}
        rows.append(("--shard 1/2", *halves[0]))
        rows.append(("--shard 2/2", *halves[1]))
        reference_s, reference = cold
        print(f"# {machine()}")
        print(f"# {len(SHIPPED) + len(FAMILIES)} trees, {len(reference)} properties; wall seconds, median of "
              f"{args.repeat}")
        print("| configuration | seconds | vs cold | verdicts |")
        print("|---|---|---|---|")
        for name, seconds, verdicts in rows:
            same = verdicts == reference if not name.startswith("--shard") else set(verdicts) <= set(reference) and \
                all(reference[k] == v for k, v in verdicts.items())
            print(f"| {name} | {seconds:.2f} | {seconds / reference_s:.2f}x | "
                  f"{'same' if same else 'DIFFERENT'} ({len(verdicts)}) |")
        matrix_s = max(halves[0][0], halves[1][0])
        print(f"| matrix of 2 (slower shard) | {matrix_s:.2f} | {matrix_s / reference_s:.2f}x | "
              f"{'same' if merged == reference else 'DIFFERENT'} ({len(merged)}) |")
        different = any(v != reference for name, _, v in rows if not name.startswith("--shard")) or merged != reference
    return 1 if different else 0


if __name__ == "__main__":
    sys.exit(main())
