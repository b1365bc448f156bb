"""BehaVerify's benchmark families, each written once and rendered for carve and for NuSMV.

A family's tree is one small description (:class:`Node`); :func:`xml_body` renders it as
BT.CPP XML for carve and :func:`smv_tick` as the DEFINEs of one root tick for NuSMV, so
both tools get the same problem. Every leaf of these trees answers at once (SUCCESS or
FAILURE, never RUNNING), so a tick runs from the root to completion and a node's tick is
two booleans: ``t_<id>`` (it was ticked) and ``ok_<id>`` (it answered SUCCESS).

- Checklist (BehaVerify, examples/checklist): n subtrees ``Fallback sel<i>`` of
  ``safety_check<i>`` (answers SUCCESS or FAILURE, freely, on every tick) and
  ``backup<i>`` (always SUCCESS), paired by a FIFO queue (pop two, push
  ``Sequence linkSeq<c>`` of them, until one is left). Properties ``hold<i>``: a failed
  check is followed by its backup (holds); ``viol<i>``: it is not (violated at tick 1).
  In SMV: ``started`` (FALSE in the initial state, before any tick: carve's tick 0) and
  one unconstrained boolean VAR ``ans<i>`` per check, the answer of that state's tick.
- Binary counter (BehaVerify FM 2026; carve's files are ``families.binary_tree(L)``):
  a counter 0..2^L; a binary Fallback tree of ``counter == i`` conditions gates an
  increment, a decrement runs when that Sequence fails, under a KeepRunningUntilFailure.
  ``below_top`` (counter < 2^L) is violated at tick 2^L, ``at_most_top`` holds. In SMV:
  ``VAR counter : 0..2^L``; the DEFINEs are the tick from the current state and
  ``next(counter)`` applies the effect of the leaf that succeeded.

A NuSMV state k is the state after carve's tick k (state 1 is the initial state, tick 0),
so a counterexample of k+1 states is carve's "violated at tick k".
"""

from __future__ import annotations

import sys
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import yaml

_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:  # benchmarks/ is no package: its modules import each other by path
    sys.path.insert(0, _HERE)
import families  # noqa: E402

#: A verdict: None = holds, k = violated at tick k.
Expected = int | None


@dataclass(frozen=True)
class Node:
    """A tree node: ``kind`` is the BT.CPP element; ``attrs`` its XML attributes in order."""

    kind: str
    name: str | None = None
    children: tuple[Node, ...] = ()
    attrs: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Problem:
    """One benchmark problem: carve's three files and NuSMV's model, the same question."""

    family: str  # "checklist" or "binary"
    name: str  # the problem, e.g. "hold0", "all"
    size: int  # n (checks) or L (levels)
    tree: str  # carve: BT.CPP XML
    contracts: str  # carve: contracts YAML
    properties: str  # carve: properties YAML (names the contracts as contracts.yaml)
    smv_model: str  # NuSMV: the model without specifications
    specs: tuple[tuple[str, str], ...]  # (property name, SMV invariant), in SMV order
    expected: dict[str, Expected] = field(default_factory=dict)

    def smv(self, ltl: bool = False) -> str:
        """The NuSMV file: INVARSPEC per property, or LTLSPEC G(...) when ``ltl``."""
        keyword, wrap = ("LTLSPEC", "G ({})") if ltl else ("INVARSPEC", "({})")
        specs = [f"{keyword} NAME {name} := {wrap.format(expr)};" for name, expr in self.specs]
        return self.smv_model + "\n".join(specs) + "\n"

    def write(self, directory: Path, ltl: bool = False) -> tuple[Path, Path, Path]:
        """Write tree.xml, contracts.yaml, properties.yaml and model.smv; returns (tree,
        properties, model) paths."""
        directory.mkdir(parents=True, exist_ok=True)
        (directory / "tree.xml").write_text(self.tree)
        (directory / "contracts.yaml").write_text(self.contracts)
        (directory / "properties.yaml").write_text(self.properties)
        (directory / "model.smv").write_text(self.smv(ltl))
        return directory / "tree.xml", directory / "properties.yaml", directory / "model.smv"


# --- rendering one description two ways -------------------------------------------------

def xml_body(node: Node) -> str:
    """The node as BT.CPP XML (no whitespace between elements)."""
    attrs = ([("name", node.name)] if node.name else []) + list(node.attrs)
    head = node.kind + "".join(f' {key}="{value}"' for key, value in attrs)
    if not node.children:
        return f"<{head}/>"
    return f"<{head}>{''.join(xml_body(c) for c in node.children)}</{node.kind}>"


def _document(body: str) -> str:
    return (f'<root BTCPP_format="4" main_tree_to_execute="Main">\n<BehaviorTree ID="Main">\n'
            f'{body}\n</BehaviorTree>\n</root>\n')


def smv_tick(root: Node, root_ticked: str, leaf_ok: Callable[[Node], str]) -> tuple[list[str], dict[int, str]]:
    """DEFINE lines for one root tick of a tree whose leaves never answer RUNNING.

    Sequence: child k is ticked when the earlier ones succeeded, success = all succeeded;
    Fallback: child k is ticked when the earlier ones failed, success = one succeeded;
    Inverter swaps; KeepRunningUntilFailure ticks its child once per tick (its own
    RUNNING/FAILURE is not needed: only allowed at the root). ``leaf_ok`` gives a leaf's
    success. Returns the lines and each node's SMV id (keyed by ``id(node)``)."""
    lines: list[str] = []
    ids: dict[int, str] = {}
    counter = 0

    def visit(node: Node, ticked: str) -> str:
        nonlocal counter
        ident = node.name or f"n{counter}"
        counter += 1
        ids[id(node)] = ident
        lines.append(f"  t_{ident} := {ticked};")
        if node.kind in ("Sequence", "Fallback"):
            gate = "" if node.kind == "Sequence" else "!"
            kids: list[str] = []
            for k, child in enumerate(node.children):
                before = [f"{gate}{kids[j]}" for j in range(k)]
                kids.append(visit(child, " & ".join([f"t_{ident}"] + before)))
            joint = " & " if node.kind == "Sequence" else " | "
            ok = joint.join(kids)
        elif node.kind in ("Inverter", "KeepRunningUntilFailure"):
            if node.kind == "KeepRunningUntilFailure" and ticked != root_ticked:
                raise ValueError("KeepRunningUntilFailure is only encoded at the root")
            inner = visit(node.children[0], f"t_{ident}")
            ok = f"!{inner}" if node.kind == "Inverter" else "FALSE"
        elif node.children:
            raise ValueError(f"no SMV encoding for {node.kind}")
        else:
            ok = leaf_ok(node)
        lines.append(f"  ok_{ident} := {ok};")
        return f"ok_{ident}"

    visit(root, root_ticked)
    return lines, ids


# --- checklist --------------------------------------------------------------------------

_CHECK_CONTRACTS = """contracts:
  Check:
    kind: action
    running: false
    outcomes:
      - status: SUCCESS
      - status: FAILURE
"""


def checklist_tree(n: int) -> Node:
    """BehaVerify's checklist shape: n check/backup Fallbacks paired by a FIFO queue."""
    queue = deque(Node("Fallback", f"sel{i}", (Node("Check", f"safety_check{i}"), Node("AlwaysSuccess", f"backup{i}")))
                  for i in range(n))
    links = 0
    while len(queue) > 1:
        a, b = queue.popleft(), queue.popleft()
        queue.append(Node("Sequence", f"linkSeq{links}", (a, b)))
        links += 1
    return queue[0]


def checklist(n: int, which: str) -> Problem:
    """``which``: "hold0", "viol0" (one property) or "all" (hold<i> and viol<i> for all i)."""
    root = checklist_tree(n)
    indices = range(n) if which == "all" else [int(which[4:])]
    kinds = ["hold", "viol"] if which == "all" else [which[:4]]
    props: list[tuple[str, str, str]] = []  # (name, carve invariant, SMV invariant)
    for i in indices:
        for kind in kinds:
            neg = "!" if kind == "viol" else ""
            props.append((f"{kind}{i}", f"status(safety_check{i}) != FAILURE || {neg}ticked(backup{i})",
                          f"st_safety_check{i} = failure -> {neg}t_backup{i}"))
    properties = "contracts: [contracts.yaml]\nproperties:\n" + "".join(
        f"  - name: {name}\n    invariant: '{inv}'\n" for name, inv, _ in props)

    def leaf_ok(leaf: Node) -> str:  # a check answers ans<i>; a backup always succeeds
        return f"ans{(leaf.name or '').removeprefix('safety_check')}" if leaf.kind == "Check" else "TRUE"

    defines, _ = smv_tick(root, "started", leaf_ok)
    model = ["MODULE main", "CONSTANTS none, success, failure;", "VAR", "  started : boolean;"]
    model += [f"  ans{i} : boolean;  -- safety_check{i}'s answer in this state's tick (free)" for i in range(n)]
    model += ["ASSIGN", "  init(started) := FALSE;  -- the initial state: no tick yet", "  next(started) := TRUE;",
              "DEFINE"] + defines
    model += [f"  st_safety_check{i} := case !t_safety_check{i} : none; ok_safety_check{i} : success; "
              "TRUE : failure; esac;" for i in range(n)]
    expected: dict[str, Expected] = {name: (1 if name.startswith("viol") else None) for name, _, _ in props}
    return Problem("checklist", which, n, _document(xml_body(root)), _CHECK_CONTRACTS, properties,
                   "\n".join(model) + "\n", tuple((name, smv) for name, _, smv in props), expected)


# --- binary counter ---------------------------------------------------------------------

def binary_counter_tree(levels: int) -> Node:
    """The tree of ``families.binary_tree(levels)`` as a description."""
    def fallback(lo: int, hi: int) -> Node:
        if hi - lo == 1:
            return Node("IsCount", f"is{lo}", attrs=(("value", str(lo)),))
        mid = (lo + hi) // 2
        return Node("Fallback", None, (fallback(lo, mid), fallback(mid, hi)))

    up = Node("Sequence", "count_up", (fallback(0, 2 ** levels), Node("Increment", "inc")))
    down = Node("Sequence", "count_down", (Node("Inverter", None, (Node("AlwaysFailure"),)), Node("Decrement", "dec")))
    return Node("KeepRunningUntilFailure", None, (Node("Fallback", "step", (up, down)),))


#: ``families.binary_tree``'s property names: violated at tick 2^L / holds.
BINARY_PROPERTIES = ("below_top", "at_most_top")


def binary_counter(levels: int, which: str) -> Problem:
    """``which``: "below_top", "at_most_top" (one property) or "both"."""
    top = 2 ** levels
    carve = families.binary_tree(levels)
    root = binary_counter_tree(levels)
    if _document(xml_body(root)) != carve.tree:
        raise AssertionError("binary_counter_tree no longer matches families.binary_tree")
    names = list(BINARY_PROPERTIES) if which == "both" else [which]
    loaded = yaml.safe_load(carve.properties)
    loaded["properties"] = [p for p in loaded["properties"] if p["name"] in names]
    properties = yaml.safe_dump(loaded, sort_keys=False)

    def leaf_ok(leaf: Node) -> str:
        return {"IsCount": f"counter = {dict(leaf.attrs).get('value')}", "Increment": f"counter < {top}",
                "Decrement": "counter > 0", "AlwaysFailure": "FALSE"}[leaf.kind]

    defines, _ = smv_tick(root, "TRUE", leaf_ok)
    model = ["MODULE main", "VAR", f"  counter : 0..{top};", "DEFINE"] + defines + [
        "ASSIGN", "  init(counter) := 0;",
        "  -- the effect of this state's tick: the leaf that succeeded",
        "  next(counter) := case t_inc & ok_inc : counter + 1; t_dec & ok_dec : counter - 1; TRUE : counter; esac;"]
    smv = {"below_top": f"counter < {top}", "at_most_top": f"counter <= {top}"}
    expected: dict[str, Expected] = {"below_top": top, "at_most_top": None}
    return Problem("binary", which, levels, carve.tree, carve.contracts, properties, "\n".join(model) + "\n",
                   tuple((n, smv[n]) for n in names), {n: expected[n] for n in names})


#: The problems of each family.
CHECKLIST_PROBLEMS = ("hold0", "viol0", "all")
BINARY_PROBLEMS = BINARY_PROPERTIES


def problem(family: str, which: str, size: int) -> Problem:
    return checklist(size, which) if family == "checklist" else binary_counter(size, which)
