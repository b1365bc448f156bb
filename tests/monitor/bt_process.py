"""A BehaviorTree.CPP 4.8.2 executor (``behaviortreepy``) with scripted leaves and a Groot2Publisher: what ``carve monitor`` attaches to.

Run as a separate process (``python -m tests.monitor.bt_process TREE.xml SCRIPT --port P``):

1. loads TREE.xml into BT.CPP with every leaf the tree does not take from BT.CPP's
   built-ins registered from Python: the IDs in ``--conditions`` as simple conditions,
   every other one as a stateful action (``onStart`` and ``onRunning`` both answer the
   leaf's next result in SCRIPT, carve's leaf-script format, by the leaf's ``name``);
2. attaches ``Groot2Publisher(tree, P)`` and, with ``--cout-log FILE``, BT.CPP's
   ``StdCoutLogger`` (every status change, C++'s stdout redirected to FILE by the caller:
   the executor's own record of its transitions);
3. prints ``ready`` on standard error and, with ``--wait``, waits for a line on standard
   input before the first tick (so a monitor can attach first);
4. ticks with ``tickOnce`` every ``--period-ms`` on the wall clock (ticks stay on the
   period grid) until the root finishes or ``--ticks`` ticks, writing one JSON line per
   tick to ``--log`` (``{"tick": k, "at_s": 0.1, "root": "RUNNING", "leaves": ["a:R"]}``:
   when it ended, on the process's clock from the first tick, what the root returned and
   what each leaf answered, in order, ``name:H`` for a halt);
5. keeps the publisher up for ``--linger-s`` (or until standard input closes), then exits.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from pathlib import Path

import behaviortreepy as bt

from carve.model.xml_loader import load_tree
from carve.runtime.scripted import LeafScript, load_script
from carve.runtime.status import Status

_TO_BT = {Status.SUCCESS: bt.NodeStatus.SUCCESS, Status.FAILURE: bt.NodeStatus.FAILURE,
          Status.RUNNING: bt.NodeStatus.RUNNING}


class ScriptedLeaves:
    """The leaves' answers, by instance name, from a leaf script; halts are counted."""

    def __init__(self, script: LeafScript) -> None:
        self.script = script
        self.positions: dict[str, int] = {}
        self.events: list[str] = []  # this tick's calls: "name:R", "name:H"

    def answer(self, node: bt.TreeNode) -> bt.NodeStatus:
        name = node.name()
        index = self.positions.get(name, 0)
        self.positions[name] = index + 1
        result = self.script.plan(name).result(index)
        self.events.append(f"{name}:{result.name[0]}")
        return _TO_BT[result]

    def halted(self, node: bt.TreeNode) -> None:
        self.events.append(f"{node.name()}:H")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tree")
    parser.add_argument("script")
    parser.add_argument("--port", type=int, default=1667)
    parser.add_argument("--period-ms", type=float, default=100.0)
    parser.add_argument("--ticks", type=int, default=1000)
    parser.add_argument("--conditions", default="", help="comma-separated leaf IDs registered as conditions")
    parser.add_argument("--log", help="one JSON line per root tick")
    parser.add_argument("--cout-log", action="store_true", help="attach BT.CPP's StdCoutLogger (C++ stdout)")
    parser.add_argument("--wait", action="store_true", help="wait for a line on stdin before the first tick")
    parser.add_argument("--linger-s", type=float, default=1.0)
    args = parser.parse_args(argv)

    carve_tree = load_tree(args.tree)
    leaf_ids = sorted({node.id for node in carve_tree.nodes if node.external})
    conditions = {name for name in args.conditions.split(",") if name}
    leaves = ScriptedLeaves(load_script(args.script))
    factory = bt.BehaviorTreeFactory()
    for leaf_id in leaf_ids:
        if leaf_id in conditions:
            factory.register_simple_condition(leaf_id, leaves.answer)
        else:
            factory.register_simple_stateful_action(leaf_id, leaves.answer, leaves.answer, leaves.halted)
    tree = factory.create_tree_from_text(Path(args.tree).read_text())
    publisher = bt.Groot2Publisher(tree, args.port)
    logger = bt.StdCoutLogger(tree) if args.cout_log else None
    print("ready", file=sys.stderr, flush=True)
    closed = threading.Event()
    if args.wait:
        sys.stdin.readline()

    def watch_stdin() -> None:  # the caller closes stdin: linger no longer
        sys.stdin.read()
        closed.set()

    threading.Thread(target=watch_stdin, daemon=True).start()
    log = open(args.log, "w", encoding="utf-8") if args.log else None
    period_s = args.period_ms / 1000
    start = time.monotonic()
    for tick in range(1, args.ticks + 1):
        delay = start + (tick - 1) * period_s - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        leaves.events = []
        status = tree.tick_once()
        if log is not None:
            log.write(json.dumps({"tick": tick, "at_s": round(time.monotonic() - start, 6), "root": status.name,
                                  "leaves": leaves.events}) + "\n")
            log.flush()
        if status in (bt.NodeStatus.SUCCESS, bt.NodeStatus.FAILURE):
            break
    closed.wait(args.linger_s)
    if logger is not None:
        logger.flush()
        sys.stdout.flush()
    del publisher, logger
    if log is not None:
        log.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
