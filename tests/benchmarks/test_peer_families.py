"""The peer benchmark's families are one problem for both tools: carve's files give the
expected verdicts, and NuSMV, on the SMV models, gives the same verdicts and the same
counterexample lengths (skipped without the NuSMV 2.5.4 binary)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

BENCHMARKS = str(Path(__file__).resolve().parents[2] / "benchmarks")
if BENCHMARKS not in sys.path:  # benchmarks/ is no package
    sys.path.insert(0, BENCHMARKS)

import families  # noqa: E402
import peer_families as pf  # noqa: E402
import peers  # noqa: E402

NUSMV = peers.DEFAULT_NUSMV
SMALL = [("checklist", which, n) for n in (2, 3) for which in ("hold0", "viol0", "all")] + \
        [("binary", which, levels) for levels in (2, 3) for which in ("below_top", "at_most_top", "both")]


def expected(p: pf.Problem) -> peers.Verdicts:
    return {name: "holds" if tick is None else f"viol@{tick}" for name, tick in p.expected.items()}


def names(p: pf.Problem) -> list[str]:
    return [name for name, _ in p.specs]


def needs_nusmv() -> None:
    if NUSMV is None or not (Path(NUSMV).is_file() and os.access(NUSMV, os.X_OK)):
        pytest.skip(f"no NuSMV 2.5.4 binary ({NUSMV or 'none on the PATH'}; set NUSMV=PATH; build it with "
                    "bash benchmarks/build_nusmv.sh DIR)")


@pytest.mark.parametrize(("family", "which", "size"), [("checklist", "all", 3), ("binary", "both", 3)])
def test_carve_loads_the_generated_files_and_gives_the_expected_verdicts(
        family: str, which: str, size: int, tmp_path: Path) -> None:
    p = pf.problem(family, which, size)
    tree, properties, _ = p.write(tmp_path)
    run = peers.run_carve(tree, properties, names(p), timeout_s=60)
    assert not run.error and not run.timed_out
    assert {n: run.verdicts[n] for n in names(p)} == expected(p)
    assert all(run.verdicts[b] == "holds" for b in peers.BUILTINS)  # carve's built-in properties


def test_the_checklist_has_the_fifo_pairing_and_2n_properties() -> None:
    p = pf.problem("checklist", "all", 3)
    assert '<Sequence name="linkSeq1"><Fallback name="sel2">' in p.tree  # sel0+sel1, then sel2+linkSeq0
    assert names(p) == ["hold0", "viol0", "hold1", "viol1", "hold2", "viol2"]


@pytest.mark.parametrize("levels", [2, 3, 6])
def test_the_counter_description_renders_exactly_the_tree_of_families_binary_tree(levels: int) -> None:
    root = pf.binary_counter_tree(levels)
    assert pf._document(pf.xml_body(root)) == families.binary_tree(levels).tree


@pytest.mark.parametrize(("family", "which", "size"), SMALL)
def test_nusmv_gives_the_same_verdicts_and_counterexample_lengths_as_carve(
        family: str, which: str, size: int, tmp_path: Path) -> None:
    needs_nusmv()
    p = pf.problem(family, which, size)
    tree, properties, model = p.write(tmp_path)
    nusmv = peers.run_nusmv(NUSMV, [], model, names(p), timeout_s=60)
    carve = peers.run_carve(tree, properties, names(p), timeout_s=60)
    assert not nusmv.error and not carve.error
    assert nusmv.verdicts == expected(p)
    assert {n: carve.verdicts[n] for n in names(p)} == nusmv.verdicts
    assert peers.agree(nusmv.verdicts, carve.verdicts, names(p)) == "yes"


@pytest.mark.parametrize(("family", "which", "size"), [("checklist", "all", 3), ("binary", "both", 3)])
def test_the_ltl_form_of_the_models_gives_nusmv_the_same_verdicts(
        family: str, which: str, size: int, tmp_path: Path) -> None:
    needs_nusmv()
    p = pf.problem(family, which, size)
    _, _, model = p.write(tmp_path, ltl=True)
    verdicts = peers.run_nusmv(NUSMV, [], model, names(p), timeout_s=60).verdicts
    assert {n: v.split("@")[0] for n, v in verdicts.items()} == {n: v.split("@")[0] for n, v in expected(p).items()}


def test_a_timeout_or_unknown_is_no_agreement_and_a_different_verdict_is_a_disagreement() -> None:
    assert peers.agree({"a": "holds"}, {"a": "unknown"}, ["a"]) == "n/a"
    assert peers.agree({"a": "viol@8"}, {"a": "timeout"}, ["a"]) == "n/a"
    assert peers.agree({"a": "viol@8"}, {"a": "holds<=100"}, ["a"]) == "n/a"
    assert peers.agree({"a": "viol@8"}, {"a": "viol@7"}, ["a"]) == "NO"
    assert peers.agree({"a": "viol"}, {"a": "viol@7"}, ["a"]) == "yes"


def test_carve_summary_lines_are_read_with_their_ticks_and_bounds() -> None:
    text = ("VIOLATED   below_top at tick 8  [auto:explicit, 0.01 s] (violated at tick 8)\n"
            "HOLDS UP TO 12 TICKS b  [bmc, 1.50 s]\nUNKNOWN    c  [auto:pdr, 2.00 s] (timeout)\n"
            "   8 RUNNING is0:F inc:S\n")
    verdicts, seconds = peers.parse_carve(text)
    assert verdicts == {"below_top": "viol@8", "b": "holds<=12", "c": "unknown"}
    assert seconds == pytest.approx(3.51)


def test_without_the_nusmv_binary_the_benchmark_says_how_to_build_it(capsys: pytest.CaptureFixture[str]) -> None:
    assert peers.main(["--nusmv", "/nonexistent/NuSMV"]) == 2
    assert "build_nusmv.sh" in capsys.readouterr().err
