"""Scripted leaves: the leaf-script format of carve's (and BT.CPP's) conformance corpus.

::

    L1: R, R, S           successive results of L1's ticks; then the last repeats
    L2: S, F *            a trailing '*' cycles the whole list
    L3: R*3, S            R*3 = R, R, R
    default: S            any leaf not listed
    @set 3 b1 = bool:true before root tick 3, set the root-blackboard entry b1
    @halt 4               after root tick 4, halt the whole tree

A leaf's position advances every time it is ticked and is never reset by halts.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from carve.errors import CarveError, SourceLocation
from carve.runtime.machine import LeafContext
from carve.runtime.state import Value
from carve.runtime.status import Status

_TOKENS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}
_TYPES = ("bool", "int", "double", "str")


@dataclass(frozen=True, slots=True)
class LeafPlan:
    """The results one leaf returns, in order; ``cycle`` repeats the whole list."""

    results: tuple[Status, ...]
    cycle: bool = False

    def result(self, index: int) -> Status:
        if index < len(self.results):
            return self.results[index]
        if self.cycle:
            return self.results[index % len(self.results)]
        return self.results[-1]


@dataclass(frozen=True, slots=True)
class LeafScript:
    plans: tuple[tuple[str, LeafPlan], ...]
    default: LeafPlan = LeafPlan((Status.SUCCESS,))
    sets: tuple[tuple[int, str, Value], ...] = ()  # (before tick, root key, value)
    halts: tuple[int, ...] = ()  # halt the tree after these ticks

    def plan(self, name: str) -> LeafPlan:
        for leaf, plan in self.plans:
            if leaf == name:
                return plan
        return self.default


def load_script(path: str | Path) -> LeafScript:
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise CarveError(f"cannot read the leaf script: {exc.strerror or exc}", SourceLocation(str(path))) from None
    return parse_script_text(text, str(path))


def parse_script_text(text: str, filename: str = "<script>") -> LeafScript:
    plans: dict[str, LeafPlan] = {}
    default = LeafPlan((Status.SUCCESS,))
    sets: list[tuple[int, str, Value]] = []
    halts: list[int] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = re.sub(r"(^|\s)#.*$", "", raw).strip()
        if not line:
            continue
        where = SourceLocation(filename, number, 1)
        if line.startswith("@"):
            _directive(line, raw, where, sets, halts)
            continue
        name, sep, rest = line.partition(":")
        if not sep or not name.strip():
            raise CarveError("expected 'leaf: results'", where, found=line, source_line=raw,
                             expected="e.g. 'L1: R, S' or 'default: S' or '@set 2 key = int:1' or '@halt 3'")
        plan = _plan(rest, raw, where)
        if name.strip() == "default":
            default = plan
        else:
            plans[name.strip()] = plan
    return LeafScript(tuple(plans.items()), default, tuple(sets), tuple(halts))


def _plan(text: str, raw: str, where: SourceLocation) -> LeafPlan:
    body = text.strip()
    cycle = body.endswith("*")  # "R*3" ends with its count, so a final '*' always means cycle
    if cycle:
        body = body[:-1]
    results: list[Status] = []
    for token in re.split(r"[,\s]+", body.strip()):
        if not token:
            continue
        letter, star, count = token.partition("*")
        if letter not in _TOKENS or (star and not count.isdigit()):
            raise CarveError("unknown leaf result", where, found=token, choices=("S", "F", "R", "S*3"),
                             source_line=raw, expected="S, F or R, optionally repeated as R*3")
        results.extend([_TOKENS[letter]] * (int(count) if star else 1))
    if not results:
        raise CarveError("a leaf needs at least one result", where, source_line=raw, expected="S, F or R")
    return LeafPlan(tuple(results), cycle)


def _directive(line: str, raw: str, where: SourceLocation, sets: list[tuple[int, str, Value]],
               halts: list[int]) -> None:
    halt = re.fullmatch(r"@halt\s+(\d+)", line)
    if halt:
        halts.append(int(halt.group(1)))
        return
    assign = re.fullmatch(r"@set\s+(\d+)\s+(@?[A-Za-z_][\w.]*)\s*=\s*(\w+):(.*)", line)
    if not assign:
        raise CarveError("unknown directive", where, found=line, source_line=raw, choices=("@set", "@halt"),
                         expected="'@set TICK key = type:value' or '@halt TICK'")
    tick, key, kind, text = assign.groups()
    sets.append((int(tick), key.removeprefix("@"), _typed(kind, text.strip(), raw, where)))


def _typed(kind: str, text: str, raw: str, where: SourceLocation) -> Value:
    try:
        if kind == "bool":
            if text not in ("true", "false"):
                raise ValueError(text)
            return text == "true"
        if kind == "int":
            return int(text)
        if kind == "double":
            return float(text)
        if kind == "str":
            return text
    except ValueError:
        raise CarveError(f"'{text}' is not a {kind}", where, source_line=raw, expected=f"a {kind} value") from None
    raise CarveError("unknown value type", where, found=kind, choices=_TYPES, source_line=raw)


@dataclass
class ScriptedLeaves:
    """Leaves that return what a :class:`LeafScript` says, by leaf name."""

    script: LeafScript
    positions: dict[str, int] = field(default_factory=dict)

    def tick(self, context: LeafContext) -> Status:
        name = context.node.name
        index = self.positions.get(name, 0)
        self.positions[name] = index + 1
        return self.script.plan(name).result(index)

    def halt(self, context: LeafContext) -> None:
        return None
