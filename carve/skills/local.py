"""Skill leaves in the same process: the tick servers are called directly, no sockets.

The embedded default of ``carve run``: the same :class:`TickServer` classes as
``carve skills serve`` runs, the same requests (ActionID, params, halts), the same
faults when a skill raises, so a tree gives the same trace either way. What cannot
happen in-process cannot be guarded against either: a synchronous ``on_tick`` that
blocks, blocks the tree (there is no ``timeout_s``).
"""

from __future__ import annotations

from typing import Any, Mapping

from carve.skills.faults import FaultKind
from carve.skills.interface import SkillError, error_message
from carve.skills.leaves import DEFAULT_KEEP, CallFailed, SkillLeaves
from carve.skills.registry import UnknownServer
from carve.skills.tick_server import TickServer

#: The ``address`` of faults of in-process skills.
IN_PROCESS = "in-process"


class LocalLeaves(SkillLeaves):
    """The runtime's ``Leaves`` over ``servers`` (name -> tick server) in this process."""

    def __init__(self, servers: Mapping[str, TickServer], *, blackboard: str | None = "/blackboard",
                 keep: int = DEFAULT_KEEP) -> None:
        super().__init__(blackboard, keep)
        self.servers = dict(servers)

    def names(self) -> tuple[str, ...]:
        return tuple(sorted(self.servers))

    def address(self, server: str) -> str:
        return IN_PROCESS

    def _request(self, server: str, method: str, *args: Any) -> Any:
        skill = self.servers.get(server)
        if skill is None:
            raise CallFailed(FaultKind.UNKNOWN_SERVER, str(UnknownServer(server, self.servers)))
        call = getattr(skill, method, None)
        if call is None:
            raise CallFailed(FaultKind.UNKNOWN_METHOD, f"{skill.name} does not implement {method}", IN_PROCESS)
        try:
            # a copy of each map, as a server over the network would get
            return call(*(dict(arg) if isinstance(arg, dict) else arg for arg in args))
        except SkillError as exc:
            raise CallFailed(FaultKind.SKILL_ERROR, error_message(exc), IN_PROCESS) from None
        except Exception as exc:
            raise CallFailed(FaultKind.SKILL_ERROR, f"{skill.name}: {method} raised {type(exc).__name__}: {exc}",
                             IN_PROCESS) from None
