"""``carve verify --jobs N``: properties decided on N processes give the verdicts, in the
order, that one process gives."""

from __future__ import annotations

from pathlib import Path

import pytest

from carve.check.verdict import Verdict
from carve.check.verify import verify
from carve.cli import main
from carve.model.properties import PropertyKind
from tests.check import bind, contract, prop
from tests.check.test_tick_width import CHECK, _checklist
from tests.runtime.trees import tree

ROOT = Path(__file__).resolve().parents[2]


def test_properties_decided_on_two_processes_get_the_verdicts_one_process_gives_in_order() -> None:
    checklist = tree(_checklist(24))  # too wide for the explicit engine: every property goes to the pool
    bound = bind(checklist, {"Check": CHECK})
    props = [prop(PropertyKind.INVARIANT, f"p{i}", formula_text=text) for i, text in enumerate([
        "status(check1) != FAILURE || ticked(backup1)", "status(check2) != FAILURE || !ticked(backup2)",
        "root == SUCCESS || root == IDLE", "!ticked(backup5) || status(check5) == FAILURE"])]
    alone = verify(checklist, bound, props, timeout_s=60)
    pooled = verify(checklist, bound, props, timeout_s=60, jobs=2)
    assert [(r.property.name, r.verdict) for r in pooled] == [(r.property.name, r.verdict) for r in alone] == [
        ("p0", Verdict.PROVED), ("p1", Verdict.VIOLATED), ("p2", Verdict.PROVED), ("p3", Verdict.PROVED)]
    assert pooled[1].trace is not None and alone[1].trace is not None
    assert len(pooled[1].trace.steps) == len(alone[1].trace.steps)


def test_a_number_of_jobs_below_one_is_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exited:
        main(["verify", str(ROOT / "trees/fetch_bottle.xml"), str(ROOT / "properties/fetch_bottle.yaml"), "--jobs", "0"])
    assert exited.value.code == 2
    assert "--jobs: expected a whole number of at least 1, found '0'" in capsys.readouterr().err
