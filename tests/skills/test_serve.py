"""``carve skills serve``: its configuration, its processes, and stopping them."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.runtime.status import Status
from carve.skills.client import RemoteLeaves
from carve.skills.registry import FileRegistry, open_registry
from carve.skills.serve import Serving, load_config
from tests.skills.helpers import Context, leaf

GOOD = """\
nameserver: 0
registry: out/registry.yaml
blackboard:
  ini: board.ini
servers:
  - name: /go
    class: tests.skills.example_skills:GoTo
  - name: /walk
    class: tests.skills.example_skills:Walk
    args: {duration_s: 60}
"""


@pytest.mark.parametrize("text, line, message", [
    ("servers:\n  - {name: /go, klass: x:Y}\n", 2, "unknown key 'klass'"),
    ("servers:\n  - name: /go\n", 2, "'class' is missing"),
    ("servers:\n  - {name: /go, class: nomodule}\n", 2, "'class' is module:Class"),
    ("servers:\n  - {name: /go, class: 'a:B', port: 70000}\n", 2, "'port' must be a port number"),
    ("servers:\n  - {name: /go, class: 'a:B'}\n  - {name: /go, class: 'a:C'}\n", 3,
     "two servers are named '/go' (first at line 2)"),
    ("servers:\n  - {name: /go, class: 'a:B', args: [1]}\n", 2, "'args' must be a mapping"),
    ("host: 127.0.0.1\n", 1, "no servers to serve"),
    ("servers: /go\n", 1, "'servers' must be a list"),
    ("servers:\n  - {name: /go, class: 'a:B'\n", 3, "not valid YAML"),
    ("blackboard: {file: x.ini}\n", 1, "unknown key 'file'"),
    ("registry: nowhere/r.yaml\nblackboard: {}\n", 1, "the directory of the registry file does not exist"),
    ("nameserver: yes\nservers:\n  - {name: /go, class: 'a:B'}\n", 1, "'nameserver' must be a port number"),
])
def test_a_malformed_configuration_is_reported_at_its_line(tmp_path: Path, text: str, line: int,
                                                           message: str) -> None:
    path = tmp_path / "servers.yaml"
    path.write_text(text)
    with pytest.raises(CarveError) as error:
        load_config(path)
    assert error.value.location is not None and error.value.location.line == line
    assert error.value.message.startswith(message)


@pytest.mark.parametrize("server, message", [
    ("{name: /go, class: 'no_such_module:GoTo'}", "cannot import the module of /go: ModuleNotFoundError"),
    ("{name: /go, class: 'tests.skills.example_skills:NoSuchSkill'}",
     "tests.skills.example_skills:NoSuchSkill is not a TickServer class"),
    ("{name: /go, class: 'tests.skills.example_skills:SeedInterfaceSkill'}",
     "tests.skills.example_skills:SeedInterfaceSkill is not a TickServer class"),
])
def test_a_class_that_is_not_a_tick_server_is_reported_before_anything_starts(tmp_path: Path, server: str,
                                                                              message: str) -> None:
    path = tmp_path / "servers.yaml"
    path.write_text(f"nameserver: 0\nservers:\n  - {server}\n")
    serving = Serving(load_config(path))
    with pytest.raises(CarveError) as error:
        serving.start()
    assert error.value.message.startswith(message) and error.value.location is not None
    assert error.value.location.line == 3
    assert serving.processes == {}


def test_a_malformed_blackboard_ini_is_reported_at_its_line_before_anything_starts(tmp_path: Path) -> None:
    (tmp_path / "board.ini").write_text("[bottle]\nfound\n")
    (tmp_path / "servers.yaml").write_text("nameserver: 0\nblackboard: {ini: board.ini}\n")
    with pytest.raises(CarveError, match=r"board.ini:2:1: error: malformed line"):
        Serving(load_config(tmp_path / "servers.yaml")).start()


def test_a_server_that_fails_to_start_is_reported_with_its_configuration_line(tmp_path: Path) -> None:
    (tmp_path / "servers.yaml").write_text("nameserver: 0\nservers:\n"
                                           "  - {name: /go, class: 'tests.skills.example_skills:GoTo'}\n"
                                           "  - {name: /walk, class: 'tests.skills.example_skills:Walk', "
                                           "args: {speed: 2}}\n")
    serving = Serving(load_config(tmp_path / "servers.yaml"))
    with pytest.raises(CarveError) as error:
        serving.start()
    assert str(error.value).startswith(f"{tmp_path / 'servers.yaml'}:4: error: the skill server /walk exited "
                                       "with code 2 before it was ready")
    assert all(not process.is_alive() for process in serving.processes.values())


def _serve(tmp_path: Path) -> tuple[subprocess.Popen[str], dict[str, str]]:
    (tmp_path / "board.ini").write_text("[bottle]\nfound = false\n")
    (tmp_path / "servers.yaml").write_text(GOOD)
    (tmp_path / "out").mkdir()
    root = Path(__file__).resolve().parents[2]  # for tests.skills.example_skills
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]))
    process = subprocess.Popen([sys.executable, "-m", "carve.skills.serve", str(tmp_path / "servers.yaml")],
                               stdout=subprocess.PIPE, text=True, env=env)
    assert process.stdout is not None
    lines: dict[str, str] = {}
    for line in process.stdout:
        if line.strip() == "ready":
            return process, lines
        name, _, rest = line.partition(" at ")
        lines[name] = rest.strip()
    raise AssertionError(f"carve skills serve exited with {process.wait()}")


@pytest.mark.parametrize("stop_signal", [signal.SIGTERM, signal.SIGINT])
def test_serve_runs_each_server_as_a_process_found_by_name_and_a_signal_stops_them_all(
        tmp_path: Path, stop_signal: signal.Signals) -> None:
    process, lines = _serve(tmp_path)
    try:
        pids = {name: int(rest.split("pid ")[1].rstrip(")")) for name, rest in lines.items() if "pid" in rest}
        assert sorted(pids) == ["/blackboard", "/go", "/walk"] and process.pid not in pids.values()
        registry_file = tmp_path / "out" / "registry.yaml"
        assert FileRegistry(registry_file).names() == ("/blackboard", "/go", "/walk")
        nameserver = open_registry(lines["name service"])
        assert nameserver.names() == ("/blackboard", "/go", "/walk")
        leaves = RemoteLeaves(nameserver)
        walk = Context(leaf('<Walk serverPort="/walk" target="bottle"/>'))
        assert leaves.tick(Context(leaf('<GoTo serverPort="/go" target="bottle"/>'))) is Status.SUCCESS
        assert leaves.tick(walk) is Status.RUNNING  # a routine of 60 s that the stop must interrupt
        leaves.close()
        start = time.monotonic()
        process.send_signal(stop_signal)
        assert process.wait(timeout=10) == 0
        assert time.monotonic() - start < 3.0
        assert process.stdout is not None and process.stdout.read().strip() == "stopped"
    finally:
        if process.poll() is None:
            process.kill()
    for pid in pids.values():
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert not registry_file.exists()


def test_the_servers_stop_by_themselves_when_serve_is_killed_without_a_chance_to_stop_them(
        tmp_path: Path) -> None:
    process, lines = _serve(tmp_path)
    pids = [int(rest.split("pid ")[1].rstrip(")")) for rest in lines.values() if "pid" in rest]
    process.kill()
    process.wait(timeout=5)
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and any(_alive(pid) for pid in pids):
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in pids)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # an exited child of the killed serve is a zombie until init reaps it
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(") ")[1][0] != "Z"
    except FileNotFoundError:
        return False


def test_serving_the_seed_skills_hosts_their_robot_and_ctrl_c_stops_it_with_the_servers() -> None:
    root = Path(__file__).resolve().parents[2]
    process = subprocess.Popen([sys.executable, "-m", "carve.skills.serve", "trees/fetch_bottle.skills.yaml",
                                "--robot", "kinematic"], stdout=subprocess.PIPE, text=True, cwd=root)
    assert process.stdout is not None
    try:
        lines = []
        for line in process.stdout:
            if line.strip() == "ready":
                break
            lines.append(line.strip())
        robot = next(line for line in lines if line.startswith("/robot at "))
        assert robot.endswith("(the kinematic robot, this process, stepped on the wall clock)")
        nameserver = open_registry(lines[0].removeprefix("name service at "))
        assert "/robot" in nameserver.names() and "/navigation_module" in nameserver.names()
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=10) == 0
        assert process.stdout.read().strip() == "stopped"
    finally:
        if process.poll() is None:
            process.kill()
