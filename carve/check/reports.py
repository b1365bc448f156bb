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

_SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"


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


def _artifact(location: SourceLocation) -> dict[str, Any]:
    region = {"startLine": max(location.line, 1)}
    return {"physicalLocation": {"artifactLocation": {"uri": location.file}, "region": region}}


def _parse_line(text: str | None) -> SourceLocation | None:
    if not text or ":" not in text:
        return None
    file, _, line = text.rpartition(":")
    return SourceLocation(file, int(line)) if line.isdigit() else None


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
            entry = _artifact(where)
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
        level, kind = {Verdict.VIOLATED: ("error", "fail"), Verdict.PROVED: ("none", "pass"),
                       Verdict.HOLDS_UP_TO: ("warning", "review"), Verdict.UNKNOWN: ("warning", "open")}[result.verdict]
        entry: dict[str, Any] = {
            "ruleId": result.property.name, "ruleIndex": index, "level": level, "kind": kind,
            "message": {"text": summary_line(result)},
            "properties": {"verdict": result.label},
            "locations": [_artifact(_violation_location(result) if result.verdict is Verdict.VIOLATED
                                    else result.property.location)],
        }
        if result.trace is not None and result.trace.steps:
            entry["codeFlows"] = [_code_flow(result.trace)]
        entries.append(entry)
    for item in lints:
        entries.append({"ruleId": f"lint/{item.rule}", "ruleIndex": len(results) + lint_rules.index(item.rule),
                        "level": "warning", "kind": "review", "message": {"text": item.message},
                        "locations": [_artifact(item.location)]})
    driver = {"name": "carve", "version": __version__, "informationUri": "https://github.com/carve-bt/carve",
              "rules": rules}
    return {"$schema": _SARIF_SCHEMA, "version": "2.1.0", "runs": [{"tool": {"driver": driver}, "results": entries}]}


def to_junit(results: Sequence[CheckResult], tree: Tree, suite: str) -> str:
    failures = sum(r.verdict is Verdict.VIOLATED for r in results)
    errors = sum(r.verdict is Verdict.UNKNOWN for r in results)
    skipped = sum(r.verdict is Verdict.HOLDS_UP_TO for r in results)
    total = sum(r.seconds for r in results)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<testsuites name="carve" tests="{len(results)}" failures="{failures}" errors="{errors}" '
           f'skipped="{skipped}" time="{total:.3f}">',
           f'  <testsuite name={quoteattr(suite)} tests="{len(results)}" failures="{failures}" errors="{errors}" '
           f'skipped="{skipped}" time="{total:.3f}">']
    for result in results:
        head = (f'    <testcase classname={quoteattr(suite)} name={quoteattr(result.property.name)} '
                f'time="{result.seconds:.3f}"')
        message = quoteattr(summary_line(result))
        if result.verdict is Verdict.PROVED:
            out.append(head + "/>")
            continue
        out.append(head + ">")
        body = escape(render_text(result.trace, tree)) if result.trace is not None else ""
        if result.verdict is Verdict.VIOLATED:
            out.append(f'      <failure type="{result.label}" message={message}>{body}</failure>')
        elif result.verdict is Verdict.UNKNOWN:
            out.append(f'      <error type="UNKNOWN" message={message}/>')
        else:
            out.append(f"      <skipped message={message}/>")
        out.append("    </testcase>")
    out += ["  </testsuite>", "</testsuites>"]
    return "\n".join(out) + "\n"


def to_sarif_text(results: Sequence[CheckResult], lints: Sequence[Lint] = ()) -> str:
    return json.dumps(to_sarif(results, lints), indent=2) + "\n"
