"""How often this machine takes a CPU away from a running process, and for how long.

A busy loop pinned to each CPU in turn (one process per CPU, side by side) notes every
gap of more than 1 ms between two of its clock reads: time the CPU spent elsewhere
(another process, the kernel, or, on a virtual machine, the host). A periodic executor
cannot do better than such gaps allow: `executor_period.py`'s missed periods are single
ticks that met one or two of them.

    python benchmarks/cpu_stalls.py [--seconds 30]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from multiprocessing.queues import Queue


def _watch(cpu: int, seconds: float, out: Queue[tuple[int, list[float]]]) -> None:
    os.sched_setaffinity(0, {cpu})
    gaps: list[float] = []
    last = time.perf_counter()
    end = last + seconds
    while last < end:
        now = time.perf_counter()
        if now - last > 0.001:
            gaps.append(now - last)
        last = now
    out.put((cpu, gaps))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="how long each CPU is watched [s] (default 30)")
    args = parser.parse_args()
    context = multiprocessing.get_context("spawn")
    out: Queue[tuple[int, list[float]]] = context.Queue()
    cpus = sorted(os.sched_getaffinity(0))
    watchers = [context.Process(target=_watch, args=(cpu, args.seconds, out)) for cpu in cpus]
    for watcher in watchers:
        watcher.start()
    results = dict(out.get(timeout=args.seconds + 30) for _ in watchers)
    for watcher in watchers:
        watcher.join()
    print(f"a busy loop on each of {len(cpus)} CPUs for {args.seconds:g} s; load average {os.getloadavg()[0]:.1f}")
    for cpu in cpus:
        gaps = sorted(results[cpu])
        longest = f"{gaps[-1] * 1000:.1f} ms" if gaps else "none"
        print(f"CPU {cpu}: {len(gaps)} gaps > 1 ms, {sum(g > 0.005 for g in gaps)} > 5 ms, "
              f"{sum(g > 0.010 for g in gaps)} > 10 ms; the longest {longest}")


if __name__ == "__main__":
    main()
