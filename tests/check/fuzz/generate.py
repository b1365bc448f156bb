"""Random closed systems: a BT.CPP 4 (or 3) tree, its contracts and world, and properties of every kind.

:func:`generate` builds one :class:`~tests.check.fuzz.files.SystemFiles` from a
:class:`~tests.check.fuzz.draw.Draw`; :func:`systems` is the hypothesis strategy.
With ``v3`` the tree is a BT.CPP 3 file (no ``BTCPP_format``, ticked with BT.CPP 3.8's
semantics by ``tickRoot``): only the node types and port spellings 3.8 has
(``SequenceStar``, Parallel's ``success_threshold``/``failure_threshold``, a
``WhileDoElse`` of three children, the ``BlackboardCheck*`` decorators over the typed
entries, a ``SubTree`` remapping ``internal="external"`` without braces or sharing the
parent's blackboard with ``__shared_blackboard``), no scripts at all.

The vocabulary is fixed, the shapes and domains are not:

- world variables ``w`` (bool), ``k`` (int 0..K, K random), ``room`` (enum of 2 or 3
  rooms), changed by contracts' effects and the environment's updates;
- typed root-blackboard entries ``b`` (bool), ``n`` (int 0..3), ``loc`` (enum) that the
  tree's scripts (Script, ScriptCondition, Precondition, ``_skipIf``...) read and write,
  always within their domains, and that effects may set too;
- leaves ``Act1..Act3`` (actions with contracts), ``Move`` (an action whose contract
  substitutes its port ``to``), ``Free`` (an action without contract), ``Check1``
  (a condition with ``returns``), ``Check2`` (a condition that may answer either way),
  ``Probe`` (a condition without contract), and the built-in leaves;
- 3 to 12 nodes over every control node and decorator family carve ticks, Nav2's included.

Properties read ``tick`` through arithmetic (``tick > 3 + 5``), world variables,
blackboard entries and node observables, so that saturating or mis-modelled observables
show up as false verdicts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hypothesis import strategies as st

from tests.check.fuzz.draw import Draw, HypothesisDraw
from tests.check.fuzz.files import CONTRACTS_FILE, SystemFiles
from carve.model.observables import OBSERVABLE_NAMES
from carve.model.semantics import Semantics
from carve.runtime.machine import TickMode

#: Tree scripts over the typed blackboard entries, within their domains.
BOARD_CONDITIONS = ("b", "!b", "n < 2", "n == 3 || b", "loc == 'north'", "b && n != 1", "loc != 'east' && !b")
BOARD_ASSIGNMENTS = ("b := !b", "n := n < 3 ? n + 1 : 0", "b := n > 1", "loc := 'south'",
                     "loc := b ? 'east' : 'north'", "n := 0; b := true", "n := n > 0 ? n - 1 : 3")
LOCATIONS = ("north", "south", "east")
SEQUENCES = ("Sequence", "SequenceWithMemory", "AsyncSequence", "ReactiveSequence", "Fallback", "AsyncFallback",
             "ReactiveFallback", "PipelineSequence", "RoundRobin")
#: The nodes the symbolic engines do not translate (the robot's speed is a real number): a
#: case without them reaches every engine.
NOT_SYMBOLIC = frozenset({"SpeedController"})
PLAIN_DECORATORS = ("Inverter", "ForceSuccess", "ForceFailure", "KeepRunningUntilFailure")
ACTIONS = ("Act1", "Act2", "Act3", "Move", "Free")
CONDITIONS = ("Check1", "Check2", "Probe")
#: BT.CPP 3.8's control nodes of the families above (3.8 has no AsyncSequence/AsyncFallback;
#: its SequenceWithMemory is written SequenceStar).
SEQUENCES_V3 = ("Sequence", "SequenceStar", "ReactiveSequence", "Fallback", "ReactiveFallback", "PipelineSequence",
                "RoundRobin")
#: BT.CPP 3.8's BlackboardCheck* decorators over the typed entries: (ID, value_A, values of value_B);
#: BlackboardCheckBool (over the bool entry b) twice as often as the others.
BLACKBOARD_CHECKS = (("BlackboardCheckBool", "{b}", ("true", "false")), ("BlackboardCheckBool", "{b}", ("1", "false")),
                     ("BlackboardCheckInt", "{n}", ("0", "1", "3")),
                     ("BlackboardCheckDouble", "{n}", ("2", "0.0")),
                     ("BlackboardCheckString", "{loc}", LOCATIONS))
PRE_CONDITIONS = ("_skipIf", "_successIf", "_failureIf", "_while")
POST_SCRIPTS = ("_onSuccess", "_onFailure", "_post", "_onHalted")


@dataclass(frozen=True)
class WorldShape:
    """The random part of the world: the int bound and the rooms."""

    k_max: int
    rooms: tuple[str, ...]


@dataclass
class LeafUse:
    name: str
    leaf_id: str  # registration ID, or a built-in's
    action: bool
    external: bool


@dataclass
class TreeShape:
    """What the properties may name in the tree built."""

    leaves: list[LeafUse] = field(default_factory=list)
    composites: list[str] = field(default_factory=list)  # names of controls and decorators
    subtrees: list[str] = field(default_factory=list)  # <BehaviorTree> elements of the subtrees

    @property
    def size(self) -> int:
        return len(self.leaves) + len(self.composites)

    def names(self) -> list[str]:
        return [leaf.name for leaf in self.leaves] + self.composites

    def actions(self) -> list[str]:
        return [leaf.name for leaf in self.leaves if leaf.action and leaf.external]


def _xml(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")


# --- trees ------------------------------------------------------------------------------------

class TreeBuilder:
    """Builds one tree body of at most ``max_nodes`` nodes (the subtree elements apart)."""

    def __init__(self, draw: Draw, world: WorldShape, max_nodes: int, untranslated: bool = True, v3: bool = False) -> None:
        self.d = draw
        self.world = world
        self.max_nodes = max_nodes
        self.untranslated = untranslated  # may draw nodes the symbolic engines do not translate
        self.v3 = v3  # a BT.CPP 3 file: 3.8's nodes and spellings, no scripts
        self.shape = TreeShape()

    def scripted(self) -> str:
        """Scripted pre/post conditions on a node, now and then (never in a BT.CPP 3 file)."""
        d = self.d
        if self.v3 or not d.boolean(0.2):
            return ""
        attributes: list[str] = []
        for _ in range(d.integer(1, 2)):
            attribute = d.pick(PRE_CONDITIONS + POST_SCRIPTS)
            if any(attribute in a for a in attributes):
                continue
            code = d.pick(BOARD_CONDITIONS if attribute in PRE_CONDITIONS else BOARD_ASSIGNMENTS)
            attributes.append(f' {attribute}="{_xml(code)}"')
        return "".join(attributes)

    def leaf(self, condition: bool = False) -> str:
        d = self.d
        name = f"L{len(self.shape.leaves) + 1}"
        kind = "condition" if condition else d.pick(("action", "action", "action", "condition", "builtin"))
        if kind == "builtin":
            builtin = d.pick(("AlwaysSuccess", "AlwaysFailure", "SetBlackboard") if self.v3 else
                             ("AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard", "Sleep"))
            self.shape.leaves.append(LeafUse(name, builtin, builtin != "ScriptCondition", False))
            if builtin == "Script":
                return f'<Script name="{name}" code="{_xml(d.pick(BOARD_ASSIGNMENTS))}"{self.scripted()}/>'
            if builtin == "ScriptCondition":
                return f'<ScriptCondition name="{name}" code="{_xml(d.pick(BOARD_CONDITIONS))}"/>'
            if builtin == "SetBlackboard":
                # only text: the literal is stored as written, so an int or bool entry would hold text
                key, value = d.pick((("loc", "east"), ("loc", "north"), ("loc", "south")))
                return f'<SetBlackboard name="{name}" output_key="{key}" value="{value}"/>'
            if builtin == "Sleep":
                return f'<Sleep name="{name}" msec="{d.pick((0, 100, 200, 450))}"/>'
            return f'<{builtin} name="{name}"{self.scripted()}/>'
        if kind == "condition":
            leaf_id = d.pick(CONDITIONS)
            self.shape.leaves.append(LeafUse(name, leaf_id, False, True))
            return f'<{leaf_id} name="{name}"{self.scripted()}/>'
        leaf_id = d.pick(ACTIONS)
        self.shape.leaves.append(LeafUse(name, leaf_id, True, True))
        port = f' to="{d.pick(self.world.rooms)}"' if leaf_id == "Move" else ""
        return f'<{leaf_id} name="{name}"{port}{self.scripted()}/>'

    def room_left(self, children: int = 1) -> bool:
        return self.shape.size + 1 + children <= self.max_nodes

    def node(self, depth: int) -> str:
        d = self.d
        if depth >= 4 or not self.room_left() or (depth > 0 and d.boolean(0.3)):
            return self.leaf()
        name = f"C{len(self.shape.composites) + 1}"
        self.shape.composites.append(name)
        kinds: tuple[str, ...]
        if self.v3:
            kinds = SEQUENCES_V3 + SEQUENCES_V3 + PLAIN_DECORATORS + (
                "Parallel", "IfThenElse", "WhileDoElse", "Switch2", "RecoveryNode", "Repeat", "RetryUntilSuccessful",
                "Timeout", "Delay", "RateController", "SubTree", "SpeedController", "SingleTrigger",
                "GoalUpdatedController", "BlackboardCheck", "BlackboardCheck")
        else:
            kinds = SEQUENCES + SEQUENCES + PLAIN_DECORATORS + (
                "Parallel", "ParallelAll", "IfThenElse", "WhileDoElse", "Switch2", "TryCatch", "RecoveryNode",
                "Repeat", "RetryUntilSuccessful", "RunOnce", "Precondition", "Timeout", "Delay", "RateController",
                "SubTree", "SpeedController", "SingleTrigger", "GoalUpdatedController")
        kind = d.pick(kinds if self.untranslated else tuple(k for k in kinds if k not in NOT_SYMBOLIC))
        attrs = f' name="{name}"{self.scripted()}'
        if kind in SEQUENCES or kind in SEQUENCES_V3 or kind in ("Parallel", "ParallelAll", "TryCatch"):
            low = 2 if kind == "TryCatch" else 1
            count = d.integer(low, 3)
            body = "".join(self.node(depth + 1) for _ in range(count))
            if kind == "Parallel":
                success = d.pick((-1, *range(1, count + 1)))
                failure = d.pick((-1, *range(1, count + 1)))
                ports = ("success_threshold", "failure_threshold") if self.v3 else ("success_count", "failure_count")
                return f'<Parallel {ports[0]}="{success}" {ports[1]}="{failure}"{attrs}>{body}</Parallel>'
            if kind == "ParallelAll":
                failures = d.pick((-1, *range(1, count + 1)))
                return f'<ParallelAll max_failures="{failures}"{attrs}>{body}</ParallelAll>'
            if kind == "TryCatch":
                catch = d.pick(("", ' catch_on_halt="true"'))
                return f"<TryCatch{catch}{attrs}>{body}</TryCatch>"
            return f"<{kind}{attrs}>{body}</{kind}>"
        if kind in ("IfThenElse", "WhileDoElse"):
            branches = 2 if self.v3 and kind == "WhileDoElse" else d.integer(1, 2)  # 3.8 throws on 2 children
            body = self.leaf(condition=d.boolean(0.7)) + "".join(self.node(depth + 1) for _ in range(branches))
            return f"<{kind}{attrs}>{body}</{kind}>"
        if kind == "RecoveryNode":
            body = self.node(depth + 1) + self.node(depth + 1)
            return f'<RecoveryNode number_of_retries="{d.integer(0, 2)}"{attrs}>{body}</RecoveryNode>'
        if kind == "Switch2":
            variable = d.pick(('{n}" case_1="1" case_2="3', '{loc}" case_1="north" case_2="east'))
            body = "".join(self.node(depth + 1) for _ in range(3))
            return f'<Switch2 variable="{variable}"{attrs}>{body}</Switch2>'
        if kind in ("Repeat", "RetryUntilSuccessful"):
            port = "num_cycles" if kind == "Repeat" else "num_attempts"
            # BT.CPP 3.8 goes round within the tick: -1 more often, for ticks that never return
            cycles = d.pick((-1, -1, 0, 1, 2, 3) if self.v3 else (-1, 0, 1, 2, 3))
            return f'<{kind} {port}="{cycles}"{attrs}>{self.node(depth + 1)}</{kind}>'
        if kind == "RunOnce":
            return f'<RunOnce then_skip="{d.pick(("true", "false"))}"{attrs}>{self.node(depth + 1)}</RunOnce>'
        if kind == "Precondition":
            condition = _xml(d.pick(BOARD_CONDITIONS))
            otherwise = d.pick(("FAILURE", "SUCCESS", "SKIPPED", "RUNNING"))
            return f'<Precondition if="{condition}" else="{otherwise}"{attrs}>{self.node(depth + 1)}</Precondition>'
        if kind == "Timeout":
            return f'<Timeout msec="{d.pick((0, 100, 150, 300, 1000))}"{attrs}>{self.node(depth + 1)}</Timeout>'
        if kind == "Delay":
            return f'<Delay delay_msec="{d.pick((0, 100, 250, 800))}"{attrs}>{self.node(depth + 1)}</Delay>'
        if kind == "RateController":
            return f'<RateController hz="{d.pick((1, 2, 3, 5, 10, 20))}"{attrs}>{self.node(depth + 1)}</RateController>'
        if kind == "SpeedController":  # its rate follows the root entry robot_speed, which effects set
            rates = f'min_rate="{d.pick((1, 2))}" max_rate="{d.pick((4, 5, 10))}" min_speed="0" max_speed="1"'
            return f'<SpeedController {rates}{attrs}>{self.node(depth + 1)}</SpeedController>'
        if kind == "BlackboardCheck":
            return self.blackboard_check(attrs, depth)
        if kind == "SubTree":
            return self.subtree(name, depth)
        return f"<{kind}{attrs}>{self.node(depth + 1)}</{kind}>"

    def blackboard_check(self, attrs: str, depth: int) -> str:
        """A BT.CPP 3.8 BlackboardCheck* comparing a typed entry with a literal (either way round)."""
        d = self.d
        kind, entry, values = d.pick(BLACKBOARD_CHECKS)
        a, b = entry, d.pick(values)
        if d.boolean(0.25):
            a, b = b, a
        mismatch = d.pick(("", ' return_on_mismatch="FAILURE"', ' return_on_mismatch="SUCCESS"',
                           ' return_on_mismatch="RUNNING"'))
        return f'<{kind} value_A="{a}" value_B="{b}"{mismatch}{attrs}>{self.node(depth + 1)}</{kind}>'

    def subtree(self, name: str, depth: int) -> str:
        """A SubTree used once, its entries remapped to the root's (or auto-remapped)."""
        d = self.d
        sub_id = f"Sub{len(self.shape.subtrees) + 1}"
        self.shape.subtrees.append("")
        index = len(self.shape.subtrees) - 1
        remap = d.pick(("shared", "same", "renamed") if self.v3 else ("auto", "same", "renamed"))
        body = self.node(depth + 1)

        def pointer(key: str) -> str:  # v3: <SubTree internal="external"> names the parent's entry as written
            return key if self.v3 else "{" + key + "}"

        if remap == "renamed":  # the subtree calls them flag/count/place; the SubTree maps them to b/n/loc
            for inner, outer in (("b", "flag"), ("n", "count"), ("loc", "place")):
                body = _rename_entry(body, inner, outer)
            ports = f'flag="{pointer("b")}" count="{pointer("n")}" place="{pointer("loc")}"'
        elif remap == "same":
            ports = f'b="{pointer("b")}" n="{pointer("n")}" loc="{pointer("loc")}"'
        elif remap == "shared":
            ports = '__shared_blackboard="true"'
        else:
            ports = '_autoremap="true"'
        self.shape.subtrees[index] = f'<BehaviorTree ID="{sub_id}">{body}</BehaviorTree>'
        if self.v3:  # BT.CPP 3 names a SubTree node after its tree, whatever its name attribute says
            self.shape.composites[self.shape.composites.index(name)] = sub_id
            return f'<SubTree ID="{sub_id}" {ports}/>'
        return f'<SubTree ID="{sub_id}" name="{name}" {ports}/>'


def _rename_entry(xml: str, old: str, new: str) -> str:
    """Rename a blackboard entry in the scripts and ports of a subtree body."""
    import re

    def in_attribute(match: re.Match[str]) -> str:
        key, value = match.group(1), match.group(2)
        if key in ("name", "ID", "to"):
            return match.group(0)
        if key in ("output_key", ) and value == old:
            return f'{key}="{new}"'
        value = re.sub(rf"(?<![A-Za-z_'{{]){old}(?![A-Za-z0-9_'])", new, value)
        value = value.replace("{" + old + "}", "{" + new + "}")
        return f'{key}="{value}"'

    return re.sub(r'([A-Za-z_]+)="([^"]*)"', in_attribute, xml)


# --- contracts and world ----------------------------------------------------------------------

def _guards(world: WorldShape) -> tuple[str, ...]:
    rooms = world.rooms
    return ("w", "!w", "k > 0", f"k == {world.k_max}", f"room == {rooms[1]}", f"room != {rooms[0]}", "b", "n < 2",
            "loc == north", "w && k < 2", f"room == {rooms[0]} || b")


def _effects(world: WorldShape) -> tuple[tuple[str, str], ...]:
    k, rooms = world.k_max, world.rooms
    return (("w", "true"), ("w", "false"), ("w", "!w"), ("w", "any_of(true, false)"),
            ("k", f"any_of(0, {k})"), ("k", f"k < {k} ? k + 1 : 0"), ("k", f"k > 0 ? k - 1 : {k}"), ("k", "0"),
            ("room", rooms[1]), ("room", f"any_of({', '.join(rooms)})"), ("room", rooms[0]),
            ("b", "true"), ("n", "any_of(0, 3)"), ("loc", "south"), ("robot_speed", "any_of(0, 1)"))


def _yaml_value(text: str) -> str:
    """An expression as a YAML scalar (quoted where YAML would read it otherwise)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _initial(d: Draw, values: list[str]) -> str:
    if len(values) > 1 and d.boolean(0.3):
        return "{any_of: [" + ", ".join(values[:d.integer(2, len(values))]) + "]}"
    return values[0] if d.boolean(0.7) else d.pick(values)


def contracts_yaml(d: Draw, world: WorldShape, used: set[str]) -> str:
    guards, effects = _guards(world), _effects(world)
    lines = ["world:",
             f"  w: {{type: bool, initial: {_initial(d, ['false', 'true'])}}}",
             f"  k: {{type: int, min: 0, max: {world.k_max}, initial: "
             f"{_initial(d, [str(v) for v in range(world.k_max + 1)])}}}",
             f"  room: {{type: enum, values: [{', '.join(world.rooms)}], initial: {_initial(d, list(world.rooms))}}}",
             "blackboard:",
             f"  b: {{type: bool, initial: {_initial(d, ['false', 'true'])}}}",
             f"  n: {{type: int, min: 0, max: 3, initial: {_initial(d, ['0', '1', '2', '3'])}}}",
             f"  loc: {{type: enum, values: [{', '.join(LOCATIONS)}], initial: {_initial(d, list(LOCATIONS))}}}",
             f"  robot_speed: {{type: int, min: 0, max: 1, initial: {_initial(d, ['0', '1'])}}}"]
    updates = d.integer(0, 2)
    if updates:
        lines.append("environment:")
        for i in range(updates):
            lines.append(f"  - name: u{i}")
            if d.boolean(0.6):
                lines.append(f"    when: {_yaml_value(d.pick(guards))}")
            target, value = d.pick([e for e in effects if e[0] in ("w", "k", "room")])
            lines.append(f"    set: {{{target}: {_yaml_value(value)}}}")
            lines.append(f"    always: {d.pick(('true', 'false'))}")
    lines.append("contracts:")
    for leaf_id in sorted(used & {"Act1", "Act2", "Act3", "Move", "Check1", "Check2"}):
        lines.extend(_contract(d, leaf_id, world, guards, effects))
    return "\n".join(lines) + "\n"


def _contract(d: Draw, leaf_id: str, world: WorldShape, guards: tuple[str, ...],
              effects: tuple[tuple[str, str], ...]) -> list[str]:
    lines = [f"  {leaf_id}:"]
    if leaf_id == "Check1":
        lines += ["    kind: condition", f"    returns: {_yaml_value(d.pick(guards))}"]
        if d.boolean(0.2):
            lines.append(f"    requires: {_yaml_value(d.pick(guards))}")
        return lines
    if leaf_id == "Check2":
        lines.append("    kind: condition")
        if d.boolean(0.3):
            lines.append(f"    requires: {_yaml_value(d.pick(guards))}")
        return lines
    lines.append("    kind: action")
    if d.boolean(0.3):
        lines.append(f"    requires: {_yaml_value(d.pick(guards))}")
    if d.boolean(0.4):
        lines.append(f"    resources: [{d.pick(('arm', 'base', 'arm, base'))}]")
    running = d.pick(("false", "true", "range", "range", "range"))
    if running == "range":
        low = d.integer(0, 3)
        high = d.pick((None, low + d.integer(0, 3) if low else d.integer(1, 4), 30))
        bounds = [f"min_ticks: {low}"] + ([f"max_ticks: {max(high, low, 1)}"] if high is not None else [])
        lines.append(f"    running: {{{', '.join(bounds)}}}")
    else:
        lines.append(f"    running: {running}")
    lines.append("    outcomes:")
    for _ in range(d.integer(1, 3)):
        status = d.pick(("SUCCESS", "SUCCESS", "FAILURE"))
        when = d.pick((None, None, *guards))
        chosen: list[tuple[str, str]] = []
        for _ in range(d.integer(0, 2)):
            effect = d.pick(effects)
            if all(effect[0] != c[0] for c in chosen):
                chosen.append(effect)
        if leaf_id == "Move" and d.boolean(0.7):
            chosen = [c for c in chosen if c[0] != "room"] + [("room", "$to")]
        if when is None and not chosen:
            lines.append(f"      - {status}")
            continue
        lines.append(f"      - status: {status}")
        if when is not None:
            lines.append(f"        when: {_yaml_value(when)}")
        if chosen:
            lines.append("        effects: {" + ", ".join(f"{t}: {_yaml_value(v)}" for t, v in chosen) + "}")
    if d.boolean(0.3):
        target, value = d.pick(effects)
        lines.append(f"    on_halt: {{{target}: {_yaml_value(value)}}}")
    return lines


# --- properties -------------------------------------------------------------------------------

STATUSES = ("IDLE", "RUNNING", "SUCCESS", "FAILURE", "SKIPPED")


class FormulaBuilder:
    """Random boolean formulas over tick arithmetic, world, blackboard and node observables."""

    def __init__(self, draw: Draw, world: WorldShape, shape: TreeShape, division: bool = True) -> None:
        self.d = draw
        self.world = world
        self.shape = shape
        self.division = division  # the symbolic engines do not translate '/'

    def tick_atom(self) -> str:
        d = self.d
        a, b = d.integer(1, 9), d.integer(1, 6)
        atoms = (f"tick > {a} + {b}", f"tick >= {a} * {b}", f"tick - {a} == {b}", f"tick == {a} * {b}",
                 f"tick + k > {a + b}", f"n * 2 + tick >= {a * b}", f"tick < {a + b}", f"tick > {a + b}",
                 f"2 * tick == {2 * (a + b)}", f"tick - k * {b} > {a}", f"tick > n + {a}",
                 f"tick * tick > {a * b}", f"abs(tick - {a + b}) < 2", f"min(tick, {a}) == {a}",
                 f"max(tick, {a}) > {a + b}", f"k * tick < {a}")
        return d.pick(atoms + ((f"tick / 2 > {a}",) if self.division else ()))

    def node_atom(self) -> str:
        d = self.d
        name = d.pick(self.shape.names())
        atoms = (f"running({name})", f"ticked({name})", f"halted({name})", f"started({name})",
                 f"status({name}) == {d.pick(STATUSES)}")
        return d.pick(atoms + ((f"skipped({name})",) if "skipped" in OBSERVABLE_NAMES else ()))

    def atom(self) -> str:
        d = self.d
        family = d.pick(("state", "state", "node", "node", "node", "tick", "root"))
        if family == "tick":
            return self.tick_atom()
        if family == "node":
            return self.node_atom()
        if family == "root":
            return f"root == {d.pick(('SUCCESS', 'FAILURE', 'RUNNING'))}"
        return d.pick(_guards(self.world) + ("loc == east", f"room == {self.world.rooms[-1]}"))

    def formula(self, depth: int = 0) -> str:
        d = self.d
        shape = d.pick(("atom", "atom", "not", "and", "or")) if depth < 2 else "atom"
        if shape == "atom":
            return self.atom()
        if shape == "not":
            return f"!({self.formula(depth + 1)})"
        op = "&&" if shape == "and" else "||"
        return f"({self.formula(depth + 1)}) {op} ({self.formula(depth + 1)})"


def properties_yaml(d: Draw, world: WorldShape, shape: TreeShape, division: bool = True) -> str:
    f = FormulaBuilder(d, world, shape, division)
    lines = [f"contracts: [{CONTRACTS_FILE}]", "properties:"]
    for i in range(d.integer(4, 9)):
        kind = d.pick(("invariant", "never", "reachable", "eventually", "response", "precedence", "termination"))
        lines.append(f"  - name: p{i}_{kind}")
        if kind in ("invariant", "never", "reachable", "eventually"):
            lines.append(f"    {kind}: {_yaml_value(f.formula())}")
        elif kind == "response":
            within = f", within: {d.integer(0, 6)}" if d.boolean(0.5) else ""
            lines.append(f"    response: {{whenever: {_yaml_value(f.formula(1))}, "
                         f"eventually: {_yaml_value(f.formula(1))}{within}}}")
        elif kind == "precedence":
            lines.append(f"    precedence: {{no: {_yaml_value(f.formula(1))}, before: {_yaml_value(f.formula(1))}}}")
        else:
            lines.append(f"    termination: {{within: {d.integer(1, 25)}}}" if d.boolean(0.4) else
                         "    termination: true")
        if kind in ("eventually", "response", "termination") and d.boolean(0.3):
            actions = shape.actions()
            if actions and d.boolean():
                lines.append(f"    fairness: [{{eventually_succeeds: {d.pick(actions)}}}]")
            else:
                lines.append(f"    fairness: [{{infinitely_often: {_yaml_value(f.formula(1))}}}]")
    return "\n".join(lines) + "\n"


# --- the whole system -------------------------------------------------------------------------

TREE_NODES_MODEL = ("<TreeNodesModel>" + "".join(f'<Action ID="{a}"/>' for a in ("Act1", "Act2", "Act3", "Free"))
                    + '<Action ID="Move"><input_port name="to"/></Action>'
                    + "".join(f'<Condition ID="{c}"/>' for c in CONDITIONS) + "</TreeNodesModel>")


def generate(d: Draw, label: str = "", symbolic: bool | None = None, v3: bool = False) -> SystemFiles:
    """One random closed system (3 to 12 nodes); with ``symbolic`` (by default half of
    them) without the nodes (:data:`NOT_SYMBOLIC`) and without '/' in formulas, which the
    symbolic engines do not translate; with ``v3`` a BT.CPP 3 file, ticked as BT.CPP 3.8 does (tickRoot)."""
    world = WorldShape(d.integer(1, 3), d.pick((("hall", "lab"), ("hall", "lab", "dock"))))
    if symbolic is None:
        symbolic = d.boolean()
    builder = TreeBuilder(d, world, d.integer(3, 12), untranslated=not symbolic, v3=v3)
    body = builder.node(0)
    shape = builder.shape
    fmt = "" if v3 else ' BTCPP_format="4"'
    xml = (f'<root{fmt} main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree>'
           f'{"".join(shape.subtrees)}{TREE_NODES_MODEL}</root>\n')
    used = {leaf.leaf_id for leaf in shape.leaves}
    contracts = contracts_yaml(d, world, used)
    properties = properties_yaml(d, world, shape, division=not symbolic)
    period = d.pick((100, 100, 100, 50, 250))
    if v3:
        mode = TickMode.for_semantics(Semantics.BTCPP_3_8)  # tickRoot, 3.8's only way to tick
    else:
        mode = TickMode.EXACTLY if d.boolean(0.15) else TickMode.ONCE
    return SystemFiles(xml, contracts, properties, period, mode, label)


@st.composite
def systems(draw: st.DrawFn, symbolic: bool | None = None, v3: bool = False) -> SystemFiles:
    """Hypothesis strategy: random closed systems (``symbolic``, ``v3``: see :func:`generate`)."""
    return generate(HypothesisDraw(draw), symbolic=symbolic, v3=v3)
