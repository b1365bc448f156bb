"""Finding servers by name: registry files, the name service, unknown names."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.skills.registry import (FileRegistry, NameServer, NameServiceRegistry, RegistryError, StaticRegistry,
                                   UnknownServer, open_registry, register, unregister, write_registry_file)
from carve.skills.transport import Address
from tests.skills.helpers import free_port


def test_a_registry_file_in_yaml_or_json_resolves_names(tmp_path: Path) -> None:
    yaml_file = tmp_path / "r.yaml"
    yaml_file.write_text('/navigation_module: 127.0.0.1:9001\n/blackboard: {host: robot.local, port: 9002}\n')
    json_file = tmp_path / "r.json"
    json_file.write_text('{"/navigation_module": "127.0.0.1:9001", "/blackboard": {"host": "robot.local", '
                         '"port": 9002}}')
    for path in (yaml_file, json_file):
        registry = FileRegistry(path)
        assert registry.resolve("/navigation_module") == Address("127.0.0.1", 9001)
        assert registry.resolve("/blackboard") == Address("robot.local", 9002)
        assert registry.names() == ("/blackboard", "/navigation_module")


def test_an_unknown_name_lists_the_known_names_and_suggests_the_closest() -> None:
    registry = StaticRegistry({"/navigation_module": Address("h", 1), "/blackboard": Address("h", 2)})
    with pytest.raises(UnknownServer) as error:
        registry.resolve("/navigaton_module")
    text = str(error.value)
    assert "no skill server is registered as '/navigaton_module'" in text
    assert "did you mean '/navigation_module'?" in text
    assert "valid choices: /blackboard, /navigation_module" in text


def test_an_empty_registry_says_so() -> None:
    with pytest.raises(UnknownServer, match=r"\(no server is registered\)"):
        StaticRegistry({}).resolve("/go")


@pytest.mark.parametrize("text, line, message", [
    ("/go: 127.0.0.1\n", 1, "the address of '/go' is not host:port"),
    ("/go: 127.0.0.1:1\n/walk: localhost:70000\n", 2, "the address of '/walk' is not host:port"),
    ("/go: {host: h}\n", 1, "the address of '/go' is not host:port"),
    ("/go: 127.0.0.1:1\n/go: 127.0.0.1:2\n", 2, "duplicate key '/go' (first at line 1)"),
    ("/go: [1\n", 2, "not valid YAML"),
    ("- /go\n", 1, "a registry file maps server names to addresses"),
])
def test_a_malformed_registry_file_is_reported_at_its_line(tmp_path: Path, text: str, line: int,
                                                           message: str) -> None:
    path = tmp_path / "r.yaml"
    path.write_text(text)
    with pytest.raises(CarveError) as error:
        FileRegistry(path)
    assert error.value.location is not None and error.value.location.line == line
    assert error.value.message.startswith(message)


def test_a_missing_registry_file_is_a_registry_error(tmp_path: Path) -> None:
    with pytest.raises(RegistryError, match="cannot read the registry file"):
        FileRegistry(tmp_path / "none.yaml")


def test_the_registry_file_is_read_again_when_it_changes(tmp_path: Path) -> None:
    path = tmp_path / "r.yaml"
    write_registry_file(path, {"/go": Address("127.0.0.1", 9001)}, "a header")
    registry = FileRegistry(path)
    assert registry.resolve("/go").port == 9001
    write_registry_file(path, {"/go": Address("127.0.0.1", 9005), "/walk": Address("127.0.0.1", 9006)})
    stamp = path.stat().st_mtime_ns + 1_000_000
    os.utime(path, ns=(stamp, stamp))  # a coarse file-system clock must still see a change
    assert registry.resolve("/go").port == 9005
    assert registry.names() == ("/go", "/walk")


def test_servers_register_with_the_name_service_and_clients_resolve_through_it() -> None:
    names = NameServer()
    service = names.serve(port=0)
    try:
        register(service.address, "/go", Address("127.0.0.1", 9001))
        register(service.address, "/walk", Address("127.0.0.1", 9002))
        registry = NameServiceRegistry(service.address)
        assert registry.resolve("/go") == Address("127.0.0.1", 9001)
        unregister(service.address, "/walk")
        assert registry.names() == ("/go",)
        with pytest.raises(UnknownServer, match="did you mean '/go'"):
            registry.resolve("/goo")
        with pytest.raises(RegistryError, match="refused register_server: a server name must not be empty"):
            register(service.address, "", Address("127.0.0.1", 1))
    finally:
        service.close()


def test_a_name_service_that_is_down_is_a_registry_error_naming_its_address() -> None:
    address = Address("127.0.0.1", free_port())
    with pytest.raises(RegistryError, match=f"the name service at {address} cannot be reached"):
        NameServiceRegistry(address, timeout_s=0.2).resolve("/go")


def test_open_registry_takes_a_registry_file_or_a_name_service_address(tmp_path: Path) -> None:
    path = tmp_path / "r.yaml"
    path.write_text("/go: 127.0.0.1:9001\n")
    assert isinstance(open_registry(path), FileRegistry)
    service = open_registry("127.0.0.1:10000")
    assert isinstance(service, NameServiceRegistry) and service.address == Address("127.0.0.1", 10000)
