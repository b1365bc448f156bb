"""What ``carve verify`` writes for one tree or many: the report, the traces, the exit code.

One tree reads as it always did. Many trees give one report: in text a section per tree
and a closing summary; in SARIF one run per tree (a tree that could not be loaded is a
run whose invocation failed, with the error); in JUnit one test suite per tree.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, Sequence

from carve.batch.cache import CACHED
from carve.batch.session import TreeReport
from carve.check import reports
from carve.check.verdict import CheckResult, Verdict
from carve.runtime.trace import write_jsonl

#: Exit code of bad input (as for every command).
BAD_INPUT = 2


def exit_code(outcome: Sequence[TreeReport], allow_bounded: bool) -> int:
    """2 when a tree could not be loaded, else what the results give together."""
    if any(report.error is not None for report in outcome):
        return BAD_INPUT
    return reports.exit_code([r for report in outcome for r in report.results], allow_bounded)


def render(outcome: Sequence[TreeReport], form: str) -> str:
    """The report in ``form``: text, sarif or junit."""
    if form == "sarif":
        return json.dumps(_sarif(outcome), indent=2) + "\n"
    if form == "junit":
        return reports.to_junit_suites([(r.results, r.loaded.tree if r.loaded else None, r.job.tree,
                                         str(r.error) if r.error else None) for r in outcome])
    if len(outcome) == 1 and outcome[0].loaded is not None:
        return reports.to_text(outcome[0].results, outcome[0].loaded.tree)
    sections = []
    for report in outcome:
        head = f"== {report.job.label}"
        if report.error is not None:
            sections.append(f"{head}\n{report.error}")
        elif report.loaded is not None and report.results:
            sections.append(f"{head}\n{reports.to_text(report.results, report.loaded.tree)}")
    return "\n\n".join(sections + [summary(outcome)])


def summary(outcome: Sequence[TreeReport]) -> str:
    """One line: trees, properties, verdicts, and what came from the cache."""
    results = [r for report in outcome for r in report.results]
    counts = {verdict: sum(r.verdict is verdict for r in results) for verdict in Verdict}
    undecided = counts[Verdict.HOLDS_UP_TO] + counts[Verdict.UNKNOWN]
    bad = sum(report.error is not None for report in outcome)
    trees = f"{len(outcome)} tree{'s' if len(outcome) != 1 else ''}"
    parts = [f"{trees}, {len(results)} properties: {counts[Verdict.PROVED]} proved or reached, "
             f"{counts[Verdict.VIOLATED]} violated or unreachable, {undecided} undecided"]
    if bad:
        parts.append(f"{bad} not loaded")
    cached = sum(r.engine.startswith(CACHED) for r in results)
    if cached:
        parts.append(f"{cached} from the cache")
    return "; ".join(parts)


def _sarif(outcome: Sequence[TreeReport]) -> dict[str, Any]:
    runs: list[dict[str, Any]] = []
    document: dict[str, Any] = {}
    for report in outcome:
        if report.error is None:
            document = reports.to_sarif(report.results, report.lints)
            runs.extend(document["runs"])
            continue
        failed = reports.to_sarif([], [])
        run = failed["runs"][0]
        notice: dict[str, Any] = {"level": "error", "message": {"text": str(report.error)}}
        if report.error.location is not None:
            notice["locations"] = [reports.sarif_location(report.error.location)]
        run["invocations"] = [{"executionSuccessful": False, "toolExecutionNotifications": [notice]}]
        document = failed
        runs.append(run)
    return {**document, "runs": runs}


def write_traces(outcome: Sequence[TreeReport], target: str) -> list[str]:
    """Each tree's first counterexample or witness: at ``target`` for one tree, else in
    the directory ``target`` as ``<tree path>.jsonl``. The files written, in order."""
    written = []
    for report, first in _first_traced(outcome):
        path = _per_tree(report, target, len(outcome) == 1, ".jsonl")
        write_jsonl(first.trace, path)  # type: ignore[arg-type]
        written.append(str(path))
    return written


def write_html(outcome: Sequence[TreeReport], target: str) -> list[str]:
    """Each tree's first counterexample or witness as a self-contained HTML page
    (:mod:`carve.report.html_view`): at ``target`` for one tree, else in the directory
    ``target`` as ``<tree path>.html``. The files written, in order."""
    from carve.report.html_view import render_html  # only this option needs the page's template

    written = []
    for report, first in _first_traced(outcome):
        if report.loaded is None:
            continue
        path = _per_tree(report, target, len(outcome) == 1, ".html")
        page = render_html(first.trace, report.loaded.tree,  # type: ignore[arg-type]
                           description=first.property.description, summary=reports.summary_line(first))
        path.write_text(page, encoding="utf-8")
        written.append(str(path))
    return written


def _first_traced(outcome: Sequence[TreeReport]) -> list[tuple[TreeReport, CheckResult]]:
    """Each tree with the first of its results that has a counterexample or a witness."""
    found = []
    for report in outcome:
        traced = [r for r in report.results if r.trace is not None and r.trace.steps]
        if traced:
            found.append((report, traced[0]))
    return found


def _per_tree(report: TreeReport, target: str, alone: bool, suffix: str) -> Path:
    """``target`` itself for one tree; else a file in the directory ``target`` named by the tree's path."""
    if alone:
        return Path(target)
    Path(target).mkdir(parents=True, exist_ok=True)
    return Path(target) / (re.sub(r"[^A-Za-z0-9_.-]+", "_", report.job.tree.strip("./")) + suffix)
