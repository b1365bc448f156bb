"""Contracts files: the seed contracts, binding to trees, and every error's location."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.model.contracts import LeafKind
from carve.model.contracts_yaml import bind, load_contracts
from carve.model.expr import to_source
from carve.model.ir import Tree
from carve.model.world import Kind
from carve.model.xml_loader import load_tree, load_tree_string

ROOT = Path(__file__).resolve().parents[2]
SEED = ROOT / "carve" / "skills" / "contracts" / "seed.yaml"
FETCH = ROOT / "trees" / "fetch_bottle.xml"
MISSION = ROOT / "properties" / "fetch_bottle.contracts.yaml"

WORLD = """\
world:
  robot_at: {type: enum, values: [home, kitchen], initial: home}
  found: {type: bool, initial: false}
  battery: {type: int, min: 0, max: 3, initial: 3}
"""


def write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def error_of(path: Path) -> CarveError:
    with pytest.raises(CarveError) as caught:
        load_contracts(path)
    return caught.value


def contract(body: str) -> str:
    """A contracts file with WORLD and one GoTo contract whose body is ``body``."""
    return WORLD + "contracts:\n  GoTo:\n" + textwrap.indent(textwrap.dedent(body), "    ")


def line_of(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def tree(text: str, tmp_path: Path) -> Tree:
    return load_tree_string(textwrap.dedent(text), str(tmp_path / "t.xml"))


# --- the seed and the mission --------------------------------------------------------------


def test_the_seed_declares_the_fetch_world() -> None:
    contracts = load_contracts(SEED)
    world = {v.name: v for v in contracts.world.variables}
    assert world["robot_at"].domain.names == ("home", "kitchen", "table")
    assert world["holding"].domain.names == ("nothing", "right_arm", "left_arm")
    assert all(world[name].domain.kind is Kind.BOOL
               for name in ("path_blocked", "bottle_visible", "bottle_found", "bottle_held", "help_asked"))
    ids = {t.leaf_id for t in contracts.templates}
    assert ids == {"CheckCondition", "SetCondition", "ResetCondition", "FindObject", "GoTo", "Grasp", "Release",
                   "AskForHelp"}
    assert [u.name for u in contracts.world.updates] == ["people_move"]


def test_binding_fetch_bottle_gives_every_leaf_a_contract_and_assumes_none() -> None:
    fetch = load_tree(FETCH)
    bound = bind(fetch, load_contracts(MISSION))
    assert bound.assumed == ()
    assert sorted(uid for uid, _ in bound.contracts) == sorted(leaf.uid for leaf in fetch.leaves)


def test_ports_are_substituted_into_guards_effects_and_resources() -> None:
    fetch = load_tree(FETCH)
    bound = bind(fetch, load_contracts(MISSION))
    by_name = {fetch.node(uid).name: c for uid, c in bound.contracts}
    grasp = by_name["grasp_left"]
    assert grasp.resources == ("left_arm",)
    assert grasp.requires is not None and to_source(grasp.requires) == "robot_at == kitchen && bottle_found"
    success = grasp.outcomes[0]
    assert [(a.target, to_source(a.value)) for a in success.effects] == [("holding", "left_arm"),
                                                                         ("bottle_held", "true")]
    check = by_name["bottle_found"]
    assert check.kind is LeafKind.CONDITION and check.returns is not None and to_source(check.returns) == "bottle_found"
    go = by_name["go_kitchen"]
    assert (go.can_run, go.min_ticks, go.max_ticks) == (True, 1, 12)
    assert [to_source(a.value) for a in go.halt_effects] == ["any_of(robot_at, kitchen)"]
    assert by_name["mark_found"].can_run is False


def test_the_mission_file_overrides_initial_values_of_the_included_seed() -> None:
    world = {v.name: v for v in load_contracts(MISSION).world.variables}
    assert world["robot_at"].initial == ("home", "table")
    assert world["bottle_found"].initial == (False, True)
    assert world["holding"].initial == ("nothing",)


# --- includes ----------------------------------------------------------------------------------


def test_a_file_included_by_package_name_and_by_path_is_read_once(tmp_path: Path) -> None:
    path = write(tmp_path, f"include: ['carve:skills/contracts/seed.yaml', '{SEED}']\n")
    contracts = load_contracts(path)
    assert len(contracts.world.variables) == 7
    assert [Path(f).resolve() for f in contracts.files] == [SEED, path.resolve()]


def test_an_include_is_relative_to_the_including_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    write(tmp_path / "sub", WORLD, "world.yaml")
    contracts = load_contracts(write(tmp_path, "include: sub/world.yaml\n"))
    assert [v.name for v in contracts.world.variables] == ["robot_at", "found", "battery"]


def test_an_include_cycle_names_the_chain(tmp_path: Path) -> None:
    write(tmp_path, "include: [b.yaml]\n", "a.yaml")
    write(tmp_path, "include: [a.yaml]\n", "b.yaml")
    error = error_of(tmp_path / "a.yaml")
    assert "cycle" in error.message and "a.yaml -> " in error.message
    assert error.location is not None and error.location.file.endswith("b.yaml") and error.location.line == 1


def test_a_missing_include_suggests_the_files_next_to_it(tmp_path: Path) -> None:
    write(tmp_path, "world: {}\n", "common.yaml")
    error = error_of(write(tmp_path, "description: x\ninclude: [comon.yaml]\n"))
    assert error.location is not None and error.location.line == 2
    assert error.choices is not None and "common.yaml" in error.choices
    assert "did you mean 'common.yaml'?" in str(error)


def test_two_files_declaring_one_variable_is_an_error(tmp_path: Path) -> None:
    write(tmp_path, WORLD, "w.yaml")
    error = error_of(write(tmp_path, "include: [w.yaml]\nworld:\n  found: {type: bool, initial: true}\n"))
    assert "declared twice" in error.message and "w.yaml:3" in error.message
    assert error.location is not None and error.location.line == 3


# --- the schema ---------------------------------------------------------------------------------


def test_an_unknown_top_level_key_suggests_the_closest(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "contract: {}\n"))
    assert error.location is not None and (error.location.line, error.location.column) == (1, 1)
    assert error.found == "contract" and "did you mean 'contracts'?" in str(error)


def test_an_unknown_contract_key_lists_the_keys_of_an_action(tmp_path: Path) -> None:
    path = write(tmp_path, contract("kind: action\nrunning: false\nrequire: found\noutcomes: [SUCCESS]\n"))
    error = error_of(path)
    assert error.location is not None and error.location.line == line_of(path, "require:")
    assert error.choices is not None and "requires" in error.choices and "did you mean 'requires'?" in str(error)


def test_returns_on_an_action_says_it_is_for_conditions(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\nreturns: found\noutcomes: [SUCCESS]\n")))
    assert "does not apply to the contract of an action" in error.message
    assert error.choices is not None and "returns" not in error.choices


def test_an_unknown_kind_lists_action_and_condition(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: acton\n")))
    assert error.choices == ("action", "condition") and "did you mean 'action'?" in str(error)


def test_an_action_needs_running_and_outcomes(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\noutcomes: [SUCCESS]\n")))
    assert "needs the key 'running'" in error.message


def test_min_ticks_larger_than_max_ticks_is_an_error(tmp_path: Path) -> None:
    path = write(tmp_path, contract("kind: action\nrunning: {min_ticks: 4, max_ticks: 2}\noutcomes: [SUCCESS]\n"))
    error = error_of(path)
    assert "min_ticks is larger than max_ticks" in error.message
    assert error.location is not None and error.location.line == line_of(path, "min_ticks")
    assert error.expected == "min_ticks <= 2" and error.found == "4"


def test_a_wrong_value_type_says_what_was_expected_and_found(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: {max_ticks: many}\noutcomes: [SUCCESS]\n")))
    assert error.expected == "an integer" and error.found == "the text 'many'"


def test_an_outcome_status_must_be_success_or_failure(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\noutcomes: [SUCESS]\n")))
    assert error.choices == ("FAILURE", "SUCCESS") and "did you mean 'SUCCESS'?" in str(error)


def test_an_initial_value_outside_the_domain_lists_the_values(tmp_path: Path) -> None:
    path = write(tmp_path, "world:\n  robot_at: {type: enum, values: [home, kitchen], initial: garden}\n")
    error = error_of(path)
    assert error.location is not None and error.location.line == 2
    assert error.choices == ("home", "kitchen") and error.found == "the text 'garden'"


def test_an_int_variable_needs_min_and_max(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "world:\n  n: {type: int, min: 0, initial: 0}\n"))
    assert "needs 'max'" in error.message


def test_an_enum_value_may_not_be_a_reserved_name(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "world:\n  s: {type: enum, values: [SUCCESS, other], initial: other}\n"))
    assert "cannot be written in an expression" in error.message and error.found == "SUCCESS"


def test_a_duplicate_key_names_both_lines(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "world: {}\nworld: {}\n"))
    assert error.location is not None and error.location.line == 2 and "first at line 1" in error.message


def test_a_yaml_syntax_error_has_a_line_and_a_hint_to_quote(tmp_path: Path) -> None:
    path = write(tmp_path, contract("kind: action\nrunning: false\nrequires: found ? a : b\noutcomes: [SUCCESS]\n"))
    error = error_of(path)
    assert error.location is not None and error.location.line == line_of(path, "requires")
    assert "quote an expression" in error.message


def test_an_unquoted_expression_starting_with_a_bang_is_reported_as_a_yaml_tag(tmp_path: Path) -> None:
    path = write(tmp_path, contract("kind: action\nrunning: false\nrequires: !found\noutcomes: [SUCCESS]\n"))
    error = error_of(path)
    assert "as a tag" in error.message and error.location is not None
    assert error.location.line == line_of(path, "requires")


def test_a_contract_for_a_builtin_node_is_an_error(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, "contracts:\n  Script: {kind: action, running: false, outcomes: [SUCCESS]}\n"))
    assert "built-in node" in error.message and error.location is not None and error.location.line == 2


# --- expressions -----------------------------------------------------------------------------------


def test_an_unknown_variable_in_a_guard_names_the_closest_variable(tmp_path: Path) -> None:
    path = write(tmp_path, contract("""\
        kind: action
        running: false
        outcomes:
          - status: SUCCESS
            when: robot_at == home && fund
        """))
    error = error_of(path)
    assert error.message.startswith("unknown variable 'fund'")
    line = line_of(path, "when:")
    assert error.location is not None and error.location.line == line
    assert error.location.column == path.read_text().splitlines()[line - 1].index("fund") + 1
    assert error.choices is not None and {"robot_at", "found", "battery", "home"} <= set(error.choices)
    assert "did you mean 'found'?" in str(error)


def test_an_enum_compared_with_a_name_of_another_enum_lists_its_names(tmp_path: Path) -> None:
    text = WORLD + "  arm: {type: enum, values: [left, right], initial: left}\n" + \
        "contracts:\n  GoTo: {kind: action, running: false, requires: robot_at == left, outcomes: [SUCCESS]}\n"
    error = error_of(write(tmp_path, text))
    assert "'left' is not a value of 'robot_at'" in error.message
    assert error.choices == ("home", "kitchen")


def test_an_effect_assigning_an_int_outside_its_range_is_an_error(tmp_path: Path) -> None:
    path = write(tmp_path, contract("kind: action\nrunning: false\noutcomes:\n"
                                    "  - {status: SUCCESS, effects: {battery: 'any_of(0, 4)'}}\n"))
    error = error_of(path)
    assert "4 is outside the domain of 'battery'" in error.message and error.expected == "an integer from 0 to 3"
    assert error.location is not None and error.location.line == line_of(path, "battery: 'any_of")


def test_an_effect_assigning_an_enum_a_foreign_value_lists_its_names(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\noutcomes:\n"
                                              "  - {status: SUCCESS, effects: {robot_at: kitchn}}\n")))
    assert error.choices is not None and "did you mean 'kitchen'?" in str(error)


def test_an_effect_assigning_a_number_to_a_bool_is_a_type_error(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\noutcomes:\n"
                                              "  - {status: SUCCESS, effects: {found: battery}}\n")))
    assert "'found' is a bool" in error.message


def test_an_effect_on_an_unknown_variable_names_the_closest(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\noutcomes:\n"
                                              "  - {status: SUCCESS, effects: {batery: 1}}\n")))
    assert "'batery', which is not a variable" in error.message and "did you mean 'battery'?" in str(error)


def test_a_guard_must_be_boolean(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\nrequires: battery\n"
                                              "outcomes: [SUCCESS]\n")))
    assert "'requires' must be a condition" in error.message and "int [0, 3] variable 'battery'" in error.message


def test_any_of_is_only_allowed_as_a_whole_effect_value(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\nrequires: any_of(found, true)\n"
                                              "outcomes: [SUCCESS]\n")))
    assert "any_of" in error.message and "whole value of an effect" in error.message
    nested = error_of(write(tmp_path, contract("kind: action\nrunning: false\noutcomes:\n"
                                               "  - {status: SUCCESS, effects: {battery: '1 + any_of(1, 2)'}}\n")))
    assert "whole value of an effect" in nested.message


def test_an_unquoted_comma_in_a_flow_mapping_gets_a_hint_to_quote(tmp_path: Path) -> None:
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\noutcomes:\n"
                                              "  - {status: SUCCESS, effects: {battery: any_of(0, 1)}}\n")))
    assert error.found == "nothing" and "quote" in (error.expected or "")


def test_a_stray_dollar_is_an_error_at_its_column(tmp_path: Path) -> None:
    path = write(tmp_path, contract("kind: action\nrunning: false\nrequires: found && $ \n"
                                    "outcomes: [SUCCESS]\n"))
    error = error_of(path)
    line = line_of(path, "requires")
    assert error.location is not None and error.location.line == line
    assert error.location.column == path.read_text().splitlines()[line - 1].index("$") + 1


def test_a_template_is_checked_before_binding_except_for_substituted_names(tmp_path: Path) -> None:
    ok = write(tmp_path, contract("kind: action\nrunning: false\nrequires: ${target}_ready && found\n"
                                  "outcomes: [SUCCESS]\n"), "ok.yaml")
    load_contracts(ok)
    error = error_of(write(tmp_path, contract("kind: action\nrunning: false\nrequires: ${target}_ready && fond\n"
                                              "outcomes: [SUCCESS]\n")))
    assert error.found == "fond"


# --- environment --------------------------------------------------------------------------------


def test_environment_updates_keep_their_order_and_choices(tmp_path: Path) -> None:
    contracts = load_contracts(write(tmp_path, WORLD + textwrap.dedent("""\
        environment:
          - {name: drain, when: battery > 0, set: {battery: battery - 1}}
          - {name: lose, set: {found: 'any_of(true, false)'}, always: false}
        """)))
    first, second = contracts.world.updates
    assert (first.name, first.always, second.name, second.always) == ("drain", True, "lose", False)
    assert first.when is not None and to_source(first.when) == "battery > 0"
    assert to_source(second.assignments[0].value) == "any_of(true, false)"


def test_the_environment_can_only_set_world_variables(tmp_path: Path) -> None:
    path = write(tmp_path, WORLD + "blackboard:\n  n: {type: int, min: 0, max: 1, initial: 0}\n"
                 "environment:\n  - {name: e, set: {n: 1}}\n")
    error = error_of(path)
    assert "only set world variables" in error.message and error.choices == ("battery", "found", "robot_at")


# --- binding ----------------------------------------------------------------------------------------

GO_TREE = """\
<root BTCPP_format="4">
  <BehaviorTree ID="T">
    <Sequence>
      <GoTo name="go" target="{target_spec}"/>
      <Unknown name="mystery"/>
    </Sequence>
  </BehaviorTree>
</root>
"""


def go_tree(tmp_path: Path, target: str) -> Tree:
    return tree(GO_TREE.replace("{target_spec}", target), tmp_path)


def test_leaves_without_a_contract_are_assumed(tmp_path: Path) -> None:
    t = go_tree(tmp_path, "kitchen")
    contracts = load_contracts(write(tmp_path, contract("""\
        kind: action
        running: false
        outcomes: [{status: SUCCESS, effects: {robot_at: $target}}]
        """) + "  NeverUsed: {kind: condition}\n"))
    bound = bind(t, contracts)
    assert bound.assumed == (3,) and [uid for uid, _ in bound.contracts] == [2]


def test_a_port_the_leaf_does_not_set_is_an_error_at_the_yaml_line_naming_the_leaf(tmp_path: Path) -> None:
    path = write(tmp_path, contract("""\
        kind: action
        running: false
        outcomes: [{status: SUCCESS, effects: {robot_at: $place}}]
        """))
    with pytest.raises(CarveError) as caught:
        bind(go_tree(tmp_path, "kitchen"), load_contracts(path))
    error = caught.value
    assert error.location is not None and error.location.line == line_of(path, "$place")
    assert "port 'place'" in error.message and "leaf 'go'" in error.message and "t.xml:4" in error.message
    assert error.choices == ("target",) and error.found == "place"


def test_a_bound_value_outside_the_domain_points_at_the_written_reference(tmp_path: Path) -> None:
    path = write(tmp_path, contract("""\
        kind: action
        running: false
        outcomes: [{status: SUCCESS, effects: {robot_at: $target}}]
        """))
    with pytest.raises(CarveError) as caught:
        bind(go_tree(tmp_path, "garden"), load_contracts(path))
    error = caught.value
    line = line_of(path, "$target")
    assert error.location is not None and error.location.line == line
    assert error.location.column == path.read_text().splitlines()[line - 1].index("$target") + 1
    assert "unknown variable 'garden'" in error.message and "leaf 'go'" in error.message


def test_a_blackboard_port_substitutes_the_entry_name(tmp_path: Path) -> None:
    path = write(tmp_path, WORLD + "blackboard:\n  dest: {type: enum, values: [kitchen], initial: kitchen}\n"
                 + "contracts:\n  GoTo: {kind: action, running: false, "
                 "outcomes: [{status: SUCCESS, effects: {robot_at: $target}}]}\n")
    bound = bind(go_tree(tmp_path, "{dest}"), load_contracts(path))
    go = bound.contract(2)
    assert go is not None and to_source(go.outcomes[0].effects[0].value) == "dest"
    assert any(v.name == "dest" and v.blackboard for v in bound.world.variables)


def test_a_blackboard_port_inside_a_longer_name_is_an_error(tmp_path: Path) -> None:
    path = write(tmp_path, WORLD + "blackboard:\n  dest: {type: bool, initial: true}\n"
                 + "contracts:\n  GoTo: {kind: action, running: false, requires: '${target}_ok', "
                 "outcomes: [SUCCESS]}\n")
    with pytest.raises(CarveError) as caught:
        bind(go_tree(tmp_path, "{dest}"), load_contracts(path))
    assert "only a literal fits" in caught.value.message


def test_blackboard_entries_are_inferred_from_scripts_and_set_blackboard(tmp_path: Path) -> None:
    t = tree("""\
        <root BTCPP_format="4">
          <BehaviorTree ID="T">
            <Sequence>
              <Script code="tries := 0; done := false"/>
              <SetBlackboard value="2" output_key="tries"/>
              <SetBlackboard value="kitchen" output_key="{place}"/>
              <Script code="mode := 'fast'" _skipIf="done"/>
              <ScriptCondition code="tries &lt; 2 &amp;&amp; place == 'kitchen' &amp;&amp; mode == 'fast'"/>
            </Sequence>
          </BehaviorTree>
        </root>
        """, tmp_path)
    bound = bind(t, load_contracts(write(tmp_path, WORLD)))
    inferred = {v.name: v for v in bound.world.variables if v.blackboard}
    assert str(inferred["tries"].domain) == "int [0, 2]" and inferred["tries"].initial == (0, 1, 2)
    assert inferred["done"].domain.kind is Kind.BOOL
    assert inferred["place"].domain.names == ("kitchen",) and inferred["mode"].domain.names == ("fast",)


def test_uninferable_blackboard_entries_are_listed_with_their_xml_lines(tmp_path: Path) -> None:
    t = tree("""\
        <root BTCPP_format="4">
          <BehaviorTree ID="T">
            <Sequence>
              <Script code="n := 0"/>
              <Script code="n += 1"/>
              <GoTo target="{dest}"/>
            </Sequence>
          </BehaviorTree>
        </root>
        """, tmp_path)
    with pytest.raises(CarveError) as caught:
        bind(t, load_contracts(write(tmp_path, WORLD)))
    error = caught.value
    assert "'n' (" in error.message and "t.xml:4" in error.message and "t.xml:5" in error.message
    assert "'dest' (" in error.message and "t.xml:6" in error.message
    assert error.location is not None and error.location.line == 4 and "blackboard:" in (error.expected or "")


def test_a_tree_entry_named_like_a_world_variable_is_an_error(tmp_path: Path) -> None:
    t = tree("""\
        <root BTCPP_format="4">
          <BehaviorTree ID="T"><Script code="found := true"/></BehaviorTree>
        </root>
        """, tmp_path)
    with pytest.raises(CarveError) as caught:
        bind(t, load_contracts(write(tmp_path, WORLD)))
    assert "name of a world variable" in caught.value.message and caught.value.location is not None
    assert caught.value.location.line == 2


def test_a_contract_kind_other_than_the_tree_model_says_is_an_error(tmp_path: Path) -> None:
    t = tree("""\
        <root BTCPP_format="4">
          <BehaviorTree ID="T"><Probe/></BehaviorTree>
          <TreeNodesModel><Condition ID="Probe"/></TreeNodesModel>
        </root>
        """, tmp_path)
    path = write(tmp_path, WORLD + "contracts:\n  Probe: {kind: action, running: false, outcomes: [SUCCESS]}\n")
    with pytest.raises(CarveError) as caught:
        bind(t, load_contracts(path))
    assert caught.value.expected == "kind: condition" and caught.value.location is not None
    assert caught.value.location.line == line_of(path, "Probe:")
