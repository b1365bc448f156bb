"""``carve skills serve CONFIG``: skill servers as separate processes, found by name.

CONFIG is YAML::

    host: 127.0.0.1                # where every server listens (default 127.0.0.1)
    nameserver: 10000              # the name service's port (default 10000; 0: any free port)
    registry: skills.registry.yaml # optional: written when all servers are up, removed on stop
    blackboard:                    # optional
      name: /blackboard            # (default)
      ini: blackboard.ini          # initial contents; relative to CONFIG's directory
      port: 0
    python_path: [.]               # optional: directories (relative to CONFIG's) appended to sys.path
    lease_s: 2.0                   # a RUNNING action no client ticks nor asks about for this
                                   # long is halted (default 2.0; null: never); see tick_server
    secret_file: carve.secret      # optional: the shared secret (relative to CONFIG's directory)
    advertise: robot.local         # optional: the host registered when host is 0.0.0.0
    max_connections: 64            # per server (default 64): more are refused
    idle_timeout_s: 300            # a connection idle for this long is closed (default 300)
    servers:
      - name: /navigation_module
        class: nav_skills:GoTo     # module:Class, a TickServer
        port: 0                    # 0: any free port (default)
        args: {speed: 0.5}         # keyword arguments of the class (optional)

``class`` is imported from ``sys.path`` as it is, with the ``python_path`` entries
*appended*: a module next to CONFIG is found only if ``python_path`` names its
directory, and it can never shadow an installed module (carve used to put CONFIG's
directory first, silently).

**Authentication.** With a secret (``secret_file``, else the process's:
``CARVE_SECRET`` / ``CARVE_SECRET_FILE``, :mod:`carve.skills.auth`) the name service,
the blackboard, every server and the robot service serve only clients that prove they
know it, and this process's own clients use it. Without one, ``host`` must be a loopback
address: serving on ``0.0.0.0`` or another computer's interface needs a secret. On a
wildcard ``host`` each server registers a reachable address (``advertise``, else this
computer's address on its default route), never ``0.0.0.0``.

The name service runs in this process; each server runs in its own process (spawned,
so nothing of this process is shared), binds its port, registers its name with the
name service and serves until SIGTERM/SIGINT, or until this process is gone (even
killed with SIGKILL). Stopping this process stops them all: SIGTERM, a bounded join,
then SIGKILL for any that did not stop.

A server argument ``"${robot}"`` is the robot: ``carve run`` fills in its own. Served
on their own, this process runs the robot (``--robot mujoco``, the default, or
``kinematic``) in the world of the blackboard's file, advances it on the wall clock and
registers its robot service as ``/robot`` (:mod:`carve.skills.seed.robot_host`), so
``carve run --registry`` can observe it.

Each server process starts a session of its own (``os.setsid``, with SIGINT blocked
from its spawn until then), so a Ctrl-C typed at the terminal reaches this process
only: it decides when the servers stop. ``carve run --skills remote`` relies on it to
halt the running skills, and have the halts acknowledged, before it stops the servers.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib
import multiprocessing
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, Iterator, Mapping, Sequence

from carve.errors import CarveError, SourceLocation
from carve.model.yaml_source import Located, load_data
from carve.runtime.elide import printable
from carve.skills import auth
from carve.skills.blackboard import BlackboardServer, load_ini
from carve.skills.interface import error_message, thrift
from carve.skills.registry import NAME_SERVICE_PORT, NameServer, RegistryError, register, unregister, \
    write_registry_file
from carve.skills.server import IDLE_TIMEOUT_S, MAX_CONNECTIONS, ThriftServer
from carve.skills.tick_server import DEFAULT_LEASE_S, TickServer
from carve.skills.transport import Address

if TYPE_CHECKING:
    from carve.skills.seed.robot_host import RobotHost

_TOP_KEYS = ("host", "nameserver", "registry", "blackboard", "servers", "python_path", "lease_s", "secret_file",
             "advertise", "max_connections", "idle_timeout_s")
_SERVER_KEYS = ("name", "class", "port", "args")
_BLACKBOARD_KEYS = ("name", "ini", "port")
BLACKBOARD_CLASS = f"{BlackboardServer.__module__}:{BlackboardServer.__name__}"
#: A server argument that is this text gets the robot (see :func:`with_robot`).
ROBOT_ARGUMENT = "${robot}"
#: The name ``carve skills serve`` registers the robot service of its robot under.
ROBOT_SERVICE = "/robot"


@dataclass(frozen=True)
class ServerSpec:
    """One server to run: its name, ``module:Class``, port (0: any) and constructor arguments."""

    name: str
    class_path: str
    port: int = 0
    args: dict[str, Any] = field(default_factory=dict)
    location: SourceLocation = SourceLocation("<config>")


@dataclass(frozen=True)
class ServeConfig:
    servers: tuple[ServerSpec, ...]
    host: str = "127.0.0.1"
    nameserver_port: int = NAME_SERVICE_PORT
    registry_file: Path | None = None
    directory: Path = Path(".")
    #: Directories appended to ``sys.path`` before the classes are imported.
    python_path: tuple[Path, ...] = ()
    #: The lease of every server's actions, in [s] (None: none).
    lease_s: float | None = DEFAULT_LEASE_S
    #: The file of the shared secret (None: the process's, if any).
    secret_file: Path | None = None
    #: The host registered for servers on a wildcard ``host`` (None: found out).
    advertise: str | None = None
    max_connections: int = MAX_CONNECTIONS
    idle_timeout_s: float = IDLE_TIMEOUT_S
    #: Where ``host`` is written (for its errors).
    host_location: SourceLocation = SourceLocation("<config>")


def load_config(path: str | Path) -> ServeConfig:
    """Reads a CONFIG file; CarveError at file:line."""
    data = load_data(path)
    directory = Path(path).resolve().parent
    if not isinstance(data, Located):
        raise CarveError("the configuration must be a mapping", SourceLocation(str(path), 1),
                         expected=f"keys {', '.join(_TOP_KEYS)}")
    _known_keys(data, _TOP_KEYS)
    servers = [_server(entry, data) for entry in _list(data, "servers")]
    board = data.get("blackboard")
    if board is not None:
        servers.append(_blackboard(board, data, directory))
    seen: dict[str, ServerSpec] = {}
    for spec in servers:
        if spec.name in seen:
            raise CarveError(f"two servers are named '{spec.name}' (first at line {seen[spec.name].location.line})",
                             spec.location)
        seen[spec.name] = spec
    if not servers:
        raise CarveError("no servers to serve", data.where(), expected="a list 'servers' or a 'blackboard'")
    registry = data.get("registry")
    if registry is not None and not isinstance(registry, str):
        raise CarveError("'registry' is the path of the registry file to write", data.where("registry"))
    if registry and not (directory / registry).parent.is_dir():
        raise CarveError(f"the directory of the registry file does not exist: {(directory / registry).parent}",
                         data.where("registry"))
    secret_file = data.get("secret_file")
    if secret_file is not None and (not isinstance(secret_file, str) or not secret_file.strip()):
        raise CarveError("'secret_file' is the path of the file holding the shared secret", data.where("secret_file"))
    advertise = data.get("advertise")
    if advertise is not None:
        advertise = _text(data, "advertise")
    return ServeConfig(tuple(servers), _text(data, "host", "127.0.0.1"), _port(data, "nameserver", NAME_SERVICE_PORT),
                       directory / registry if registry else None, directory,
                       python_path=_python_path(data, directory), lease_s=_lease(data),
                       secret_file=directory / secret_file.strip() if secret_file else None, advertise=advertise,
                       max_connections=int(_positive(data, "max_connections", MAX_CONNECTIONS, integer=True)),
                       idle_timeout_s=float(_positive(data, "idle_timeout_s", IDLE_TIMEOUT_S)),
                       host_location=data.where("host") if "host" in data else data.where())


def _python_path(data: Located, directory: Path) -> tuple[Path, ...]:
    value = data.get("python_path", [])
    entries = [value] if isinstance(value, str) else value
    if not isinstance(entries, list) or not all(isinstance(entry, str) and entry.strip() for entry in entries):
        raise CarveError("'python_path' is a list of directories (relative to the configuration's)",
                         data.where("python_path"), expected="e.g. python_path: [., ../skills]")
    paths = []
    for entry in entries:
        path = (directory / entry.strip()).resolve()
        if not path.is_dir():
            raise CarveError(f"the python_path entry '{entry}' is not a directory: {path}", data.where("python_path"))
        paths.append(path)
    return tuple(paths)


def _lease(data: Located) -> float | None:
    if "lease_s" in data and data.get("lease_s") is None:
        return None
    return float(_positive(data, "lease_s", DEFAULT_LEASE_S))


def _positive(mapping: Located, key: str, default: float, integer: bool = False) -> Any:
    value = mapping.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)) or not value > 0:
        raise CarveError(f"'{key}' must be a positive {'integer' if integer else 'number'}", mapping.where(key),
                         found=repr(value))
    return value


def _known_keys(mapping: Located, keys: Sequence[str]) -> None:
    for key in mapping:
        if key not in keys:
            raise CarveError(f"unknown key '{key}'", mapping.where(key), found=key, choices=keys)


def _list(data: Located, key: str) -> list[Any]:
    value = data.get(key, [])
    if not isinstance(value, list):
        raise CarveError(f"'{key}' must be a list", data.where(key))
    return value


def _text(mapping: Located, key: str, default: str | None = None) -> str:
    value = mapping.get(key, default)
    if not isinstance(value, str) or not value.strip():
        raise CarveError(f"'{key}' must be a non-empty text" if key in mapping else f"'{key}' is missing",
                         mapping.where(key))
    return value.strip()


def _port(mapping: Located, key: str, default: int) -> int:
    value = mapping.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 65536:
        raise CarveError(f"'{key}' must be a port number (0: any free port)", mapping.where(key), found=repr(value))
    return value


def _server(entry: Any, data: Located) -> ServerSpec:
    if not isinstance(entry, Located):
        raise CarveError("each server is a mapping", data.where("servers"), expected=f"keys {', '.join(_SERVER_KEYS)}")
    _known_keys(entry, _SERVER_KEYS)
    args = entry.get("args", {})
    if not isinstance(args, dict):
        raise CarveError("'args' must be a mapping of keyword arguments", entry.where("args"))
    class_path = _text(entry, "class")
    if ":" not in class_path:
        raise CarveError("'class' is module:Class", entry.where("class"), found=class_path,
                         expected="e.g. nav_skills:GoTo")
    return ServerSpec(_text(entry, "name"), class_path, _port(entry, "port", 0), dict(args), entry.where())


def _blackboard(board: Any, data: Located, directory: Path) -> ServerSpec:
    if not isinstance(board, Located):
        raise CarveError("'blackboard' is a mapping", data.where("blackboard"),
                         expected=f"keys {', '.join(_BLACKBOARD_KEYS)}")
    _known_keys(board, _BLACKBOARD_KEYS)
    args = {"ini": str(directory / _text(board, "ini"))} if "ini" in board else {}
    return ServerSpec(_text(board, "name", "/blackboard"), BLACKBOARD_CLASS, _port(board, "port", 0), args,
                      board.where())


def uses_robot(config: ServeConfig) -> bool:
    """Whether a server of ``config`` takes the robot (an argument ``"${robot}"``)."""
    return any(value == ROBOT_ARGUMENT for spec in config.servers for value in spec.args.values())


def with_robot(config: ServeConfig, robot: object) -> ServeConfig:
    """``config`` whose ``"${robot}"`` arguments are ``robot``: the robot object for servers in
    this process, the ``host:port`` of its robot service for server processes."""
    servers = tuple(dataclasses.replace(spec, args={key: robot if value == ROBOT_ARGUMENT else value
                                                     for key, value in spec.args.items()})
                    for spec in config.servers)
    return dataclasses.replace(config, servers=servers)


def blackboard_spec(config: ServeConfig) -> ServerSpec | None:
    """The blackboard server of ``config``, if it has one."""
    return next((spec for spec in config.servers if spec.class_path == BLACKBOARD_CLASS), None)


def extend_sys_path(config: ServeConfig) -> None:
    """Appends ``config``'s ``python_path`` entries to ``sys.path`` (never in front of it)."""
    for path in config.python_path:
        if str(path) not in sys.path:
            sys.path.append(str(path))


def config_secret(config: ServeConfig) -> bytes | None:
    """The secret ``config`` is served with: its ``secret_file``'s, else the process's."""
    if config.secret_file is not None:
        return auth.load_secret_file(config.secret_file)
    return auth.process_secret()


def load_server_class(spec: ServerSpec) -> type[TickServer]:
    """The TickServer subclass ``spec.class_path`` names; CarveError at the spec's line."""
    module_name, _, class_name = spec.class_path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:
        hint = (" (a module next to the configuration is found only through its python_path: entry, e.g. "
                "python_path: [.])" if isinstance(exc, ModuleNotFoundError) else "")
        raise CarveError(f"cannot import the module of {spec.name}: {type(exc).__name__}: {exc}{hint}", spec.location,
                         found=module_name) from None
    found = getattr(module, class_name, None)
    if not isinstance(found, type) or not issubclass(found, TickServer):
        raise CarveError(f"{spec.class_path} is not a TickServer class", spec.location,
                         expected="a subclass of carve.skills.tick_server.TickServer")
    return found


class Serving:
    """The name service (in this process) and one process per server, as a context manager.

    ``startup_timeout_s`` [s] bounds the wait for every server to register;
    ``stop_timeout_s`` [s] how long stopping waits before killing. ``services`` are
    served by this process already (the robot's): they are registered with the name
    service and written to the registry file with the servers.
    """

    def __init__(self, config: ServeConfig, *, startup_timeout_s: float = 10.0, stop_timeout_s: float = 2.0,
                 services: Mapping[str, Address] | None = None) -> None:
        self.config = config
        self.services = dict(services or {})
        #: The shared secret everything is served with (None: none); known once started.
        self.secret: bytes | None = None
        self._previous_secret: auth.Override = None
        self._installed_secret = False
        self.startup_timeout_s = startup_timeout_s
        self.stop_timeout_s = stop_timeout_s
        self.processes: dict[str, BaseProcess] = {}
        self.addresses: dict[str, Address] = {}
        self._names = NameServer()
        self._name_server: ThriftServer | None = None
        self._wrote_registry = False

    @property
    def nameserver(self) -> Address:
        assert self._name_server is not None, "not started"
        return self._name_server.address

    def start(self) -> None:
        """Starts everything and waits until every server has registered.

        When the configuration names a ``secret_file``, its secret becomes this process's
        (:func:`carve.skills.auth.use_secret`) until :meth:`stop`, so the clients of this
        process (a run's leaves, its observers) use it too.
        """
        extend_sys_path(self.config)
        for spec in self.config.servers:
            load_server_class(spec)
            if "ini" in spec.args:
                load_ini(spec.args["ini"])
        self.secret = config_secret(self.config)
        try:
            auth.check_binding(self.config.host, self.secret, "carve skills serve")
        except auth.SecretError as exc:
            raise CarveError(exc.message, self.config.host_location) from None
        if self.config.secret_file is not None:
            self._previous_secret = auth.use_secret(self.secret)
            self._installed_secret = True
        try:
            self._name_server = self._names.serve(self.config.host, self.config.nameserver_port, secret=self.secret,
                                                  advertise=self.config.advertise)
        except OSError as exc:
            self.stop()
            raise RegistryError(f"the name service cannot listen on {self.config.host}:"
                                f"{self.config.nameserver_port}: {exc.strerror or exc}") from None
        for name, address in self.services.items():
            self._names.register_server(name, address)
        options = _ServerOptions(self.secret, self.config.lease_s, self.config.python_path, self.config.advertise,
                                 self.config.max_connections, self.config.idle_timeout_s)
        context = multiprocessing.get_context("spawn")
        try:
            for spec in self.config.servers:
                process = context.Process(target=_serve_one, name=f"carve skill {spec.name}", args=(
                    spec.name, spec.class_path, spec.port, spec.args, self.config.host, self.nameserver, options))
                _start_without_sigint(process)
                self.processes[spec.name] = process
            self._wait_until_registered()
        except BaseException:
            self.stop()
            raise
        if self.config.registry_file is not None:
            write_registry_file(self.config.registry_file, self.addresses,
                                f"written by carve skills serve; name service at {self.nameserver}")
            self._wrote_registry = True

    def _wait_until_registered(self) -> None:
        deadline = time.monotonic() + self.startup_timeout_s
        while True:
            registered = self._names.servers()
            missing = [spec for spec in self.config.servers if spec.name not in registered]
            if not missing:
                self.addresses = {**{spec.name: registered[spec.name] for spec in self.config.servers},
                                  **self.services}
                return
            for spec in missing:
                code = self.processes[spec.name].exitcode
                if code is not None:
                    raise CarveError(f"the skill server {spec.name} exited with code {code} before it was ready "
                                     "(its message is above)", spec.location)
            if time.monotonic() > deadline:
                raise CarveError(f"the skill server {missing[0].name} did not register within "
                                 f"{self.startup_timeout_s} s", missing[0].location)
            time.sleep(0.02)

    def exited(self) -> dict[str, int]:
        """The servers whose process has exited, with their exit codes."""
        return {name: p.exitcode for name, p in self.processes.items() if p.exitcode is not None}

    def stop(self) -> None:
        """SIGTERM to every server, a join bounded by ``stop_timeout_s``, SIGKILL to the rest."""
        for process in self.processes.values():
            if process.is_alive():
                process.terminate()
        deadline = time.monotonic() + self.stop_timeout_s
        for process in self.processes.values():
            process.join(max(0.0, deadline - time.monotonic()))
        for process in self.processes.values():
            if process.is_alive():
                process.kill()
                process.join(1.0)
        if self._name_server is not None:
            self._name_server.close()
            self._name_server = None
        if self._wrote_registry and self.config.registry_file is not None:
            self.config.registry_file.unlink(missing_ok=True)
            self._wrote_registry = False
        if self._installed_secret:
            auth.restore_secret(self._previous_secret)
            self._installed_secret = False

    def __enter__(self) -> Serving:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _start_without_sigint(process: BaseProcess) -> None:
    """Starts ``process`` with SIGINT blocked, as it stays until it has left our process group.

    A Ctrl-C meanwhile waits, here, until the start returns; in the new process it is dropped.
    """
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        process.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _leave_the_terminals_process_group() -> None:
    """In a server process (SIGINT blocked): a session of its own, so a Ctrl-C at the terminal
    reaches ``carve`` only; a Ctrl-C that came while it was still in the group is dropped."""
    os.setsid()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # discards a pending SIGINT
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@dataclass(frozen=True)
class _ServerOptions:
    """What every server process of a configuration is given besides its own spec."""

    secret: bytes | None
    lease_s: float | None
    python_path: tuple[Path, ...]
    advertise: str | None
    max_connections: int
    idle_timeout_s: float


def _serve_one(name: str, class_path: str, port: int, args: dict[str, Any], host: str, nameserver: Address,
               options: _ServerOptions) -> None:
    """A server process: serve ``class_path`` as ``name`` until SIGTERM/SIGINT."""
    _leave_the_terminals_process_group()
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    parent = multiprocessing.parent_process()
    if parent is not None:  # stop too if carve skills serve dies without stopping us (SIGKILL)
        threading.Thread(target=_set_when_gone, args=(parent, stop), name="parent watch", daemon=True).start()
    for path in options.python_path:
        if str(path) not in sys.path:
            sys.path.append(str(path))
    auth.use_secret(options.secret)  # for this process's clients too: the name service, the robot service
    try:
        skill = load_server_class(ServerSpec(name, class_path))(**args)
        skill.name = name
        skill.lease_s = options.lease_s
        server = ThriftServer(getattr(thrift, skill.service_name), skill, host, port, name=name,
                              secret=options.secret, max_connections=options.max_connections,
                              idle_timeout_s=options.idle_timeout_s, advertise=options.advertise).start()
        register(nameserver, name, server.address, secret=options.secret)
    except Exception as exc:
        print(f"error: the skill server {name} did not start: {printable(str(exc))}", file=sys.stderr, flush=True)
        sys.exit(2)
    stop.wait()  # a signal handler sets it (the wait returns at once)
    server.close()  # first: the name service unregisters only a name whose server no longer answers
    try:
        unregister(nameserver, name, secret=options.secret)
    except CarveError:
        pass  # the name service stopped first
    try:
        skill.request_terminate()
    except Exception as exc:  # a halt that failed: said, and the process still ends
        message = error_message(exc) if hasattr(exc, "message") else f"{type(exc).__name__}: {exc}"
        print(f"warning: the skill server {name} stopped, but not every action: {printable(message)}", file=sys.stderr,
              flush=True)


def _set_when_gone(process: BaseProcess, event: threading.Event) -> None:
    process.join()
    event.set()


def main(argv: Sequence[str] | None = None) -> int:
    """``carve skills serve CONFIG``: serve until SIGINT/SIGTERM. Exit code 2 on bad input."""
    parser = argparse.ArgumentParser(prog="carve skills serve",
                                     description="Run skill servers as separate processes, found by name.")
    parser.add_argument("config", help="YAML file listing the servers: 'servers:' entries of name, class "
                                                   "(module:Class) and args; optional nameserver, host, blackboard")
    parser.add_argument("--robot", default="mujoco", help="the robot that servers taking \"${robot}\" drive, run by "
                                                         "this process on the wall clock: mujoco (default) or kinematic")
    args = parser.parse_args(argv)
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with serve_config(load_config(args.config), args.robot) as serving:
            print(f"name service at {serving.nameserver}", flush=True)
            for name, address in serving.addresses.items():
                process = serving.processes.get(name)
                print(f"{name} at {address} " + (f"(pid {process.pid})" if process is not None else
                                                 f"(the {args.robot} robot, this process, stepped on the wall clock)"),
                      flush=True)
            print("ready", flush=True)
            reported: set[str] = set()
            while not stop.wait(0.2):
                for name, code in serving.exited().items():
                    if name not in reported:
                        reported.add(name)
                        print(f"warning: the skill server {name} exited with code {code}", file=sys.stderr, flush=True)
    except CarveError as exc:
        print(exc, file=sys.stderr)
        return 2
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    print("stopped", flush=True)
    return 0


@contextlib.contextmanager
def serve_config(config: ServeConfig, robot: str = "mujoco") -> Iterator[Serving]:
    """``config`` served, with the ``robot`` (``mujoco`` or ``kinematic``) its servers take, if
    any, run by this process (registered as :data:`ROBOT_SERVICE`), until the block ends."""
    host = _host_robot(config, robot, config_secret(config)) if uses_robot(config) else None
    try:
        served = with_robot(config, str(host.address)) if host is not None else config
        with Serving(served, services={ROBOT_SERVICE: host.address} if host is not None else None) as serving:
            yield serving
    finally:
        if host is not None:
            host.close()


def _host_robot(config: ServeConfig, kind: str, secret: bytes | None) -> RobotHost:
    """The robot of the servers that take ``"${robot}"``, in the world of the blackboard's file."""
    from carve.skills.seed.robot_host import RobotHost, make_robot

    board = blackboard_spec(config)
    if board is None or "ini" not in board.args:
        where = next(spec.location for spec in config.servers if ROBOT_ARGUMENT in spec.args.values())
        raise CarveError("a server takes the robot, whose world (places, objects) is read from the blackboard's "
                         "file, and there is none", where, expected="blackboard: {ini: FILE.ini}")
    try:
        auth.check_binding(config.host, secret, "the robot service")
    except auth.SecretError as exc:
        raise CarveError(exc.message, config.host_location) from None
    return RobotHost(make_robot(kind, Path(board.args["ini"])), config.host, secret=secret,
                     advertise=config.advertise, lease_s=config.lease_s)


if __name__ == "__main__":
    sys.exit(main())
