"""The Thrift interface as shipped in the package."""

from __future__ import annotations

import importlib.resources

from carve.runtime.status import Status
from carve.skills.interface import FROM_WIRE, Action, thrift, wire_name


def test_the_interface_is_loaded_from_the_package_resources() -> None:
    resource = importlib.resources.files("carve.skills").joinpath("bt_request.thrift")
    assert resource.is_file() and "service BT_request" in resource.read_text()
    assert thrift.__name__ == "bt_request_thrift"


def test_the_seed_interface_numbers_and_fields_are_kept() -> None:
    assert [thrift.ReturnStatus._VALUES_TO_NAMES[i] for i in range(6)] == [
        "BT_IDLE", "BT_RUNNING", "BT_SUCCESS", "BT_FAILURE", "BT_HALTED", "BT_ERROR"]
    assert [spec[1] for _, spec in sorted(thrift.ActionID.thrift_spec.items())] == ["target", "resources", "action_ID"]
    assert FROM_WIRE == {1: Status.RUNNING, 2: Status.SUCCESS, 3: Status.FAILURE}
    assert wire_name(4) == "BT_HALTED" and wire_name(42) == "42 (not a ReturnStatus)"
    assert Action.of(thrift.ActionID(target="bottle")) == Action("bottle", "", 0)


def test_every_method_of_every_service_declares_skill_error() -> None:
    for service in (thrift.BT_request, thrift.BlackBoardWrapper, thrift.NameService):
        for method in service.thrift_services:
            result = getattr(service, method + "_result")
            declared = [spec for key, spec in result.thrift_spec.items() if spec[1] != "success"]
            assert [(spec[1], spec[2]) for spec in declared] == [("error", thrift.SkillError)], method
