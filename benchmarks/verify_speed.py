"""How fast carve verify decides the published benchmark families (see families.py).

    python benchmarks/verify_speed.py [--engine auto] [--timeout 30] [--levels 10] [--sizes 100 300 1000]

Figures to compare with (BehaVerify's papers and this kind of machine):
- Checklist n = 50 (199 nodes), 100 properties: BehaVerify + nuXmv 5.7 s, the earlier
  CARVE-style encoding 498 s; goal for carve: all 100 in under 2 s.
- Binary tree L = 10 (2,055 nodes): NuSMV's BDD engine about 6 s on the invariant;
  goal: the 1,025-tick counterexample and the proof of the safe variant in under 10 s each.
- Random trees of 100, 300, 1000 nodes: prove an invariant, find a planted violation.
- fetch_bottle: every property in under 1 s in total.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import families  # noqa: E402

from carve.check.verdict import CheckResult  # noqa: E402
from carve.check.verify import verify  # noqa: E402
from carve.model.properties_yaml import load_for_tree  # noqa: E402
from carve.model.xml_loader import load_tree  # noqa: E402

ROOT = Path(__file__).parent.parent


def run(tree_path: Path, props_path: Path, engine: str, timeout_s: float) -> tuple[int, list[CheckResult], float]:
    tree = load_tree(tree_path)
    bound, props = load_for_tree(props_path, tree)
    start = time.perf_counter()
    results = verify(tree, bound, props.properties, engine=engine, timeout_s=timeout_s)
    return len(tree.nodes), results, time.perf_counter() - start


def report(name: str, nodes: int, results: list[CheckResult], seconds: float, peer: str,
           peer_s: float | None = None) -> None:
    """One line per family: size, time, verdicts, and the ratio to the peer's published time."""
    verdicts: dict[str, int] = {}
    for result in results:
        key = result.label + (f"@{result.trace.steps[-1].tick}" if result.trace and result.verdict.name == "VIOLATED" else "")
        verdicts[key] = verdicts.get(key, 0) + 1
    shown = ", ".join(f"{count} {verdict}" for verdict, count in sorted(verdicts.items()))
    ratio = f"  carve/peer = {seconds / peer_s:.2f}" if peer_s else ""
    print(f"{name:<16} {nodes:>5} nodes {len(results):>4} properties {seconds:8.2f} s  [{shown}]  {peer}{ratio}",
          flush=True)
    for result in results:
        if result.seconds > 0.5 or name.startswith(("binary", "random")):
            print(f"    {result.property.name:<28} {result.label:<12} {result.seconds:7.2f} s  {result.engine}",
                  flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description="carve verify on the benchmark families")
    parser.add_argument("--engine", default="auto")
    parser.add_argument("--timeout", type=float, default=30.0, help="per property, in [s]")
    parser.add_argument("--levels", type=int, default=10, help="binary tree depth L")
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 300, 1000], help="random tree sizes")
    args = parser.parse_args()
    nodes, results, seconds = run(ROOT / "trees/fetch_bottle.xml", ROOT / "properties/fetch_bottle.yaml",
                                  args.engine, args.timeout)
    report("fetch_bottle", nodes, results, seconds, "goal: < 1 s in total")
    # published times of the peers (BehaVerify's papers), in [s]; nuXmv/NuSMV do not install here
    with tempfile.TemporaryDirectory() as tmp:
        cases = [(families.checklist(50), "BehaVerify+nuXmv 5.7 s, CARVE-style 498 s; goal < 2 s", 5.7),
                 (families.binary_tree(args.levels), "NuSMV BDD ~6 s (L=10); goal < 10 s each", 6.0)]
        cases += [(families.random_tree(size), "prove 'safe', find 'planted'", None) for size in args.sizes]
        for family, peer, peer_s in cases:
            tree_path = families.write(family, Path(tmp) / family.name)
            nodes, results, seconds = run(tree_path, tree_path.parent / "properties.yaml", args.engine, args.timeout)
            report(family.name, nodes, results, seconds, peer, peer_s)


if __name__ == "__main__":
    main()
