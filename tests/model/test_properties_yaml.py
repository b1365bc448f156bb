"""Properties files: the mission's and the unsafe trees' properties, and every error's location."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.model.contracts import BoundModel
from carve.model.contracts_yaml import bind, load_contracts
from carve.model.expr import Call, Logical, to_source
from carve.model.ir import Tree
from carve.model.observables import observed_uid, resolve_node
from carve.model.properties import PropertyKind, PropertySet
from carve.model.properties_yaml import contract_paths, load_for_tree, load_properties
from carve.model.xml_loader import load_tree, load_tree_string

ROOT = Path(__file__).resolve().parents[2]
FETCH = ROOT / "trees" / "fetch_bottle.xml"
FETCH_PROPERTIES = ROOT / "properties" / "fetch_bottle.yaml"
UNSAFE = sorted((ROOT / "trees" / "unsafe").glob("*.xml"))


@pytest.fixture(scope="module")
def fetch() -> tuple[Tree, BoundModel]:
    tree = load_tree(FETCH)
    return tree, bind(tree, load_contracts(*contract_paths(FETCH_PROPERTIES)))


def write(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "p.yaml"
    path.write_text(f"contracts: [{FETCH_PROPERTIES.parent / 'fetch_bottle.contracts.yaml'}]\n"
                    + textwrap.dedent(body))
    return path


def load(tmp_path: Path, fetch: tuple[Tree, BoundModel], body: str) -> PropertySet:
    return load_properties(write(tmp_path, body), *fetch)


def error_of(tmp_path: Path, fetch: tuple[Tree, BoundModel], body: str) -> CarveError:
    with pytest.raises(CarveError) as caught:
        load(tmp_path, fetch, body)
    return caught.value


# --- the shipped files ---------------------------------------------------------------------------


def test_the_fetch_bottle_properties_load_with_every_kind(fetch: tuple[Tree, BoundModel]) -> None:
    props = load_properties(FETCH_PROPERTIES, *fetch)
    kinds = {p.name: p.kind for p in props.properties}
    assert kinds == {
        "base_still_while_grasping": PropertyKind.NEVER, "no_grasp_before_found": PropertyKind.PRECEDENCE,
        "gripper_and_flag_agree": PropertyKind.INVARIANT, "grasp_ends_soon": PropertyKind.RESPONSE,
        "held_or_help": PropertyKind.EVENTUALLY, "mission_can_succeed": PropertyKind.REACHABLE,
        "ends_within_46_ticks": PropertyKind.TERMINATION, "resource_exclusion": PropertyKind.RESOURCE_EXCLUSION,
        "contract_preconditions": PropertyKind.PRECONDITIONS,
    }
    assert props.contracts == ("fetch_bottle.contracts.yaml",)


def test_observables_name_their_node_by_uid_after_loading(fetch: tuple[Tree, BoundModel]) -> None:
    tree, _ = fetch
    props = {p.name: p for p in load_properties(FETCH_PROPERTIES, *fetch).properties}
    never = props["base_still_while_grasping"].formula
    assert never is not None and to_source(never) == "running(8) && (running(10) || running(11))"
    precedence = props["no_grasp_before_found"]
    assert precedence.trigger is not None and precedence.response is not None
    trigger = precedence.trigger
    assert isinstance(trigger, Logical) and isinstance(trigger.left, Call)
    assert tree.node(observed_uid(trigger.left)).name == "grasp_right"
    fairness = props["held_or_help"].fairness[0]
    assert fairness.kind == "eventually_succeeds" and fairness.leaf is not None
    assert tree.node(int(fairness.leaf)).name == "ask_help"
    assert props["ends_within_46_ticks"].within == 46 and props["grasp_ends_soon"].within == 14


@pytest.mark.parametrize("xml", UNSAFE, ids=[p.stem for p in UNSAFE])
def test_each_unsafe_tree_has_properties_that_load(xml: Path) -> None:
    tree = load_tree(xml)
    bound, props = load_for_tree(xml.with_suffix(".yaml"), tree)
    assert bound.assumed == ()
    assert {p.kind for p in props.properties} >= {PropertyKind.RESOURCE_EXCLUSION, PropertyKind.PRECONDITIONS}


def test_the_unsafe_trees_are_the_three_of_the_brief() -> None:
    assert [p.stem for p in UNSAFE] == ["grasp_before_find", "parallel_same_arm", "unbounded_retry"]
    retry = {p.name: p for p in load_for_tree(UNSAFE[2].with_suffix(".yaml"), load_tree(UNSAFE[2]))[1].properties}
    assert retry["bottle_eventually_held"].kind is PropertyKind.EVENTUALLY
    assert retry["bottle_eventually_held"].fairness == ()


# --- carve's own properties ----------------------------------------------------------------------


def test_carve_adds_resource_exclusion_and_preconditions_unless_listed(tmp_path: Path,
                                                                        fetch: tuple[Tree, BoundModel]) -> None:
    props = load(tmp_path, fetch, "properties:\n  - {name: arms, resource_exclusion: true}\n")
    assert [(p.name, p.kind) for p in props.properties] == [
        ("arms", PropertyKind.RESOURCE_EXCLUSION), ("contract_preconditions", PropertyKind.PRECONDITIONS)]


def test_a_reserved_name_for_another_kind_is_an_error(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - {name: resource_exclusion, never: help_asked}\n")
    assert "reserved" in error.message and error.location is not None and error.location.line == 3


def test_switching_carve_s_property_off_is_refused(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - {name: x, preconditions: false}\n")
    assert "checks nothing" in error.message


# --- formulas ---------------------------------------------------------------------------------------


def test_an_unknown_node_in_an_observable_names_the_closest_node(tmp_path: Path,
                                                                 fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: running(go_kitchn)\n")
    assert error.location is not None and (error.location.line, error.location.column) == (4, 20)
    assert error.found == "go_kitchn" and "did you mean 'go_kitchen'?" in str(error)


def test_an_unknown_variable_in_a_formula_lists_the_variables(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    eventually: bottle_hold || help_asked\n")
    assert error.location is not None and (error.location.line, error.location.column) == (4, 17)
    assert error.choices is not None and {"bottle_held", "root", "tick", "SUCCESS"} <= set(error.choices)
    assert "did you mean 'bottle_held'?" in str(error)


def test_a_formula_must_be_boolean(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    invariant: tick + 1\n")
    assert "must be a condition" in error.message and "double" in error.message


def test_root_compared_with_a_world_value_lists_the_statuses(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    reachable: root == kitchen\n")
    assert "'kitchen' is not a value of 'root'" in error.message
    assert error.choices == ("FAILURE", "IDLE", "RUNNING", "SKIPPED", "SUCCESS")


def test_a_status_compared_with_a_number_asks_for_a_status_name(tmp_path: Path,
                                                                fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: status(go_kitchen) == 3\n")
    assert "compared with a literal" in error.message and error.choices is not None


# --- carve's types: the formula is a bool, == compares values of one type ---------------------------


def located(error: CarveError) -> tuple[int, int]:
    assert error.location is not None
    return error.location.line, error.location.column


def test_a_bool_compared_with_an_int_is_refused_at_the_int(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    invariant: bottle_held == 3\n")
    assert error.message == "the variable 'bottle_held' (a bool) is compared with '3' (an int)"
    assert located(error) == (4, 31) and error.expected == "true, false or another condition"
    assert str(error).splitlines()[1:3] == ["        invariant: bottle_held == 3",
                                            "                                  ^"]


def test_arithmetic_on_a_bool_is_refused_at_the_bool(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: bottle_held + 1 > robot_at\n")
    assert error.message == "operator '+' needs numbers, found the variable 'bottle_held' (a bool)"
    assert located(error) == (4, 12)


def test_an_enum_compared_with_a_number_is_refused(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: tick + 1 > robot_at\n")
    assert error.message == ("'tick + 1' (an int) is compared with the variable 'robot_at' (an enum of home, "
                             "kitchen, table)")
    assert located(error) == (4, 23)


def test_an_enum_is_not_ordered(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: robot_at > home\n")
    assert error.message.startswith("operator '>' orders numbers, found the variable 'robot_at'")
    assert located(error) == (4, 12) and error.expected == "== or != to compare it"


def test_a_bool_is_not_ordered(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: help_asked >= false\n")
    assert error.message.startswith("operator '>=' orders numbers, found the variable 'help_asked' (a bool)")


@pytest.mark.parametrize(("formula", "message", "column"), [
    ("ticked(go_kitchen) == 1", "'ticked(go_kitchen)' (a bool) is compared with '1' (an int)", 38),
    ("status(go_kitchen) == bottle_held",
     "'status(go_kitchen)' (a status) is compared with the variable 'bottle_held' (a bool)", 38),
    ("tick == SUCCESS", "'tick' (an int) is compared with 'SUCCESS' (a status name)", 24),
    ("root == true", "'root' is compared with a literal; compare it with one of its names", 24),
    ("bottle_held == robot_at", "the variable 'bottle_held' (a bool) is compared with the variable 'robot_at' "
                                "(an enum of home, kitchen, table)", 31),
])
def test_observables_have_their_types(tmp_path: Path, fetch: tuple[Tree, BoundModel], formula: str, message: str,
                                      column: int) -> None:
    error = error_of(tmp_path, fetch, f"properties:\n  - name: p\n    reachable: {formula}\n")
    assert error.message == message and located(error) == (4, column)


def test_a_status_comparison_lists_the_status_names(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: status(go_kitchen) == help_asked\n")
    assert error.choices == ("FAILURE", "IDLE", "RUNNING", "SKIPPED", "SUCCESS")


def test_a_name_that_is_not_among_the_enum_s_values_lists_them(tmp_path: Path,
                                                                fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n"
                                      "    invariant: \"holding == (bottle_held ? right_arm : kitchen)\"\n")
    assert error.message.startswith("'kitchen' is not a value of the variable 'holding'")
    assert error.choices == ("left_arm", "nothing", "right_arm") and located(error) == (4, 55)


def test_the_branches_of_a_conditional_have_one_type(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    invariant: \"(help_asked ? 1 : home) == 1\"\n")
    assert error.message == "the branches of '?:' differ: '1' (an int) and 'home' (an enum value)"


@pytest.mark.parametrize(("body", "where"), [
    ("eventually: tick && bottle_held", "operator '&&' needs conditions on both sides, found 'tick' (an int)"),
    ("response: {whenever: help_asked == 1, eventually: bottle_held}", "is compared with '1' (an int)"),
    ("response: {whenever: help_asked, eventually: robot_at == 2}", "compared with a literal"),
    ("precedence: {no: bottle_held, before: \"!tick\"}", "operator '!' needs a condition, found 'tick' (an int)"),
    ("precedence: {no: root == 1, before: bottle_held}", "compared with a literal"),
    ("eventually: bottle_held\n    fairness: [{infinitely_often: status(go_kitchen) == help_asked}]",
     "'status(go_kitchen)' (a status) is compared with the variable 'help_asked' (a bool)"),
])
def test_every_formula_of_every_kind_is_typed(tmp_path: Path, fetch: tuple[Tree, BoundModel], body: str,
                                             where: str) -> None:
    error = error_of(tmp_path, fetch, f"properties:\n  - name: p\n    {body}\n")
    assert where in error.message and error.location is not None and error.location.line >= 4


def test_int_variables_and_tick_are_numbers(tmp_path: Path) -> None:
    tree = load_tree_string('<root BTCPP_format="4"><BehaviorTree ID="M"><Count name="count"/></BehaviorTree>'
                            '</root>', str(tmp_path / "t.xml"))
    (tmp_path / "c.yaml").write_text(textwrap.dedent("""\
        world:
          n: {type: int, min: 0, max: 3, initial: 0}
          done: {type: bool, initial: false}
        contracts:
          Count: {kind: action, running: false, outcomes: [{status: SUCCESS, effects: {n: "min(n + 1, 3)"}}]}
        """))
    bound = bind(tree, load_contracts(tmp_path / "c.yaml"))
    path = tmp_path / "p.yaml"
    path.write_text("contracts: [c.yaml]\nproperties:\n"
                    "  - {name: ok, invariant: \"n * 2 + tick >= min(n, 1) && (done ? n : 0) <= 3 && -n <= 0\"}\n")
    assert load_properties(path, tree, bound).properties[0].formula is not None
    path.write_text("contracts: [c.yaml]\nproperties:\n  - {name: p, invariant: n == done}\n")
    with pytest.raises(CarveError) as caught:
        load_properties(path, tree, bound)
    assert caught.value.message == "the variable 'n' (an int from 0 to 3) is compared with the variable 'done' (a bool)"
    assert caught.value.expected == "a number, an int variable or tick"


def test_an_observable_argument_must_be_a_name(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: running(8)\n")
    assert "must be names" in error.message


def test_an_alias_names_a_node_by_path_or_uid(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    props = load(tmp_path, fetch, """\
        nodes:
          drive: FetchBottle/fetch/go_kitchen
          help: 12
        properties:
          - name: p
            never: running(drive) && running(help)
        """)
    formula = props.properties[0].formula
    assert formula is not None and to_source(formula) == "running(8) && running(12)"


def test_an_alias_may_not_take_a_node_s_name(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "nodes:\n  ask_help: 8\nproperties: []\n")
    assert "is the name of a node" in error.message and error.location is not None and error.location.line == 3


def test_an_ambiguous_node_name_lists_the_paths(tmp_path: Path) -> None:
    tree = load_tree_string(textwrap.dedent("""\
        <root BTCPP_format="4">
          <BehaviorTree ID="T">
            <Sequence><GoTo target="kitchen"/><GoTo target="home"/></Sequence>
          </BehaviorTree>
        </root>
        """), str(tmp_path / "t.xml"))
    bound = bind(tree, load_contracts(ROOT / "carve" / "skills" / "contracts" / "seed.yaml"))
    with pytest.raises(CarveError) as caught:
        load_properties(write(tmp_path, "properties:\n  - {name: p, never: running(GoTo)}\n"), tree, bound)
    error = caught.value
    assert "shared by 2 nodes" in error.message and error.choices == ("T/GoTo[0]", "T/GoTo[1]")


def test_resolve_node_accepts_a_name_a_uid_and_a_path(fetch: tuple[Tree, BoundModel]) -> None:
    tree, _ = fetch
    assert resolve_node(tree, "go_kitchen") == resolve_node(tree, "8") == resolve_node(tree, "FetchBottle/fetch/go_kitchen")
    with pytest.raises(CarveError) as caught:
        resolve_node(tree, "99")
    assert caught.value.expected == "a uid from 1 to 12"


# --- the schema -----------------------------------------------------------------------------------------


def test_an_unknown_property_kind_suggests_the_closest(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    invarient: help_asked\n")
    assert error.location is not None and error.location.line == 4 and "did you mean 'invariant'?" in str(error)


def test_a_property_without_a_kind_lists_the_kinds(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    description: nothing\n")
    assert "says nothing to check" in error.message and "termination" in (error.expected or "")


def test_two_kinds_in_one_property_is_an_error(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: help_asked\n    invariant: true\n")
    assert "two kinds" in error.message and error.location is not None and error.location.line == 5


def test_two_properties_with_one_name_is_an_error(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - {name: p, never: help_asked}\n  - {name: p, never: false}\n")
    assert "two properties are named 'p'" in error.message and "p.yaml:3" in error.message


def test_response_and_precedence_read_their_parts(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    props = load(tmp_path, fetch, """\
        properties:
          - name: r
            response: {whenever: started(go_kitchen), eventually: "!running(go_kitchen)"}
          - name: q
            precedence: {no: bottle_held, before: started(grasp_left) || started(grasp_right)}
        """)
    response, precedence = props.properties[:2]
    assert response.trigger is not None and to_source(response.trigger) == "started(8)" and response.within is None
    assert precedence.response is not None and to_source(precedence.response) == "started(11) || started(10)"


def test_a_response_needs_both_parts(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    response: {whenever: help_asked}\n")
    assert "needs the key 'eventually'" in error.message


def test_termination_takes_true_or_a_bound(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    props = load(tmp_path, fetch, "properties:\n  - {name: a, termination: true}\n  - {name: b, termination: {}}\n")
    assert [p.within for p in props.properties[:2]] == [None, None]
    error = error_of(tmp_path, fetch, "properties:\n  - {name: a, termination: {within: 0}}\n")
    assert error.expected == "an integer >= 1" and error.found == "0"


def test_fairness_on_a_safety_property_is_an_error(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    never: help_asked\n"
                     "    fairness: [{eventually_succeeds: ask_help}]\n")
    assert "only to liveness" in error.message and error.location is not None and error.location.line == 5


def test_fairness_names_a_leaf(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    error = error_of(tmp_path, fetch, "properties:\n  - name: p\n    eventually: help_asked\n"
                     "    fairness: [{eventually_succeeds: fetch}]\n")
    assert "not a leaf" in error.message and error.choices is not None and "ask_help" in error.choices
    props = load(tmp_path, fetch, "properties:\n  - name: p\n    eventually: help_asked\n"
                 "    fairness: [{infinitely_often: '!running(go_kitchen)'}]\n")
    fairness = props.properties[0].fairness[0]
    assert fairness.formula is not None and to_source(fairness.formula) == "!running(8)"


def test_a_missing_contracts_file_is_an_error_at_its_line(tmp_path: Path, fetch: tuple[Tree, BoundModel]) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("contracts: [nowhere.yaml]\nproperties: []\n")
    with pytest.raises(CarveError) as caught:
        load_properties(path, *fetch)
    assert caught.value.location is not None and caught.value.location.line == 1
    assert "does not exist" in caught.value.message
