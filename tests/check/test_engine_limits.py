"""What the symbolic engines cannot encode, or run out of memory on, is UNKNOWN with the
reason: never a crash (whose exit code 1 would read as VIOLATED), never a translation
that eats the machine's memory past the time limit."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import z3  # type: ignore[import-untyped]

from carve.check import portfolio
from carve.check.verdict import Verdict
from carve.translate.semantics import MAX_COUNTER_VALUES
from tests.cli import run_carve

PROPERTIES = "contracts: []\nproperties:\n  - name: quiet\n    never: running(long)\n"


def _files(tmp_path: Path, body: str) -> tuple[str, str]:
    tree = tmp_path / "tree.xml"
    tree.write_text(f'<root BTCPP_format="4" main_tree_to_execute="T">\n  <BehaviorTree ID="T">\n    {body}\n'
                    "  </BehaviorTree>\n</root>\n")
    props = tmp_path / "props.yaml"
    props.write_text(PROPERTIES)
    return str(tree), str(props)


@pytest.mark.parametrize("engine", ["bmc", "kind", "pdr"])
@pytest.mark.parametrize("body", [
    # a day's Timeout at 100 ms per tick: 864,000 values of its countdown
    '<Timeout msec="86400000"><Sleep name="long" msec="1000"/></Timeout>',
    # a Repeat of ten million cycles: its cycle counter
    '<Repeat num_cycles="10000000"><Sleep name="long" msec="100"/></Repeat>',
    # a Sleep of an hour
    '<Sleep name="long" msec="3600000"/>',
])
def test_a_counter_beyond_the_symbolic_limit_is_unknown_at_once_with_the_node_and_the_way_out(
        tmp_path: Path, engine: str, body: str) -> None:
    tree, props = _files(tmp_path, body)
    started = time.monotonic()
    code, out, _ = run_carve("verify", tree, props, "--engine", engine, "--property", "quiet", "--timeout", "20")
    assert time.monotonic() - started < 10
    assert code == 3
    assert f"more than the {MAX_COUNTER_VALUES} the symbolic engines encode" in out
    assert f"{tree}:3" in out and "--period-ms" in out


def test_a_counter_within_the_limit_is_translated_and_decided(tmp_path: Path) -> None:
    # 60 s at 100 ms: 600 values; `long` does run, so the property is violated at tick 1
    tree, props = _files(tmp_path, '<Timeout msec="60000"><Sleep name="long" msec="1000"/></Timeout>')
    code, out, _ = run_carve("verify", tree, props, "--engine", "bmc", "--property", "quiet")
    assert code == 1 and "VIOLATED   quiet at tick 1" in out


def test_a_solver_that_runs_out_of_memory_gives_unknown_and_exit_3(tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    tree, props = _files(tmp_path, '<Sleep name="long" msec="1000"/>')

    def exhausted(*_: object, **__: object) -> None:
        raise z3.Z3Exception(b"out of memory")

    monkeypatch.setattr(portfolio._Check, "ts", exhausted)
    code, out, _ = run_carve("verify", tree, props, "--engine", "kind", "--property", "quiet")
    assert code == 3
    assert "UNKNOWN    quiet  [kind" in out and "the engines failed: out of memory" in out


def test_memory_errors_of_one_property_leave_the_others_decided(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    tree, props = _files(tmp_path, '<Sleep name="long" msec="1000"/>')
    from carve.batch.jobs import Job
    from carve.batch.session import VerifySettings, verify_all

    real = portfolio._decide

    def fails_for_quiet(tree_: object, bound: object, prop: object, *rest: object) -> object:
        if getattr(prop, "name") == "quiet":
            raise MemoryError()
        return real(tree_, bound, prop, *rest)  # type: ignore[arg-type]

    monkeypatch.setattr(portfolio, "_decide", fails_for_quiet)
    (report,) = verify_all([Job(tree, props)], VerifySettings(engine="bmc"))
    verdicts = {r.property.name: r.verdict for r in report.results}
    assert verdicts["quiet"] is Verdict.UNKNOWN
    assert verdicts["resource_exclusion"] is Verdict.HOLDS_UP_TO  # bmc bounds what holds: decided as far as it goes
