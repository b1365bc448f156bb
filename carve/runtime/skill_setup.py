"""Starting a run's skills: in this process (``--skills local``), as servers (``--skills
remote``), or as the leaves of a leaf script (``--skills scripted``).

The first two read the same ``carve skills serve`` configuration (:mod:`carve.skills.serve`), so
a tree meets the same skill classes either way; scripted leaves answer what a leaf
script says (:mod:`carve.runtime.scripted`), with no servers and no robot. Server arguments that are the text
``"${robot}"`` get the run's robot: the robot object in-process, the ``host:port`` of a
robot service (:func:`carve.skills.seed.remote.serve_robot`) that this process runs
for remote skills. The blackboard server of the configuration is replaced or added
with the run's blackboard file. Remote servers run in sessions of their own
(:mod:`carve.skills.serve`): a Ctrl-C typed at the terminal reaches carve only, which
halts the tree (the halts acknowledged) before it stops the servers.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Any, Mapping

from carve.errors import CarveError, SourceLocation
from carve.runtime.scripted import ScriptedLeaves, load_script
from carve.skills.blackboard import BlackboardServer
from carve.skills.client import RemoteLeaves
from carve.skills.leaves import SkillLeaves
from carve.skills.local import LocalLeaves
from carve.skills.registry import NameServiceRegistry
from carve.skills.seed.observers import BlackboardClient, BlackboardReader
from carve.skills.seed.remote import serve_robot
from carve.skills.seed.services import RobotServices
from carve.skills.serve import ServeConfig, ServerSpec, Serving, load_server_class
from carve.skills.tick_server import TickServer
from carve.skills.transport import ThriftServer

ROBOT_ARGUMENT = "${robot}"
_BLACKBOARD_CLASS = f"{BlackboardServer.__module__}:{BlackboardServer.__name__}"
DEFAULT_BLACKBOARD = "/blackboard"


def uses_robot(config: ServeConfig) -> bool:
    return any(value == ROBOT_ARGUMENT for spec in config.servers for value in spec.args.values())


def blackboard_spec(config: ServeConfig) -> ServerSpec | None:
    return next((spec for spec in config.servers if spec.class_path == _BLACKBOARD_CLASS), None)


def with_blackboard(config: ServeConfig, ini: Path | None) -> ServeConfig:
    """``config`` whose blackboard server reads ``ini`` (added as /blackboard if there is none)."""
    if ini is None:
        return config
    spec = blackboard_spec(config)
    args = {"ini": str(ini)}
    if spec is None:
        servers = config.servers + (ServerSpec(DEFAULT_BLACKBOARD, _BLACKBOARD_CLASS, 0, args),)
    else:
        servers = tuple(dataclasses.replace(s, args=args) if s is spec else s for s in config.servers)
    return dataclasses.replace(config, servers=servers)


def _with_robot(config: ServeConfig, robot: object) -> list[tuple[ServerSpec, dict[str, Any]]]:
    return [(spec, {key: robot if value == ROBOT_ARGUMENT else value for key, value in spec.args.items()})
            for spec in config.servers]


class LocalSkills:
    """The configuration's servers instantiated in this process, behind :class:`LocalLeaves`."""

    def __init__(self, config: ServeConfig, robot: RobotServices | None) -> None:
        if str(config.directory) not in sys.path:
            sys.path.insert(0, str(config.directory))
        self.servers: dict[str, TickServer] = {}
        for spec, args in _with_robot(config, robot):
            cls = load_server_class(spec)
            try:
                server = cls(**args)
            except Exception as exc:
                raise CarveError(f"the skill server {spec.name} ({spec.class_path}) cannot be made: "
                                 f"{type(exc).__name__}: {exc}", spec.location) from None
            server.name = spec.name
            self.servers[spec.name] = server
        board = blackboard_spec(config)
        self.blackboard_name = board.name if board is not None else None
        self.leaves: SkillLeaves = LocalLeaves(self.servers, blackboard=self.blackboard_name)

    def blackboard(self) -> BlackboardReader | None:
        board = self.servers.get(self.blackboard_name or "")
        return board if isinstance(board, BlackboardServer) else None

    def close(self) -> None:
        for server in self.servers.values():
            server.request_terminate()


class RemoteSkills:
    """One process per server (``Serving``), the robot's service here, :class:`RemoteLeaves`.

    ``timeout_s`` [s] bounds every call of the leaves and observers; ``retry_s`` [s] how
    long a server that failed is left alone.
    """

    def __init__(self, config: ServeConfig, robot: RobotServices | None, *, timeout_s: float = 0.5,
                 retry_s: float = 1.0, startup_timeout_s: float = 20.0) -> None:
        self.robot_server: ThriftServer | None = None
        self.serving: Serving | None = None
        self._board: BlackboardClient | None = None
        try:
            if robot is not None and uses_robot(config):
                self.robot_server = serve_robot(robot, config.host)
            address = str(self.robot_server.address) if self.robot_server is not None else ROBOT_ARGUMENT
            servers = tuple(dataclasses.replace(spec, args=args) for spec, args in _with_robot(config, address))
            self.serving = Serving(dataclasses.replace(config, servers=servers), startup_timeout_s=startup_timeout_s)
            self.serving.start()
        except BaseException:
            self.close()
            raise
        board = blackboard_spec(config)
        self.blackboard_name = board.name if board is not None else None
        self.registry = NameServiceRegistry(self.serving.nameserver, timeout_s)
        self.leaves: RemoteLeaves = RemoteLeaves(self.registry, blackboard=self.blackboard_name, timeout_s=timeout_s,
                                                 retry_s=retry_s)
        if self.blackboard_name is not None:
            self._board = BlackboardClient(self.serving.addresses[self.blackboard_name], timeout_s)

    @property
    def addresses(self) -> Mapping[str, Any]:
        return self.serving.addresses if self.serving is not None else {}

    def blackboard(self) -> BlackboardReader | None:
        return self._board

    def close(self) -> None:
        if self._board is not None:
            self._board.close()
        if hasattr(self, "leaves"):
            self.leaves.close()
        if self.serving is not None:
            self.serving.stop()
            self.serving = None
        if self.robot_server is not None:
            self.robot_server.close()
            self.robot_server = None


class ScriptedSkills:
    """The leaves of the leaf script at ``path``: what each leaf returns, tick after tick.

    The script's ``@set`` and ``@halt`` directives are ``carve tick``'s: a run's
    blackboard is written by its leaves and its tree is halted by its executor only.
    """

    blackboard_name: str | None = None

    def __init__(self, path: Path) -> None:
        script = load_script(path)
        if script.sets or script.halts:
            number, line = next((number, line) for number, line in enumerate(path.read_text().splitlines(), 1)
                                if line.strip().startswith("@"))
            raise CarveError("carve run takes leaf results only: @set and @halt are directives of carve tick",
                             SourceLocation(str(path), number, line.index("@") + 1), found=line.strip(),
                             source_line=line, expected="'leaf: results' lines (or carve tick for this script)")
        self.leaves = ScriptedLeaves(script)

    def blackboard(self) -> BlackboardReader | None:
        return None

    def close(self) -> None:
        pass
