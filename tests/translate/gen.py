"""Random trees over every supported node type, with random contracts, world and environment.

The trees use a fixed world: root-blackboard entries ``b1 b2`` (bool), ``n`` (int 0..3),
``loc`` (enum a, b, c) that tree scripts read and write, and world variables ``w``
(bool), ``k`` (int 0..2), ``room`` (enum hall, lab) that contracts and the environment
change. Scripts stay inside the domains unless ``errors`` is set.

With ``v3`` the trees are BT.CPP 3 files (no ``BTCPP_format``, ticked with BT.CPP 3.8's
semantics): only the node types 3.8 has (SequenceStar, BlackboardCheckBool, Parallel's
thresholds, SubTree with ``__shared_blackboard``), and no scripts.

With ``nav2`` (BT.CPP 4 trees only) the root and about half of the other inner nodes
are Nav2's: PipelineSequence, RecoveryNode (``number_of_retries`` 0..2 or the default),
RoundRobin, RateController (``hz`` a literal), SingleTrigger, GoalUpdatedController and
GoalUpdater; nodes get scripts twice as often. Their world also has the root entry
``goal`` (enum a, b, c, as ``loc``), which the environment may change every tick, and,
in half of the cases, ``goal_update`` (the same), set by the environment too, that
GoalUpdater then passes on instead of its input.
"""

from __future__ import annotations

from dataclasses import dataclass

from hypothesis import strategies as st

from carve.model.contracts import BoundModel, Contract, LeafKind
from carve.model.ir import Tree
from carve.model.world import EnvironmentUpdate, Variable
from carve.model.xml_loader import load_tree_string
from tests.check import bind, boolean, contract, enum, integer, update

CONDITIONS = ("b1", "!b2", "n < 2", "n == 3 || b1", "loc == 'a'", "b1 && n != 1", "loc != 'c' && !b1")
ASSIGNMENTS = ("b1 := !b1", "n := n < 3 ? n + 1 : 0", "b2 := n > 1", "loc := 'b'", "loc := b1 ? 'c' : 'a'",
               "n := 0; b2 := true", "b2 := !b2")
BAD_ASSIGNMENTS = ("n := n + 1",)
GUARDS = ("w", "!w", "k > 0", "room == 'lab'", "b1", "k == 2 || w")
EFFECTS = (("w", "true"), ("w", "!w"), ("k", "any_of(0, 1, 2)"), ("k", "k > 0 ? k - 1 : 2"), ("room", "'lab'"),
           ("room", "any_of('hall', 'lab')"), ("b2", "true"), ("n", "any_of(0, 3)"))
SEQUENCES = ("Sequence", "SequenceWithMemory", "AsyncSequence", "Fallback", "AsyncFallback", "ReactiveSequence",
             "ReactiveFallback")
DECORATORS = ("Inverter", "ForceSuccess", "ForceFailure", "KeepRunningUntilFailure")
SEQUENCES_V3 = ("Sequence", "SequenceStar", "Fallback", "ReactiveSequence", "ReactiveFallback")
NAV2_CONTROLS = ("PipelineSequence", "RecoveryNode", "RoundRobin")
NAV2_DECORATORS = ("RateController", "SingleTrigger", "GoalUpdatedController", "GoalUpdater")
#: RateController's rates at the default period of 100 ms: 1, 2 and 4 ticks (10 Hz is
#: the default), never (0 Hz), every tick (a negative rate).
RATES = ("", ' hz="5"', ' hz="3"', ' hz="0"', ' hz="-1"')
#: GoalUpdater's (input_goal, output_goal).
GOAL_PORTS = (("{goal}", "{goal}"), ("{goal}", "{loc}"), ("{loc}", "{goal}"))


def world_variables(goals: bool = False, topic: bool = False) -> list[Variable]:
    """The fixed world; with ``goals`` the entry ``goal``, with ``topic`` also ``goal_update``."""
    return [boolean("b1", False, True, blackboard=True), boolean("b2", blackboard=True),
            integer("n", 0, 3, 0, 2, blackboard=True), _board_enum("loc", ["a", "b", "c"]),
            boolean("w"), integer("k", 0, 2), enum("room", ["hall", "lab"])] + (
        [_board_enum("goal", ["a", "b", "c"])] if goals else []) + (
        [_board_enum("goal_update", ["a", "b", "c"])] if topic else [])


def goal_updates(topic: bool) -> list[EnvironmentUpdate]:
    """A new goal may come at every tick (and a newer one on the topic)."""
    return [update("new_goal", None, [("goal", "any_of('a', 'b')")], always=False)] + (
        [update("topic", None, [("goal_update", "any_of('b', 'c')")], always=False)] if topic else [])


def _board_enum(name: str, names: list[str]) -> Variable:
    variable = enum(name, names)
    return Variable(variable.name, variable.domain, variable.initial, variable.location, True)


@dataclass
class Case:
    tree: Tree
    bound: BoundModel
    xml: str

    def __repr__(self) -> str:
        return f"Case({self.xml!r}, contracts={[(u, c.leaf_id) for u, c in self.bound.contracts]})"


@st.composite
def cases(draw: st.DrawFn, max_leaves: int = 6, errors: bool = False, timers: bool = True,
          contracts: bool = True, environment: bool = True, scripts: bool = True, v3: bool = False,
          nav2: bool = False) -> Case:
    leaves: list[tuple[str, str]] = []  # (name, "action" | "condition")
    subtrees: list[str] = []

    def script_attrs() -> str:
        # Nav2's nodes pass SKIPPED on in their own ways: more pre-conditions to skip children
        if v3 or not scripts or draw(st.integers(0, 1 if nav2 else 3)) > 0:
            return ""
        attrs = []
        for attribute in draw(st.lists(st.sampled_from(["_skipIf", "_successIf", "_failureIf", "_while",
                                                         "_onSuccess", "_onFailure", "_post", "_onHalted"]),
                                       max_size=2, unique=True)):
            pool = CONDITIONS if attribute in ("_skipIf", "_successIf", "_failureIf", "_while") else (
                ASSIGNMENTS + (BAD_ASSIGNMENTS if errors else ()))
            attrs.append(f' {attribute}="{_xml(draw(st.sampled_from(pool)))}"')
        return "".join(attrs)

    def leaf() -> str:
        kind = draw(st.sampled_from(["action", "action", "action", "condition", "builtin"]))
        name = f"L{len(leaves) + 1}"
        if kind == "builtin":
            builtin = draw(st.sampled_from(["AlwaysSuccess", "AlwaysFailure"] if v3 else
                                           ["AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition"]
                                           + (["Sleep"] if timers else [])))
            leaves.append((name, "builtin"))
            if builtin == "Script":
                code = draw(st.sampled_from(ASSIGNMENTS + (BAD_ASSIGNMENTS if errors else ())))
                return f'<Script name="{name}" code="{_xml(code)}"{script_attrs()}/>'
            if builtin == "ScriptCondition":
                return f'<ScriptCondition name="{name}" code="{_xml(draw(st.sampled_from(CONDITIONS)))}"/>'
            if builtin == "Sleep":
                return f'<Sleep name="{name}" msec="{draw(st.sampled_from([0, 100, 200]))}"/>'
            return f'<{builtin} name="{name}"{script_attrs()}/>'
        leaves.append((name, kind))
        if kind == "condition":
            return f'<Condition ID="Check" name="{name}"{script_attrs()}/>'
        return f'<Act name="{name}"{script_attrs()}/>'

    def node(depth: int) -> str:
        if depth >= 3 or len(leaves) >= max_leaves or (depth > 0 and draw(st.integers(0, 3)) == 0):
            return leaf()
        if nav2 and not v3 and (depth == 0 or draw(st.booleans())):
            kind = draw(st.sampled_from(NAV2_CONTROLS + NAV2_DECORATORS))
        elif v3:
            kind = draw(st.sampled_from(SEQUENCES_V3 + DECORATORS + (
                "Parallel", "IfThenElse", "WhileDoElse", "Switch2", "Repeat", "RetryUntilSuccessful",
                "BlackboardCheckBool", "SubTree") + (("Timeout", "Delay") if timers else ())))
        else:
            kind = draw(st.sampled_from(SEQUENCES + DECORATORS + (
                "Parallel", "ParallelAll", "IfThenElse", "WhileDoElse", "Switch2", "TryCatch", "Repeat",
                "RetryUntilSuccessful", "RunOnce", "Precondition", "SubTree") + (("Timeout", "Delay") if timers else ())))
        attrs = script_attrs()
        if kind in SEQUENCES or kind in SEQUENCES_V3 or kind in ("PipelineSequence", "RoundRobin"):
            body = "".join(node(depth + 1) for _ in range(draw(st.integers(1, 3))))
            return f"<{kind}{attrs}>{body}</{kind}>"
        if kind == "RecoveryNode":
            retries = draw(st.sampled_from(["", ' number_of_retries="0"', ' number_of_retries="1"',
                                            ' number_of_retries="2"']))
            body = node(depth + 1) + node(depth + 1)
            return f"<RecoveryNode{retries}{attrs}>{body}</RecoveryNode>"
        if kind == "RateController":
            return f"<RateController{draw(st.sampled_from(RATES))}{attrs}>{node(depth + 1)}</RateController>"
        if kind == "GoalUpdater":
            source, target = draw(st.sampled_from(GOAL_PORTS))
            return (f'<GoalUpdater input_goal="{source}" output_goal="{target}"{attrs}>{node(depth + 1)}'
                    "</GoalUpdater>")
        if kind in ("Parallel", "ParallelAll"):
            count = draw(st.integers(1, 3))
            body = "".join(node(depth + 1) for _ in range(count))
            if kind == "Parallel":
                success = draw(st.sampled_from([-1] + list(range(1, count + 1))))
                failure = draw(st.sampled_from([-1] + list(range(1, count + 1))))
                ports = ("success_threshold", "failure_threshold") if v3 else ("success_count", "failure_count")
                return f'<Parallel {ports[0]}="{success}" {ports[1]}="{failure}"{attrs}>{body}</Parallel>'
            failures = draw(st.sampled_from([-1] + list(range(1, count + 1))))
            return f'<ParallelAll max_failures="{failures}"{attrs}>{body}</ParallelAll>'
        if kind in ("IfThenElse", "WhileDoElse"):
            branches = 2 if v3 and kind == "WhileDoElse" else draw(st.integers(1, 2))  # 3.8 needs both
            body = leaf() + "".join(node(depth + 1) for _ in range(branches))
            return f"<{kind}{attrs}>{body}</{kind}>"
        if kind == "Switch2":
            variable = draw(st.sampled_from(['{n}" case_1="1" case_2="3', '{loc}" case_1="a" case_2="c']))
            body = "".join(node(depth + 1) for _ in range(3))
            return f'<Switch2 variable="{variable}"{attrs}>{body}</Switch2>'
        if kind == "TryCatch":
            body = "".join(node(depth + 1) for _ in range(draw(st.integers(2, 3))))
            catch = draw(st.sampled_from(["", ' catch_on_halt="true"']))
            return f"<TryCatch{catch}{attrs}>{body}</TryCatch>"
        if kind in ("Repeat", "RetryUntilSuccessful"):
            port = "num_cycles" if kind == "Repeat" else "num_attempts"
            return f'<{kind} {port}="{draw(st.sampled_from([-1, 0, 1, 2, 3]))}"{attrs}>{node(depth + 1)}</{kind}>'
        if kind == "BlackboardCheckBool":
            value = draw(st.sampled_from(["true", "false"]))
            mismatch = draw(st.sampled_from(["FAILURE", "SUCCESS", "RUNNING"]))
            return (f'<BlackboardCheckBool value_A="{{b1}}" value_B="{value}" return_on_mismatch="{mismatch}">'
                    f'{node(depth + 1)}</BlackboardCheckBool>')
        if kind == "RunOnce":
            return f'<RunOnce then_skip="{draw(st.sampled_from(["true", "false"]))}"{attrs}>{node(depth + 1)}</RunOnce>'
        if kind == "Precondition":
            condition = _xml(draw(st.sampled_from(CONDITIONS)))
            otherwise = draw(st.sampled_from(["FAILURE", "SUCCESS", "SKIPPED", "RUNNING"]))
            return f'<Precondition if="{condition}" else="{otherwise}"{attrs}>{node(depth + 1)}</Precondition>'
        if kind == "Timeout":
            return f'<Timeout msec="{draw(st.sampled_from([0, 100, 150, 300]))}"{attrs}>{node(depth + 1)}</Timeout>'
        if kind == "Delay":
            msec = draw(st.sampled_from([0, 100, 250]))
            return f'<Delay delay_msec="{msec}"{attrs}>{node(depth + 1)}</Delay>'
        if kind == "SubTree":
            sub_id = f"Sub{len(subtrees) + 1}"
            subtrees.append("")
            index = len(subtrees) - 1
            body = node(depth + 1)
            subtrees[index] = f'<BehaviorTree ID="{sub_id}">{body}</BehaviorTree>'
            # a v3 SubTree remaps internal="external" without braces (SubTreePlus takes "{key}")
            # (Nav2's: the goal too, which GoalUpdater may write)
            remap = draw(st.sampled_from(['__shared_blackboard="true"', 'b1="b1" b2="b2" n="n" loc="loc"']
                                         if v3 else ['_autoremap="true"', 'b1="{b1}" b2="{b2}" n="{n}" loc="{loc}"'
                                                     + (' goal="{goal}"' if nav2 else '')]))
            return f'<SubTree ID="{sub_id}" {remap}/>'
        return f"<{kind}{attrs}>{node(depth + 1)}</{kind}>"

    body = node(0)
    fmt = "" if v3 else ' BTCPP_format="4"'
    xml = (f'<root{fmt} main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree>'
           f'{"".join(subtrees)}</root>')
    tree = load_tree_string(xml)
    chosen: dict[str, Contract] = {}
    if contracts:
        for name, kind in leaves:
            if kind == "builtin" or draw(st.integers(0, 3)) == 0:
                continue
            chosen[name] = draw(contract_for(name, kind))
    updates: list[EnvironmentUpdate] = []
    if environment:
        for i in range(draw(st.integers(0, 2))):
            when = draw(st.sampled_from([None, "w", "k < 2", "!b1"]))
            effect = draw(st.sampled_from([("w", "!w"), ("k", "any_of(0, 2)"), ("room", "'hall'"), ("b1", "true")]))
            updates.append(update(f"u{i}", when, [effect], always=draw(st.booleans())))
    topic = nav2 and draw(st.booleans())
    if nav2:
        updates += goal_updates(topic)
    bound = bind(tree, chosen, world_variables(goals=nav2, topic=topic), updates)
    return Case(tree, bound, xml)


@st.composite
def contract_for(draw: st.DrawFn, name: str, kind: str) -> Contract:
    if kind == "condition" and draw(st.booleans()):
        returns = draw(st.sampled_from([None, *GUARDS]))
        return contract(name, kind=LeafKind.CONDITION, returns=returns, outcomes=(),
                        requires=draw(st.sampled_from([None, "w", "k < 2"])))
    outcomes = []
    for _ in range(draw(st.integers(0 if kind == "action" else 1, 2))):
        status = draw(st.sampled_from(["SUCCESS", "FAILURE"]))
        when = draw(st.sampled_from([None, None, *GUARDS]))
        effects = draw(st.lists(st.sampled_from(EFFECTS), max_size=2))
        outcomes.append((status, when, effects))
    max_ticks = draw(st.sampled_from([None, 1, 2, 3]))
    return contract(name, kind=LeafKind.ACTION if kind == "action" else LeafKind.CONDITION,
                    resources=draw(st.sampled_from([(), ("arm",), ("arm", "base")])),
                    can_run=draw(st.booleans()), min_ticks=draw(st.integers(0, 2)), max_ticks=max_ticks,
                    requires=draw(st.sampled_from([None, None, "w", "!b2", "room == 'hall'"])), outcomes=outcomes,
                    halt_effects=draw(st.lists(st.sampled_from(EFFECTS), max_size=1)))


def _xml(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
