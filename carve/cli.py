"""The ``carve`` command line. Every input problem exits with code 2 and a located message."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from carve.errors import CarveError


def _tick(args: argparse.Namespace) -> int:
    from carve.model.xml_loader import load_tree
    from carve.runtime.machine import TickMode
    from carve.runtime.scripted import load_script
    from carve.runtime.tick_trace import scripted_trace

    tree = load_tree(args.tree)
    script = load_script(args.script)
    mode = TickMode.EXACTLY if args.exactly else TickMode.ONCE
    for line in scripted_trace(tree, script, args.ticks, mode, args.period_ms):
        print(line, flush=True)
    return 0


def _lint(args: argparse.Namespace) -> int:
    from carve.model.xml_loader import load_tree
    from carve.runtime.engine import Engine

    status = 0
    for path in args.trees:
        try:
            tree = load_tree(path)
            Engine(tree)
        except CarveError as exc:
            print(exc, file=sys.stderr)
            status = 2
            continue
        external = sorted({n.id for n in tree.nodes if n.external and tree.model(n.id) is None})
        print(f"{path}: ok: {len(tree.nodes)} nodes, main tree '{tree.main_tree_id}'")
        if external:
            print(f"{path}: note: leaves without a model, behaviour from contracts or skills: {', '.join(external)}")
    return status


def _show(args: argparse.Namespace) -> int:
    from carve.model.outline import outline
    from carve.model.xml_loader import load_tree

    print(outline(load_tree(args.tree)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="carve", description="Verify and run BehaviorTree.CPP trees.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    tick = commands.add_parser("tick", help="tick a tree with scripted leaves and print the trace")
    tick.add_argument("tree", help="BehaviorTree.CPP XML file")
    tick.add_argument("--script", required=True, help="leaf script (see carve/runtime/scripted.py)")
    tick.add_argument("--ticks", type=int, required=True, help="number of root ticks")
    tick.add_argument("--exactly", action="store_true", help="tickExactlyOnce instead of tickOnce")
    tick.add_argument("--period-ms", type=int, default=100, help="simulated time per tick in [ms] (default 100)")
    tick.set_defaults(run=_tick)

    lint = commands.add_parser("lint", help="load trees and report problems without running anything")
    lint.add_argument("trees", nargs="+", help="BehaviorTree.CPP XML files")
    lint.set_defaults(run=_lint)

    show = commands.add_parser("show", help="print a tree as an outline with uids and lines")
    show.add_argument("tree")
    show.set_defaults(run=_show)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except CarveError as exc:
        print(exc, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
