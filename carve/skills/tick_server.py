"""The base classes of a skill's glue code: the tick servers behind the BT leaves.

A tick server answers the ``BT_request`` service for every leaf that names it. It keeps
one state per :class:`~carve.skills.interface.Action` (target, resources, node uid), so
one server serves many clients and several leaves at once. Subclass one of:

:class:`TickServer` -- a synchronous skill. ``on_tick`` runs on every tick and answers
within it: SUCCESS or FAILURE (or RUNNING for a skill that polls work it started itself
and wants to be ticked again).

:class:`AsyncTickServer` -- an asynchronous skill. The first tick starts ``on_running``
in a worker thread and every tick answers RUNNING until it returns; the tick after
that answers its result. A tick after SUCCESS/FAILURE starts the routine again. A halt
sets the stop flag the routine checks, joins the worker for at most ``halt_timeout_s``
and is acknowledged with BT_HALTED.

Hooks run in the server's request threads: hooks of *different* actions may run at the
same time (state shared between actions needs a lock), hooks of one action never do
(except an async routine that did not stop within ``halt_timeout_s``). A request-thread
hook holds its action's lock, so it must not call the server's ``request_*`` methods
for that action. A hook that raises, or returns something that is not a
:class:`Status`, makes the request answer a ``SkillError`` with the reason (the client
turns it into a FAILURE and a fault). A subclass's ``__init__`` must call
``super().__init__()``.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any, Callable, Mapping

from carve.runtime.status import Status
from carve.skills.interface import (BT_ERROR, BT_FAILURE, BT_HALTED, BT_IDLE, BT_RUNNING, BT_SUCCESS, TO_WIRE,
                                    Action, SkillError, error_message, thrift)

logger = logging.getLogger(__name__)

Params = Mapping[str, str]


class _ActionState:
    """What a server knows about one action. ``status`` is a ReturnStatus code."""

    __slots__ = ("lock", "status", "worker", "stop", "result", "error")

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.status = BT_IDLE
        self.worker: threading.Thread | None = None
        self.stop = threading.Event()
        self.result: Status | None = None  # what the async routine returned, until reported
        self.error = ""  # why the async routine failed


class TickServer:
    """A synchronous skill: override :meth:`on_tick` (and :meth:`on_halt` if needed).

    ``name`` appears in messages (``carve skills serve`` sets it to the registered
    name). ``service_name`` is the Thrift service the server speaks.
    """

    service_name = "BT_request"

    def __init__(self, name: str | None = None) -> None:
        self.name = name or type(self).__name__
        self._actions: dict[Action, _ActionState] = {}
        self._actions_lock = threading.Lock()

    # -- hooks --------------------------------------------------------------------------

    def on_tick(self, action: Action, params: Params) -> Status:
        """Runs on every tick of ``action``; returns SUCCESS, FAILURE or RUNNING.

        Must answer within the client's timeout (0.5 s by default): a skill that
        takes longer is an :class:`AsyncTickServer`. ``params`` are the blackboard
        properties of ``action.target`` and the leaf's other ports.
        """
        raise NotImplementedError(f"{type(self).__name__} must override on_tick")

    def on_halt(self, action: Action, params: Params) -> None:
        """Runs when a RUNNING ``action`` is halted; stops what ``on_tick`` started.

        Only called for actions whose last tick answered RUNNING. Must return promptly.
        """

    # -- the BT_request service (request threads, or LocalLeaves directly) --------------

    def request_tick(self, target: Any, params: dict[str, str] | None = None) -> int:
        action = Action.of(target)
        state = self._state(action)
        with state.lock:
            return TO_WIRE[self._tick(state, action, params or {})]

    def request_tick_timed(self, target: Any, params: dict[str, str] | None = None) -> Any:
        """``request_tick`` with the server's clock [ns] when it began and answered."""
        received_ns = time.time_ns()
        status = self.request_tick(target, params)
        return thrift.TickReply(status, received_ns, time.time_ns())

    def request_halt(self, target: Any, params: dict[str, str] | None = None) -> int:
        action = Action.of(target)
        state = self._state(action)
        with state.lock:
            if self._active(state):
                self._halt(state, action, params or {})
                state.status = BT_HALTED
        return BT_HALTED

    def request_status(self, target: Any) -> int:
        """The action's state: IDLE (never ticked), RUNNING, SUCCESS, FAILURE, HALTED or ERROR."""
        state = self._actions.get(Action.of(target))
        return BT_IDLE if state is None else state.status

    def request_initialize(self) -> bool:
        return True

    def request_terminate(self) -> bool:
        """Halts every RUNNING action (as a halt from its leaf would)."""
        with self._actions_lock:
            running = [action for action, state in self._actions.items() if self._active(state)]
        for action in running:
            self.request_halt(action.struct())
        return True

    # -- machinery ----------------------------------------------------------------------

    def _state(self, action: Action) -> _ActionState:
        state = self._actions.get(action)
        if state is None:
            with self._actions_lock:
                state = self._actions.setdefault(action, _ActionState())
        return state

    def _active(self, state: _ActionState) -> bool:
        """Whether a halt has something to stop."""
        return state.status == BT_RUNNING

    def _tick(self, state: _ActionState, action: Action, params: Params) -> Status:
        """One tick of ``action``, with ``state.lock`` held."""
        status = self._call_hook(state, "on_tick", self.on_tick, action, params)
        if not isinstance(status, Status) or status not in TO_WIRE:
            state.status = BT_ERROR
            raise SkillError(f"{self.name}: on_tick returned {status!r}, expected SUCCESS, FAILURE or RUNNING")
        state.status = TO_WIRE[status]
        return status

    def _halt(self, state: _ActionState, action: Action, params: Params) -> None:
        """Stops a RUNNING ``action``, with ``state.lock`` held."""
        self._call_hook(state, "on_halt", self.on_halt, action, params)

    def _call_hook(self, state: _ActionState, hook: str, method: Callable[..., Any], *args: Any) -> Any:
        """``method(*args)`` in a request thread; any exception becomes a SkillError (state ERROR)."""
        try:
            return method(*args)
        except Exception as exc:
            state.status = BT_ERROR
            raise SkillError(self._raised(hook, exc)) from None

    def _raised(self, hook: str, exc: Exception) -> str:
        """Says what a hook's exception was (a SkillError's own message), and logs others."""
        if isinstance(exc, SkillError):
            return error_message(exc)
        logger.warning("%s.%s raised", self.name, hook, exc_info=exc)
        return f"{self.name}: {hook} raised {type(exc).__name__}: {exc}"


class AsyncTickServer(TickServer):
    """An asynchronous skill: override :meth:`on_running` (and optionally the others).

    ``halt_timeout_s`` [s] bounds how long a halt waits for the routine to stop.
    """

    halt_timeout_s = 1.0

    def on_start(self, action: Action, params: Params) -> None:
        """Runs in the request thread on the tick that starts ``action``, before the worker.

        For quick checks and setup; raising makes that tick a ``SkillError`` and
        nothing is started. Must not block.
        """

    def on_running(self, action: Action, params: Params, stop: threading.Event) -> Status:
        """The routine: runs in its own worker thread until it returns SUCCESS or FAILURE.

        Must check ``stop.is_set()`` (or wait with ``stop.wait(dt)``) at least every
        ``halt_timeout_s`` and return soon after it is set; the value returned after a
        halt is ignored. Must not tick or halt other actions.
        """
        raise NotImplementedError(f"{type(self).__name__} must override on_running")

    def on_halted(self, action: Action, params: Params) -> None:
        """Runs in the request thread after a halt stopped the routine (e.g. release a resource)."""

    def _active(self, state: _ActionState) -> bool:
        return state.worker is not None  # running, or finished and not yet reported

    def _tick(self, state: _ActionState, action: Action, params: Params) -> Status:
        worker = state.worker
        if worker is not None:
            if worker.is_alive():
                if state.stop.is_set():
                    raise SkillError(f"{self.name}: the halted run of {action} has not stopped yet")
                return Status.RUNNING
            state.worker = None
            if not state.stop.is_set():
                return self._report(state)
        self._call_hook(state, "on_start", self.on_start, action, params)
        state.stop = threading.Event()
        state.result, state.error, state.status = None, "", BT_RUNNING
        state.worker = threading.Thread(target=self._work, args=(state, action, dict(params), state.stop),
                                        name=f"{self.name}:{action.action_id}", daemon=True)
        state.worker.start()
        return Status.RUNNING

    def _report(self, state: _ActionState) -> Status:
        """The result of a finished routine, answered once."""
        if state.result is None:
            raise SkillError(state.error)
        return state.result

    def _work(self, state: _ActionState, action: Action, params: Params, stop: threading.Event) -> None:
        try:
            result = self.on_running(action, params, stop)
        except Exception as exc:
            state.error = self._raised("on_running", exc)
            state.status = BT_ERROR
            return
        if stop.is_set():
            return
        if result is Status.SUCCESS or result is Status.FAILURE:
            state.result = result
            state.status = BT_SUCCESS if result is Status.SUCCESS else BT_FAILURE
        else:
            state.error = f"{self.name}: on_running returned {result!r}, expected SUCCESS or FAILURE"
            state.status = BT_ERROR

    def _halt(self, state: _ActionState, action: Action, params: Params) -> None:
        worker = state.worker
        state.stop.set()
        if worker is not None:
            worker.join(self.halt_timeout_s)
            if worker.is_alive():
                state.status = BT_ERROR
                raise SkillError(f"{self.name}: the routine of {action} did not stop within "
                                 f"{self.halt_timeout_s} s of the halt")
            state.worker = None
        self._call_hook(state, "on_halted", self.on_halted, action, params)
