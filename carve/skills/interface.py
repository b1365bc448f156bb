"""The Thrift interface of the skills, loaded from the package's ``bt_request.thrift``.

The ``.thrift`` file is read through :mod:`importlib.resources`, so it is found in an
installed package too. ``thrift`` is the module thriftpy2 builds from it: its services
(``thrift.BT_request``, ``thrift.BlackBoardWrapper``, ``thrift.NameService``), structs
(``thrift.ActionID``, ``thrift.TickReply``, ``thrift.Address``) and the enum
``thrift.ReturnStatus``.
"""

from __future__ import annotations

import importlib.resources
import io
from typing import Any, NamedTuple

import thriftpy2

from carve.runtime.status import Status


def _load() -> Any:
    text = importlib.resources.files("carve.skills").joinpath("bt_request.thrift").read_text(encoding="utf-8")
    return thriftpy2.load_fp(io.StringIO(text), module_name="bt_request_thrift")


#: The module thriftpy2 generated from ``bt_request.thrift``.
thrift: Any = _load()

#: The declared exception of every method; ``SkillError(message)``, read ``.message``.
SkillError: type[Exception] = thrift.SkillError

BT_IDLE: int = thrift.ReturnStatus.BT_IDLE
BT_RUNNING: int = thrift.ReturnStatus.BT_RUNNING
BT_SUCCESS: int = thrift.ReturnStatus.BT_SUCCESS
BT_FAILURE: int = thrift.ReturnStatus.BT_FAILURE
BT_HALTED: int = thrift.ReturnStatus.BT_HALTED
BT_ERROR: int = thrift.ReturnStatus.BT_ERROR

#: What a tick may answer, as a leaf status. Any other answer is a fault.
FROM_WIRE: dict[int, Status] = {BT_RUNNING: Status.RUNNING, BT_SUCCESS: Status.SUCCESS, BT_FAILURE: Status.FAILURE}
TO_WIRE: dict[Status, int] = {status: code for code, status in FROM_WIRE.items()}

#: The parameter carrying the leaf's registration ID (``CheckCondition``) in every tick,
#: so one server can serve several node types. Other parameters are the blackboard
#: properties of the leaf's target and the leaf's own ports.
NODE_ID_PARAM = "_node_id"


def wire_name(code: int) -> str:
    """``2`` -> ``"BT_SUCCESS"``; an unknown code as its number."""
    name: str | None = thrift.ReturnStatus._VALUES_TO_NAMES.get(code)
    return name if name is not None else f"{code!r} (not a ReturnStatus)"


def error_message(error: Exception) -> str:
    """The message of a :data:`SkillError`."""
    message: str | None = getattr(error, "message", None)
    return message if message else type(error).__name__


class Action(NamedTuple):
    """An ``ActionID`` as the tick server sees it (hashable; one state per action).

    ``action_id`` is the uid of the tree node; ``target`` what the action is about
    ("kitchen", "bottle"); ``resources`` what it uses ("right_arm").
    """

    target: str
    resources: str
    action_id: int

    @staticmethod
    def of(struct: Any) -> Action:
        """The action of a ``thrift.ActionID`` (unset fields read as "" and 0)."""
        return Action(struct.target or "", struct.resources or "", struct.action_ID or 0)

    def struct(self) -> Any:
        """This action as a ``thrift.ActionID``."""
        return thrift.ActionID(self.target, self.resources, self.action_id)
