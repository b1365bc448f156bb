"""``--cpus``: pin a benchmark and its server processes to chosen CPUs, as ``taskset -c`` would.

On a virtual machine a wake-up on another CPU can cost more than the round trip being
measured (about 80 us per round trip on the 2-CPU machine these figures come from), and
where the scheduler puts each server changes from run to run. Pinned, every process
shares the CPUs given and the figures measure the calls.
"""

from __future__ import annotations

import argparse
import os
from typing import Iterable


def add_cpus_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cpus", type=_cpu_set, default=None,
                        help="pin this process and every server process to these CPUs, e.g. 0 or 0,1 (as "
                             "taskset -c 0 would; default: no pinning)")


def pin(pids: Iterable[int | None], cpus: set[int] | None) -> None:
    """Pins this process and ``pids`` to ``cpus`` (None: leaves them where they are)."""
    if cpus is None:
        return
    for pid in [0, *pids]:
        if pid is not None:
            os.sched_setaffinity(pid, cpus)


def pinned_to(cpus: set[int] | None) -> str:
    """For a benchmark's heading: ``", every process pinned to CPU [0]"``, or nothing."""
    return f", every process pinned to CPU {sorted(cpus)}" if cpus else ""


def _cpu_set(text: str) -> set[int]:
    try:
        cpus = {int(cpu) for cpu in text.split(",")}
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected CPU numbers separated by commas (e.g. 0 or 0,1), found '{text}'")
    available = sorted(os.sched_getaffinity(0))
    if not cpus <= set(available):
        raise argparse.ArgumentTypeError(f"CPU {', '.join(map(str, sorted(cpus - set(available))))} is not "
                                         f"available; this machine has {available}")
    return cpus
