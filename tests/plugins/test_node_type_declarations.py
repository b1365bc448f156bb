"""A NodeType is checked where the plugin declares it: each mistake is an error at that
line saying what was expected; a good one is the loader's spec."""

from __future__ import annotations

import inspect
from typing import Any

import pytest

from carve.errors import CarveError
from carve.model.ir import Category, PortModel
from carve.model.node_spec import UNBOUNDED
from carve.plugins import DecoratorRunner, NodeType, Port, Runner, SUCCESS, inout_port, input_port, output_port


class Ticks(Runner):
    __slots__ = ()

    def tick(self) -> int:
        return SUCCESS


class DecoratorTicks(DecoratorRunner):
    __slots__ = ()

    def tick(self) -> int:
        return self.child.execute()


class NoTick(Runner):
    __slots__ = ()


class ReadsClockOnly(Ticks):
    reads_clock = True
    __slots__ = ()


def _refused(**fields: Any) -> CarveError:
    declared: dict[str, Any] = {"id": "Mine", "category": "control", "runner": Ticks} | fields
    line = inspect.currentframe().f_lineno + 2  # type: ignore[union-attr]
    with pytest.raises(CarveError) as caught:
        NodeType(**declared)
    assert caught.value.location is not None
    assert (caught.value.location.file, caught.value.location.line) == (__file__, line)
    return caught.value


def test_a_good_declaration_is_the_loaders_spec_with_its_ports_and_children() -> None:
    node = NodeType(id="Mine", category="control", runner=Ticks, children=(2, None), description="mine",
                    ports=[input_port("speed", "1.0", "how fast", type="double"), output_port("done"),
                           inout_port("entry", required=True)])
    spec = node.spec()
    assert (spec.id, spec.category, spec.min_children, spec.max_children) == ("Mine", Category.CONTROL, 2, UNBOUNDED)
    assert spec.ports == (PortModel("speed", "input", "double", "1.0", "how fast"), PortModel("done", "output"),
                          PortModel("entry", "inout"))
    assert spec.required == ("entry",) and spec.description == "mine"


def test_a_decorator_has_one_child_and_a_control_node_at_least_one_by_default() -> None:
    assert NodeType(id="D", category="decorator", runner=DecoratorTicks).spec().arity_text() == "exactly 1 child"
    assert NodeType(id="C", category="control", runner=Ticks).spec().arity_text() == "at least 1 child"


def test_a_leaf_category_says_where_leaves_come_from() -> None:
    error = _refused(category="action")
    assert "a plugin adds control nodes and decorators, not leaves" in error.message
    assert "<TreeNodesModel>" in str(error.expected) and "--nodes" in str(error.expected)


def test_an_unknown_category_lists_the_categories() -> None:
    assert _refused(category="Control").choices == ("control", "decorator")


def test_an_id_that_is_not_an_xml_name_is_refused() -> None:
    assert "its id is not a node ID" in _refused(id="my node").message


def test_a_runner_that_is_not_a_runner_class_is_refused() -> None:
    assert "its runner is not a class that extends Runner" in _refused(runner=lambda *args: None).message


def test_a_decorators_runner_extends_decorator_runner() -> None:
    error = _refused(category="decorator", runner=Ticks)
    assert "extends DecoratorRunner" in error.message and error.expected == "a subclass of carve.plugins.DecoratorRunner"


def test_a_control_nodes_runner_does_not_extend_decorator_runner() -> None:
    assert "a control node's runner extends DecoratorRunner" in _refused(runner=DecoratorTicks).message


def test_a_runner_without_tick_is_refused() -> None:
    assert "its runner NoTick does not define tick()" in _refused(runner=NoTick).message


def test_a_runner_that_reads_the_clock_defines_shift_clock() -> None:
    assert "reads the clock but does not define shift_clock()" in _refused(runner=ReadsClockOnly).message


@pytest.mark.parametrize("children", [(0, 2), (3, 2), (1,), "many"])
def test_children_are_a_range_of_at_least_one(children: Any) -> None:
    assert "its children are not a range of counts" in _refused(children=children).message


def test_a_decorator_cannot_take_more_children() -> None:
    assert "a decorator has exactly one child" in _refused(category="decorator", runner=DecoratorTicks,
                                                           children=(1, 2)).message


@pytest.mark.parametrize(("ports", "said"), [
    ([Port("1st")], "a port's name is not one BT.CPP allows"),
    ([Port("name")], "a port's name is not one BT.CPP allows"),
    ([input_port("a"), output_port("a")], "the port 'a' is declared twice"),
    ([Port("a", direction="in")], "the port 'a' has no direction"),
    ([Port("a", default=3)], "the default of the port 'a' is not text"),  # type: ignore[arg-type]
    ([input_port("a", "1", required=True)], "the port 'a' is required and has a default"),
    (["speed"], "a port is not a Port"),
])
def test_each_bad_port_says_what_is_wrong(ports: list[Any], said: str) -> None:
    assert said in _refused(ports=ports).message
