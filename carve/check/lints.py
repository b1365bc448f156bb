"""Lints that fall out of the model: problems worth a look even when every property holds.

- ``never-ticked``: a node no reachable run ever ticks (explored with the explicit
  engine, so only for models it can enumerate within a state limit and a time limit);
  under a Fallback this means the earlier children always succeed, so the later ones
  are dead.
- ``no-contract``: a leaf without a contract (carve assumed "anything may happen").
- ``tick-never-returns``: a reachable tickOnce whose wake-up passes can repeat forever
  (BT.CPP hangs in it; e.g. RetryUntilSuccessful of -1 attempts over a leaf that may fail
  at once), reported at the innermost Repeat/RetryUntilSuccessful around the leaves of
  the repeating passes (else at their nearest common ancestor); found by the same
  exploration as ``never-ticked``.
- ``retry-forever-at-once`` (``carve lint``, from the tree alone): a Repeat or
  RetryUntilSuccessful of -1 cycles/attempts whose child may finish in the tick it starts
  (its first leaf is not a Sleep or Delay that waits): without contracts nothing says the
  child ever returns RUNNING, and then the tickOnce may never return.
- ``read-never-written``: a blackboard entry the tree reads that nothing in the tree
  writes: no script, output port, SetBlackboard or contract effect (only its declared
  initial value sets it — often a forgotten writer, or an input that belongs in a port).

:func:`load_errors` is not a lint: it finds, without ticking, every error ``carve tick``
and ``carve run`` would stop at (each node's runner built as the engine builds it, each
literal port value read as its node reads it, a Parallel's thresholds against its
children), all of them, for ``carve lint``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

from carve.check.explicit import ExplicitGraph, LimitReached
from carve.check.system import Observed, System
from carve.check.tick_width import first_tick_width
from carve.errors import CarveError, SourceLocation
from carve.model import registry
from carve.model.contracts import BoundModel
from carve.model.expr import parse_script
from carve.model.ir import Node, PortKind, Tree
from carve.runtime.engine import Engine
from carve.runtime.nodes.base import Runner, as_int, port_bool
from carve.runtime.nodes.leaves import ExternalLeafRunner
from carve.runtime.nodes.nav2 import as_float
from carve.runtime.nodes.parallel import threshold
from carve.runtime.state import Value

_FALLBACKS = ("Fallback", "ReactiveFallback", "AsyncFallback", "FallbackStar")
_SCRIPT_PORTS = {"Script": "code", "ScriptCondition": "code", "Precondition": "if"}
#: How long the never-ticked lint may explore, in [s], and one tick of it (a tick of a large
#: tree can branch exponentially; past either the lint says nothing). ``carve verify``
#: pays it after every verification, so it is kept short.
LINT_TIMEOUT_S = 2.0
LINT_TICK_TIMEOUT_S = 0.5
#: A first tick with at least this many runs is not explored by the lint at all.
LINT_WIDE_TICK_RUNS = 2 ** 16


@dataclass(frozen=True, slots=True)
class Lint:
    rule: str  # never-ticked | no-contract | read-never-written | tick-never-returns
    message: str
    location: SourceLocation

    def __str__(self) -> str:
        return f"{self.location}: warning: {self.message} [{self.rule}]"


def document_element(path: str) -> str | None:
    """The name of the file's document element (``root`` for a BehaviorTree.CPP file, v3
    or v4, Groot's models files too; ``package`` for a ROS manifest, ``robot`` for a URDF,
    ``launch``...), read without the rest of the file; None when the file is not XML up to
    there, or cannot be read (then loading it reports why)."""
    from lxml import etree

    try:
        for _, element in etree.iterparse(path, events=("start",), resolve_entities=False, no_network=True):
            return etree.QName(element).localname
    except (etree.XMLSyntaxError, OSError):
        return None
    return None


def lint(tree: Tree, bound: BoundModel, system: System | None = None, max_states: int = 20_000,
         timeout_s: float = LINT_TIMEOUT_S) -> list[Lint]:
    """Every lint of the tree; reachability lints only when the model has <= max_states
    and is explored within ``timeout_s`` [s]."""
    found = [Lint("no-contract", f"leaf {tree.node(uid).name} ({tree.node(uid).id}) has no contract: "
                                 "anything may happen", tree.node(uid).location) for uid in bound.assumed]
    found += _unwritten_entries(tree, bound)
    if system is not None and first_tick_width(tree, bound).runs < LINT_WIDE_TICK_RUNS:
        found += _never_ticked(tree, system, max_states, timeout_s)
    return found


def _never_ticked(tree: Tree, system: System, max_states: int, timeout_s: float) -> list[Lint]:
    # Observing nothing keeps the graph smallest; the system still collects every node ticked.
    system = system.with_observed(Observed(frozenset(), conflicts=False, violations=False))
    graph = ExplicitGraph(system, max_states, min(timeout_s, LINT_TICK_TIMEOUT_S))
    graph.timeout_s = timeout_s
    graph.deadline = time.monotonic() + timeout_s
    todo = list(graph.initial)
    seen = set(todo)
    try:
        while todo:
            state = todo.pop()
            for after in graph.successors(state):
                if after not in seen:
                    seen.add(after)
                    todo.append(after)
    except LimitReached:
        return []  # too big to tell: no guesses
    ticked = system.ever_ticked
    lints = [_never_returns(tree, leaves) for leaves in sorted(system.ever_diverged, key=sorted)]
    for node in tree.nodes:
        parent = _parent(tree, node)
        if node.uid in ticked or (parent is not None and parent.uid not in ticked):
            continue  # report only the topmost node of a dead part
        if parent is not None and parent.id in _FALLBACKS:
            message = (f"{node.name} is never ticked: the earlier children of {parent.name} always succeed, "
                       "so this child is dead")
        else:
            message = f"{node.name} is never ticked in any reachable run"
        lints.append(Lint("never-ticked", message, node.location))
    return lints


_LOOPS = ("Repeat", "RetryUntilSuccessful")
_LOOP_PORTS = {"Repeat": "num_cycles", "RetryUntilSuccessful": "num_attempts"}
_WAITS = {"Sleep": "msec", "Delay": "delay_msec"}
_ALL_CHILDREN = ("Parallel", "ParallelAll")


def tree_lints(tree: Tree) -> list[Lint]:
    """The lints that need only the tree (``carve lint``)."""
    found = []
    for node in tree.nodes:
        port = _LOOP_PORTS.get(node.id)
        value = node.port(port) if port is not None else None
        if value is None or value.kind is not PortKind.LITERAL or value.text.strip() != "-1":
            continue
        if _may_finish_at_once(node.children[0]):
            found.append(Lint("retry-forever-at-once",
                              f"{node.name} ({node.id}, {port}=-1) re-ticks its child at once whenever it finishes "
                              "in the tick it started, within the same tickOnce: if it always does, the tick never "
                              "returns (BT.CPP hangs); carve verify checks it against the contracts",
                              node.location))
    return found


def _may_finish_at_once(node: Node) -> bool:
    """Whether ``node`` may return SUCCESS or FAILURE in the tick that starts it."""
    wait = _WAITS.get(node.id)
    if wait is not None:
        value = node.port(wait)
        return value is None or value.kind is not PortKind.LITERAL or value.text.strip() in ("0", "")
    if not node.children:
        return True  # a leaf: only a contract could say it always runs first
    if node.id in _ALL_CHILDREN:
        return all(_may_finish_at_once(child) for child in node.children)
    return _may_finish_at_once(node.children[0])


def _never_returns(tree: Tree, leaves: frozenset[int]) -> Lint:
    paths = [_ancestors(tree, tree.node(uid)) for uid in sorted(leaves)] or [[tree.root]]
    common = [node for node in paths[0] if all(node in path for path in paths[1:])]
    loop = next((node for node in reversed(common) if node.id in _LOOPS), common[-1])
    names = ", ".join(tree.node(uid).name for uid in sorted(leaves)) or "no leaf"
    return Lint("tick-never-returns", f"a tick may never return: {loop.name} can re-tick its children forever within "
                                      f"one tick ({names} answering at once the same way every time), and BT.CPP "
                                      "hangs in such a tick", loop.location)


def _ancestors(tree: Tree, node: Node) -> list[Node]:
    """The root first, ``node`` last."""
    path = [node]
    parent = _parent(tree, node)
    while parent is not None:
        path.append(parent)
        parent = _parent(tree, parent)
    return path[::-1]


_PARENTS: dict[int, tuple[Tree, dict[int, Node]]] = {}


def _parent(tree: Tree, node: Node) -> Node | None:
    """The node's parent (a map made once per tree: a search per node is quadratic)."""
    made = _PARENTS.get(id(tree))
    if made is None or made[0] is not tree:
        _PARENTS.clear()
        made = _PARENTS[id(tree)] = (tree, {child.uid: parent for parent in tree.nodes for child in parent.children})
    return made[1].get(node.uid)


def _unwritten_entries(tree: Tree, bound: BoundModel) -> list[Lint]:
    written: set[str] = set()
    enums = {name for v in bound.world.variables for name in v.domain.names} | {v.name for v in bound.world.variables
                                                                                 if not v.blackboard}
    for _, contract in bound.contracts:
        for outcome in contract.outcomes:
            written |= {effect.target for effect in outcome.effects}
        written |= {effect.target for effect in contract.halt_effects}
    reads: dict[str, Node] = {}
    for node in tree.nodes:
        programs = [script.program for script in node.scripts]
        code = node.port(_SCRIPT_PORTS.get(node.id, ""))
        if code is not None and code.kind is PortKind.LITERAL:
            programs.append(parse_script(code.text, node.location))
        for program in programs:
            written |= program.writes
            for key in program.reads - enums:
                reads.setdefault(key, node)
        model = tree.model(node.id)
        spec = None if node.external else registry.lookup(node.written_id or node.id, tree.format_version)
        ports = model.ports if model else spec.ports if spec else ()
        directions = {p.name: p.direction for p in ports}
        for port in node.ports:
            if port.kind not in (PortKind.ENTRY, PortKind.ROOT_ENTRY) or port.key is None:
                continue
            direction = directions.get(port.name, "output" if node.id == "SetBlackboard" and
                                       port.name == "output_key" else "input")
            if direction in ("output", "inout") or (node.id == "SetBlackboard" and port.name == "output_key"):
                written.add(port.key)
            if direction in ("input", "inout") and node.subtree is None:
                reads.setdefault(port.key, node)
    return [Lint("read-never-written", f"{node.name} reads the entry '{key}', which nothing in the tree writes",
                 node.location) for key, node in sorted(reads.items()) if key.lstrip("@") not in written
            and key not in written]


# --- load errors: what ticking would stop at -----------------------------------------------------

class _CheckingEngine(Engine):
    """An engine that builds every runner it can: a node whose runner cannot be built
    is noted and stands in as a leaf, so the nodes after it are built too."""

    def __init__(self, tree: Tree) -> None:
        self.errors: list[CarveError] = []
        super().__init__(tree)

    def _build(self, node: Node, runners: dict[int, Runner]) -> Runner:
        try:
            return super()._build(node, runners)
        except CarveError as error:
            self.errors.append(error)
            stand_in = ExternalLeafRunner(node, self.machine, [], {})
            runners[node.uid] = stand_in
            return stand_in


def _as_double(value: Value | None, node: Node, port: str) -> float:
    return as_float(value, node, f"port '{port}'")


#: How each typed port of a built-in is read when it is ticked (the runners' own readers).
_READERS: dict[str, Callable[[Value | None, Node, str], object]] = {
    "int": as_int, "unsigned": as_int, "bool": port_bool, "double": _as_double}
#: Ports read as integers whatever the node's spec calls them (v3's Parallel is renamed).
_THRESHOLDS = {"Parallel": (("success_count", "-1"), ("failure_count", "1")), "ParallelAll": (("max_failures", "1"),)}


def load_errors(tree: Tree) -> list[CarveError]:
    """Every error ticking ``tree`` would stop at that can be found without ticking, in
    node order: runners that cannot be built, literal port values their node cannot
    read, Parallel thresholds larger than the children."""
    try:
        engine = _CheckingEngine(tree)
        errors = list(engine.errors)
    except CarveError as failed:  # before any runner: the blackboard scopes, the enums
        errors = [failed]
    for node in tree.nodes:
        errors += _port_errors(tree, node)
    unique: dict[str, CarveError] = {}
    for found in errors:
        unique.setdefault(str(found), found)
    return sorted(unique.values(), key=lambda e: (e.location.line if e.location else 0))


def _literal(node: Node, name: str, default: str | None) -> str | None:
    value = node.port(name)
    if value is None:
        return default
    return value.text if value.kind is PortKind.LITERAL else None


def _port_errors(tree: Tree, node: Node) -> list[CarveError]:
    if node.external or node.subtree is not None:
        return []
    errors: list[CarveError] = []
    thresholds = _THRESHOLDS.get(node.id, ())
    spec = registry.lookup(node.written_id or node.id, tree.format_version)
    typed = {name for name, _ in thresholds}
    for port in spec.ports if spec is not None else ():
        reader = _READERS.get(port.type or "")
        text = _literal(node, port.name, None)
        if reader is None or text is None or port.name in typed or port.direction != "input":
            continue
        try:
            reader(text, node, port.name)
        except CarveError as error:
            errors.append(error)
    values = []
    for name, default in thresholds:
        text = _literal(node, name, default)
        try:
            values.append((name, None if text is None else threshold(as_int(text, node, name), len(node.children))))
        except CarveError as error:
            errors.append(error)
    count = len(node.children)
    if values and all(value is not None for _, value in values) and any(value > count for _, value in values
                                                                      if value is not None):
        shown = ", ".join(f"{name}={value}" for name, value in values)
        if node.id == "Parallel":
            errors.append(CarveError(f"{node.name}: a threshold is larger than its {count} children", node.location,
                                     expected=f"success_count and failure_count <= {count}", found=shown))
        else:
            errors.append(CarveError(f"{node.name}: max_failures is larger than its {count} children", node.location,
                                     expected=f"max_failures <= {count}", found=shown))
    return errors
