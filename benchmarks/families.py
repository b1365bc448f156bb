"""Published model-checking benchmark families, written as BT.CPP XML + carve YAML.

- Checklist (BehaVerify, SEFM 2022): n checks; check i is a Fallback of the condition
  "item i done" and an action that may fail or succeed and, on success, marks item i
  done; the checks hang off a chain of binary Sequences (4n-1 nodes). 100 properties at
  n = 50.
- Binary tree (BehaVerify, FM 2026): a counter from 0 to 2^L; a binary Fallback tree of
  2^L "counter == i" conditions gates an increment, and a decrement runs when the
  increment fails; a KeepRunningUntilFailure keeps counting (2^(L+1)+7 nodes). "counter < 2^L" fails only after 2^L ticks; "counter <= 2^L" holds.
- Random trees of a given size with contracts: an invariant that holds and a planted
  violation.

Each generator returns a :class:`Family` with the texts; :func:`write` puts them in a
directory as ``tree.xml``, ``contracts.yaml`` and ``properties.yaml``.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Family:
    name: str
    tree: str
    contracts: str
    properties: str


def _document(body: str) -> str:
    return f'<root BTCPP_format="4" main_tree_to_execute="Main">\n<BehaviorTree ID="Main">\n{body}\n</BehaviorTree>\n</root>\n'


def checklist(n: int) -> Family:
    checks = [f'<Fallback name="check{i}"><Done name="done{i}" item="{i}"/><Do name="do{i}" item="{i}"/></Fallback>'
              for i in range(1, n + 1)]
    body = checks[-1]
    for check in reversed(checks[:-1]):
        body = f"<Sequence>{check}{body}</Sequence>"
    world = "\n".join(f"  item{i}_done: {{type: bool, initial: false}}" for i in range(1, n + 1))
    contracts = f"""world:
{world}
contracts:
  Done:
    kind: condition
    returns: item${{item}}_done
  Do:
    kind: action
    running: false
    outcomes:
      - status: SUCCESS
        effects: {{"item${{item}}_done": true}}
      - status: FAILURE
"""
    props = []
    for i in range(2, n + 1):
        props.append(f"  - name: order_{i}\n    description: item {i} is done only after item {i - 1}\n"
                     f"    invariant: '!item{i}_done || item{i - 1}_done'")
    for i in range(1, n + 1):
        props.append(f"  - name: success_needs_{i}\n    description: the checklist succeeds only with item {i} done\n"
                     f"    invariant: 'root != SUCCESS || item{i}_done'")
    props.append("  - name: can_finish\n    description: every item can be done\n"
                 f"    reachable: 'root == SUCCESS && item{n}_done'")
    properties = "contracts: [contracts.yaml]\nproperties:\n" + "\n".join(props[:100]) + "\n"
    return Family(f"checklist-{n}", _document(body), contracts, properties)


def binary_tree(levels: int) -> Family:
    top = 2 ** levels

    def fallback(lo: int, hi: int) -> str:
        if hi - lo == 1:
            return f'<IsCount name="is{lo}" value="{lo}"/>'
        mid = (lo + hi) // 2
        return f"<Fallback>{fallback(lo, mid)}{fallback(mid, hi)}</Fallback>"

    body = (f'<KeepRunningUntilFailure><Fallback name="step"><Sequence name="count_up">{fallback(0, top)}'
            '<Increment name="inc"/></Sequence><Sequence name="count_down"><Inverter><AlwaysFailure/></Inverter>'
            '<Decrement name="dec"/></Sequence></Fallback></KeepRunningUntilFailure>')
    contracts = f"""world:
  counter: {{type: int, min: 0, max: {top}, initial: 0}}
contracts:
  IsCount:
    kind: condition
    returns: counter == $value
  Increment:
    kind: action
    running: false
    outcomes:
      - status: SUCCESS
        when: counter < {top}
        effects: {{counter: counter + 1}}
      - status: FAILURE
  Decrement:
    kind: action
    running: false
    outcomes:
      - status: SUCCESS
        when: counter > 0
        effects: {{counter: counter - 1}}
      - status: FAILURE
"""
    properties = f"""contracts: [contracts.yaml]
properties:
  - name: below_top
    description: the counter stays below 2^L (false after 2^L increments)
    invariant: counter < {top}
  - name: at_most_top
    description: the counter never exceeds 2^L
    invariant: counter <= {top}
"""
    return Family(f"binary-{levels}", _document(body), contracts, properties)


def random_tree(size: int, seed: int = 0) -> Family:
    """About ``size`` nodes of Sequences/Fallbacks over skill leaves with contracts.

    Each skill ``S<k>`` may succeed (setting ``v<k> := true``) or fail; a level counter
    ``level`` (declared 0..5) counts successes up to 3. Property ``safe`` (holds, but not
    by the declared range alone): ``level <= 3``. Property ``planted`` (violated):
    ``!(v0 && v1)`` — reachable once the first two skills have succeeded.
    """
    rng = random.Random(seed)
    skills = max(2, size // 4)
    count = 0
    used = 0

    def node(depth: int) -> str:
        nonlocal count, used
        count += 1
        if count >= size - 1 or depth > 6 or (depth > 1 and rng.random() < 0.35):
            k = used % skills if used >= skills else used
            used += 1
            return f'<Skill name="s{count}" k="{k}"/>'
        kind = rng.choice(["Sequence", "Fallback", "ReactiveSequence"])
        children = [node(depth + 1) for _ in range(rng.randint(2, 4)) if count < size - 1]
        if not children:
            children = [f'<Skill name="s{count}x" k="0"/>']
        return f"<{kind}>{''.join(children)}</{kind}>"

    parts = []
    while count < size - 3:
        parts.append(node(1))
    body = f"<Sequence><Skill name=\"first\" k=\"0\"/><Skill name=\"second\" k=\"1\"/>{''.join(parts)}</Sequence>"
    world = "\n".join(f"  v{k}: {{type: bool, initial: false}}" for k in range(skills))
    contracts = f"""world:
{world}
  level: {{type: int, min: 0, max: 5, initial: 0}}
contracts:
  Skill:
    kind: action
    running: {{min_ticks: 0, max_ticks: 1}}
    outcomes:
      - status: SUCCESS
        effects: {{"v$k": true, level: "level < 3 ? level + 1 : level"}}
      - status: FAILURE
"""
    properties = """contracts: [contracts.yaml]
properties:
  - name: safe
    description: the level counter is bounded
    invariant: level <= 3
  - name: planted
    description: a violation planted on purpose (the first two skills can both succeed)
    invariant: '!(v0 && v1)'
"""
    return Family(f"random-{size}", _document(body), contracts, properties)


def write(family: Family, directory: Path) -> Path:
    """Write the family's files into ``directory``; returns the tree's path."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "tree.xml").write_text(family.tree)
    (directory / "contracts.yaml").write_text(family.contracts)
    (directory / "properties.yaml").write_text(family.properties)
    return directory / "tree.xml"
