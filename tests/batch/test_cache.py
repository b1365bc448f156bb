"""The result cache: an unchanged tree is not verified again; any change to what a verdict
depends on is verified again; only definite verdicts are kept."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import pytest

from carve.batch import cache as cache_module
from carve.batch.cache import ResultCache, key
from carve.batch.jobs import Job
from carve.batch.output import render
from carve.batch.session import VerifySettings, verify_all
from carve.check.verdict import Verdict
from carve.errors import CarveError

ROOT = Path(__file__).parent.parent.parent


@pytest.fixture
def mission(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Job:
    """The unsafe retry mission, copied so that a test may edit it, named by relative paths."""
    shutil.copytree(ROOT / "trees/unsafe", tmp_path / "unsafe")
    monkeypatch.chdir(tmp_path)
    return Job("unsafe/unbounded_retry.xml", "unsafe/unbounded_retry.yaml")


def _engines(settings: VerifySettings, job: Job) -> dict[str, str]:
    (report,) = verify_all([job], settings)
    return {r.property.name: r.engine for r in report.results}


def test_a_second_run_takes_every_verdict_from_the_cache_and_reports_the_same(mission: Job, tmp_path: Path) -> None:
    settings = VerifySettings(cache=str(tmp_path / "cache"))
    first = verify_all([mission], settings)
    again = verify_all([mission], settings)
    assert again[0].cached == len(again[0].results) == len(first[0].results) > 0
    assert all(r.engine.startswith("cached: ") for r in again[0].results)
    # the report, counterexamples included, is the same but for the engines and times in brackets
    same = [line.split("  [")[0] for line in render(first, "text").splitlines()]
    assert same == [line.split("  [")[0] for line in render(again, "text").splitlines()]
    assert {r.property.name: (r.verdict, r.bound, r.trace) for r in first[0].results} == \
        {r.property.name: (r.verdict, r.bound, r.trace) for r in again[0].results}


def test_a_changed_contracts_file_is_verified_again(mission: Job, tmp_path: Path) -> None:
    settings = VerifySettings(cache=str(tmp_path / "cache"))
    verify_all([mission], settings)
    contracts = Path("unsafe/unbounded_retry.contracts.yaml")
    contracts.write_text(contracts.read_text() + "\n# reviewed\n")
    assert not any(engine.startswith("cached") for engine in _engines(settings, mission).values())


def test_a_changed_tree_or_setting_is_verified_again(mission: Job, tmp_path: Path) -> None:
    settings = VerifySettings(cache=str(tmp_path / "cache"))
    verify_all([mission], settings)
    assert not any(e.startswith("cached") for e in _engines(replace(settings, period_ms=50), mission).values())
    tree = Path(mission.tree)
    tree.write_text(tree.read_text().replace("<root", "<!-- edited -->\n<root", 1))
    assert not any(e.startswith("cached") for e in _engines(settings, mission).values())


def test_a_changed_carve_is_verified_again(mission: Job, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    settings = VerifySettings(cache=str(tmp_path / "cache"))
    verify_all([mission], settings)
    monkeypatch.setattr(cache_module, "carve_digest", lambda: "another carve")
    assert not any(e.startswith("cached") for e in _engines(settings, mission).values())


def test_undecided_verdicts_are_not_kept(mission: Job, tmp_path: Path) -> None:
    settings = VerifySettings(cache=str(tmp_path / "cache"), engine="bmc", timeout_s=0.3)
    (report,) = verify_all([mission], settings)
    undecided = {r.property.name for r in report.results if r.verdict in (Verdict.HOLDS_UP_TO, Verdict.UNKNOWN)}
    assert undecided, "bmc bounds a liveness or an invariant of this mission"
    again = _engines(settings, mission)
    assert not any(again[name].startswith("cached") for name in undecided)


def test_a_torn_cache_file_counts_as_a_miss(mission: Job, tmp_path: Path) -> None:
    settings = VerifySettings(cache=str(tmp_path / "cache"))
    verify_all([mission], settings)
    for path in (tmp_path / "cache").rglob("*.json*"):
        path.write_text(path.read_text()[:7])
    assert not any(e.startswith("cached") for e in _engines(settings, mission).values())


def test_the_key_depends_on_the_paths_named_and_on_every_setting(mission: Job) -> None:
    files = [mission.tree, mission.properties]
    base = key(files, {"engine": "auto", "period_ms": 100})
    assert key(list(reversed(files)), {"period_ms": 100, "engine": "auto"}) == base
    assert key(files, {"engine": "pdr", "period_ms": 100}) != base
    assert key([str(Path(mission.tree).resolve()), mission.properties], {"engine": "auto", "period_ms": 100}) != base


def test_a_cache_path_that_is_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    with pytest.raises(CarveError, match="is a file, not a directory"):
        ResultCache(tmp_path / "file")
