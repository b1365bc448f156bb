"""Verdict reports: the terminal, SARIF 2.1.0 (GitHub, GitLab code scanning), JUnit XML.

A report takes the :class:`~carve.check.verdict.CheckResult` of every property and the
tree they are about. SARIF has one rule per property, each result located at the XML
line of the node a violation concerns (else the property's YAML line), and the trace as
a code flow through the tree's lines; JUnit has one test case per property.

A ``reachable`` property's verdict is shown as REACHABLE (with its witness) or
UNREACHABLE, in every format (SARIF: the result's ``properties.verdict``); for the exit
code and the pass/fail of SARIF and JUnit they are a pass and a failure.
"""

from __future__ import annotations

import json
from dataclasses import replace
from typing import Any, Sequence
from xml.sax.saxutils import escape, quoteattr

from carve import __version__
from carve.check.lints import Lint
from carve.check.verdict import CheckResult, Verdict
from carve.errors import SourceLocation
from carve.model.ir import Tree
from carve.runtime.trace import Trace, render_text

#: The OASIS schema (errata 01) that tests/cli/sarif-schema-2.1.0.json vendors.
_SARIF_SCHEMA = "https://docs.oasis-open.org/sarif/sarif/v2.1.0/errata01/os/schemas/sarif-schema-2.1.0.json"


def passed(result: CheckResult, allow_bounded: bool = False) -> bool:
    """True when the verdict lets CI pass (a reachable property's witness is a pass)."""
    return result.verdict is Verdict.PROVED or (allow_bounded and result.verdict is Verdict.HOLDS_UP_TO)


def exit_code(results: Sequence[CheckResult], allow_bounded: bool = False) -> int:
    """0 all proved or reached (or bounded where allowed), 1 some property violated or
    unreachable, 3 unknown/unproved."""
    if any(r.verdict is Verdict.VIOLATED for r in results):
        return 1
    return 0 if all(passed(r, allow_bounded) for r in results) else 3


def summary_line(result: CheckResult) -> str:
    """One property's line: the verdict (REACHABLE/UNREACHABLE for a ``reachable``
    property), its name, the tick of the counterexample's violation or the witness's end."""
    verdict = result.label.replace("_", " ")
    if result.verdict is Verdict.HOLDS_UP_TO:
        verdict = f"HOLDS UP TO {result.bound} TICKS"
    shows_tick = result.verdict is Verdict.VIOLATED or result.label == "REACHABLE"
    where = f" at tick {result.trace.steps[-1].tick}" if shows_tick and result.trace and result.trace.steps else ""
    detail = f" ({result.reason})" if result.reason and result.verdict is not Verdict.PROVED else ""
    return f"{verdict:<10} {result.property.name}{where}  [{result.engine}, {result.seconds:.2f} s]{detail}"


def to_text(results: Sequence[CheckResult], tree: Tree) -> str:
    """What ``carve verify`` prints: one line per property, then each counterexample."""
    lines = [summary_line(r) for r in results]
    for result in results:
        if result.trace is None or not result.trace.steps:
            continue
        kind = "witness" if result.verdict is Verdict.PROVED else "counterexample"
        # a witness's file keeps the verdict 'proved' (carve replay reads it); shown, it is reached
        trace = replace(result.trace, verdict="reachable") if result.label == "REACHABLE" else result.trace
        lines += ["", f"{kind} for {result.property.name}: {result.property.description}".rstrip(": "),
                  render_text(trace, tree)]
    return "\n".join(lines)


def sarif_location(location: SourceLocation) -> dict[str, Any]:
    """A SARIF location: the file and the line (and column, when known)."""
    region = {"startLine": max(location.line, 1)}
    if location.column > 0:
        region["startColumn"] = location.column
    return {"physicalLocation": {"artifactLocation": {"uri": location.file}, "region": region}}


def _parse_line(text: str | None) -> SourceLocation | None:
    """The location a trace records as ``file:line`` or ``file:line:column`` (a
    :class:`SourceLocation` written out); None for text without a line."""
    head, _, last = (text or "").rpartition(":")
    if not head or not last.isdigit():
        return None
    file, _, line = head.rpartition(":")
    if file and line.isdigit():
        return SourceLocation(file, int(line), int(last))
    return SourceLocation(head, int(last))


def _violation_location(result: CheckResult) -> SourceLocation:
    trace = result.trace
    if trace is not None:
        for step in reversed(trace.steps):
            record = step.monitor(result.property.name)
            if record is not None and record.state == "violated":
                location = _parse_line(record.line)
                if location is not None:
                    return location
    return result.property.location


def _code_flow(trace: Trace) -> dict[str, Any]:
    locations = []
    for step in trace.steps:
        loop = " (loop starts here)" if trace.loop_start is not None and step.tick == trace.loop_start + 1 else ""
        for event in step.events:
            where = _parse_line(event.line)
            if where is None:
                continue
            entry = sarif_location(where)
            entry["message"] = {"text": f"tick {step.tick}: {event}{loop}"}
            locations.append({"location": entry})
            loop = ""
    return {"threadFlows": [{"locations": locations}]}


def to_sarif(results: Sequence[CheckResult], lints: Sequence[Lint] = ()) -> dict[str, Any]:
    rules = [{"id": r.property.name,
              "shortDescription": {"text": r.property.description or r.property.name},
              "properties": {"kind": r.property.kind.value}} for r in results]
    lint_rules = sorted({item.rule for item in lints})
    rules += [{"id": f"lint/{rule}", "shortDescription": {"text": f"carve lint: {rule}"}} for rule in lint_rules]
    entries = []
    for index, result in enumerate(results):
        # SARIF 2.1.0 3.27.10: a result whose kind is not "fail" has the level "none"
        level, kind = {Verdict.VIOLATED: ("error", "fail"), Verdict.PROVED: ("none", "pass"),
                       Verdict.HOLDS_UP_TO: ("none", "review"), Verdict.UNKNOWN: ("none", "open")}[result.verdict]
        entry: dict[str, Any] = {
            "ruleId": result.property.name, "ruleIndex": index, "level": level, "kind": kind,
            "message": {"text": summary_line(result)},
            "properties": {"verdict": result.label},
            "locations": [sarif_location(_violation_location(result) if result.verdict is Verdict.VIOLATED
                                    else result.property.location)],
        }
        if result.trace is not None and result.trace.steps:
            entry["codeFlows"] = [_code_flow(result.trace)]
        entries.append(entry)
    for item in lints:
        entries.append({"ruleId": f"lint/{item.rule}", "ruleIndex": len(results) + lint_rules.index(item.rule),
                        "level": "warning", "kind": "fail", "message": {"text": item.message},
                        "locations": [sarif_location(item.location)]})
    driver = {"name": "carve", "version": __version__, "rules": rules}
    return {"$schema": _SARIF_SCHEMA, "version": "2.1.0", "runs": [{"tool": {"driver": driver}, "results": entries}]}


def to_junit(results: Sequence[CheckResult], tree: Tree, suite: str) -> str:
    return to_junit_suites([(results, tree, suite, None)])


def to_junit_suites(suites: Sequence[tuple[Sequence[CheckResult], Tree | None, str, str | None]]) -> str:
    """One test suite per (results, tree, suite name, error); a suite with an error (a
    tree that could not be loaded) has one test case that reports it."""
    totals = [0, 0, 0, 0, 0.0]
    body: list[str] = []
    for results, tree, suite, error in suites:
        counts = _junit_counts(results, error)
        totals = [a + b for a, b in zip(totals, counts)]
        body += _junit_suite(results, tree, suite, error, counts)
    tests, failures, errors, skipped, total = totals
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<testsuites name="carve" tests="{tests}" failures="{failures}" errors="{errors}" '
           f'skipped="{skipped}" time="{total:.3f}">', *body, "</testsuites>"]
    return "\n".join(out) + "\n"


def _junit_counts(results: Sequence[CheckResult], error: str | None) -> list[float]:
    if error is not None:
        return [1, 0, 1, 0, 0.0]
    return [len(results), sum(r.verdict is Verdict.VIOLATED for r in results),
            sum(r.verdict is Verdict.UNKNOWN for r in results), sum(r.verdict is Verdict.HOLDS_UP_TO for r in results),
            sum(r.seconds for r in results)]


def _junit_suite(results: Sequence[CheckResult], tree: Tree | None, suite: str, error: str | None,
                 counts: list[float]) -> list[str]:
    tests, failures, errors, skipped, total = counts
    out = [f'  <testsuite name={quoteattr(suite)} tests="{tests}" failures="{failures}" errors="{errors}" '
           f'skipped="{skipped}" time="{total:.3f}">']
    if error is not None:
        out += [f'    <testcase classname={quoteattr(suite)} name="load">',
                f'      <error type="BAD_INPUT" message={quoteattr(error.splitlines()[0])}>{escape(error)}</error>',
                "    </testcase>"]
    for result in results:
        head = (f'    <testcase classname={quoteattr(suite)} name={quoteattr(result.property.name)} '
                f'time="{result.seconds:.3f}"')
        message = quoteattr(summary_line(result))
        if result.verdict is Verdict.PROVED:
            out.append(head + "/>")
            continue
        out.append(head + ">")
        text = escape(render_text(result.trace, tree)) if result.trace is not None else ""
        if result.verdict is Verdict.VIOLATED:
            out.append(f'      <failure type="{result.label}" message={message}>{text}</failure>')
        elif result.verdict is Verdict.UNKNOWN:
            out.append(f'      <error type="UNKNOWN" message={message}/>')
        else:
            out.append(f"      <skipped message={message}/>")
        out.append("    </testcase>")
    out.append("  </testsuite>")
    return out


def to_sarif_text(results: Sequence[CheckResult], lints: Sequence[Lint] = ()) -> str:
    return json.dumps(to_sarif(results, lints), indent=2) + "\n"
