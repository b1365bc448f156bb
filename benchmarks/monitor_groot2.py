"""carve monitor on a fast BT.CPP executor: does it miss a transition?

A tree of 201 nodes (a Parallel of 20 branches, each a KeepRunningUntilFailure over a
Sequence of 8 actions that answer RUNNING then SUCCESS, over and over) runs in a
behaviortreepy process (BT.CPP 4.8.2, ``tests/monitor/bt_process.py``) at 100 Hz for
``--seconds``, with BT.CPP's StdCoutLogger writing every status change it makes: the
executor's own record. ``carve monitor`` (in this process) follows it over the Groot2
protocol, with a property to check. The figures: the executor's transitions and ticks,
what the monitor received, how many it missed (compared in order, node by node), the
ticks it followed, and how far behind real time it was at the end.

    python benchmarks/monitor_groot2.py --seconds 10
"""

from __future__ import annotations

import argparse
import io
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from carve.groot2.protocol import Transition  # noqa: E402
from carve.monitor import session  # noqa: E402
from carve.monitor.session import Monitor, MonitorOptions  # noqa: E402
from carve.monitor.steps import Segmenter  # noqa: E402
from tests.groot2.helpers import free_port_pair  # noqa: E402

BRANCHES, LEAVES = 20, 8
STATUS = {"IDLE": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3, "SKIPPED": 4}
_LINE = re.compile(r"^\[[\d.]+\]: (\S+)\s+(\w+) -> (\w+)$")
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def write_case(directory: Path) -> tuple[Path, Path, Path]:
    branches = "\n".join(
        f'      <KeepRunningUntilFailure name="loop_{b}"><Sequence name="seq_{b}">'
        + "".join(f'<Work name="w_{b}_{i}"/>' for i in range(LEAVES)) + "</Sequence></KeepRunningUntilFailure>"
        for b in range(BRANCHES))
    tree = directory / "wide.xml"
    tree.write_text(f"""<root BTCPP_format="4" main_tree_to_execute="Wide">
  <BehaviorTree ID="Wide">
    <Parallel name="all" success_count="-1" failure_count="1">
{branches}
    </Parallel>
  </BehaviorTree>
  <TreeNodesModel><Action ID="Work"/></TreeNodesModel>
</root>
""")
    script = directory / "wide.script"
    script.write_text("default: R, S *\n")
    (directory / "wide.contracts.yaml").write_text(
        "contracts:\n  Work:\n    kind: action\n    running: {min_ticks: 1, max_ticks: 1}\n"
        "    outcomes: [SUCCESS]\n")
    properties = directory / "wide.yaml"
    properties.write_text("contracts: [wide.contracts.yaml]\nproperties:\n  - name: one_step_at_a_time\n"
                          "    never: running(w_0_0) && running(w_0_1)\n")
    return tree, script, properties


def executor_record(cout: Path, names: dict[str, int]) -> list[tuple[int, int]]:
    out = []
    for line in cout.read_text().splitlines():
        match = _LINE.match(_ANSI.sub("", line).strip())
        if match:
            out.append((names[match.group(1)], STATUS[match.group(3)]))
    return out


def missed(expected: list[tuple[int, int]], received: list[tuple[int, int]]) -> int:
    """The executor's transitions the monitor did not receive, node by node in order (a multiset difference)."""
    by_node: dict[int, list[int]] = {}
    for uid, status in expected:
        by_node.setdefault(uid, []).append(status)
    got: dict[int, list[int]] = {}
    for uid, status in received:
        got.setdefault(uid, []).append(status)
    lost = 0
    for uid, statuses in by_node.items():
        mine = got.get(uid, [])
        lost += max(0, len(statuses) - len(mine))
        lost += sum(1 for a, b in zip(statuses, mine) if a != b)
    return lost


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="how long the executor ticks (default 10)")
    parser.add_argument("--period-ms", type=int, default=10, help="the executor's period (default 10: 100 Hz)")
    parser.add_argument("--poll-ms", type=float, default=5.0, help="carve monitor --poll-ms (default 5)")
    args = parser.parse_args()
    from carve.model.xml_loader import load_tree

    with tempfile.TemporaryDirectory() as temp:
        directory = Path(temp)
        tree, script, properties = write_case(directory)
        names = {node.name: node.uid for node in load_tree(tree).nodes}
        ticks = int(args.seconds * 1000 / args.period_ms)
        port = free_port_pair()
        log, cout = directory / "ticks.jsonl", directory / "cout.txt"
        with open(cout, "w") as cout_file:
            process = subprocess.Popen(
                [sys.executable, "-m", "tests.monitor.bt_process", str(tree), str(script), "--port", str(port),
                 "--period-ms", str(args.period_ms), "--ticks", str(ticks), "--log", str(log), "--cout-log",
                 "--wait", "--linger-s", "600"], cwd=ROOT, stdin=subprocess.PIPE, stdout=cout_file,
                stderr=subprocess.PIPE, text=True)
            received: list[Transition] = []

            class Recorded(Segmenter):
                def add(self, transitions):  # type: ignore[no-untyped-def]
                    transitions = list(transitions)
                    received.extend(transitions)
                    super().add(transitions)

            session.Segmenter = Recorded  # type: ignore[misc]
            try:
                assert process.stderr is not None and process.stdin is not None
                assert process.stderr.readline().strip() == "ready"
                out = io.StringIO()
                monitor = Monitor(MonitorOptions(f"groot2://127.0.0.1:{port}", str(tree), str(properties),
                                                 period_ms=args.period_ms, poll_ms=args.poll_ms,
                                                 duration_s=args.seconds + 2, trace_out=str(directory / "t.jsonl"),
                                                 quiet=True), out, io.StringIO())
                monitor.prepare()
                started = time.monotonic()
                import threading
                threading.Timer(0.3, lambda: (process.stdin.write("go\n"), process.stdin.flush())).start()
                code = monitor.execute()
                wall = time.monotonic() - started
            finally:
                if process.stdin is not None:
                    process.stdin.close()
                try:
                    process.wait(30)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait(10)
        executed = executor_record(cout, names)
        got = [(t.uid, t.status) for t in received]
        executor_ticks = len(log.read_text().splitlines())
        lost = missed(executed, got)
        summary = out.getvalue()
        print(f"tree: {len(names)} nodes, ticked every {args.period_ms} ms for {args.seconds:g} s")
        print(f"executor: {executor_ticks} ticks, {len(executed)} transitions (StdCoutLogger)")
        print(f"monitor: {len(got)} transitions received in {monitor.rounds} polls (every {args.poll_ms:g} ms), "
              f"{monitor.follower.ticks} ticks followed of the executor's {executor_ticks}, exit code {code}, "
              f"{wall:.1f} s")
        print(f"missed transitions: {lost}; same sequence as the executor's: {got == executed}")
        if monitor.lost:
            print(f"not followed to the end: {monitor.lost}")
        print("monitor summary:", *[line for line in summary.splitlines() if line.startswith(("followed", "monitors"))],
              sep="\n  ")
    return 0 if lost == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
