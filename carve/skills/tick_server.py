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
same time (state shared between actions needs a lock), hooks of one action never do,
with two exceptions, both for the robot's sake: an async routine that did not stop
within ``halt_timeout_s``, and a tick that has not answered within ``tick_wait_s``
when a halt of its action comes (or for ``lease_s``: the client is gone). Such a halt
does not wait behind the hung tick: ``on_halt`` runs beside it, and what the tick
answers once it returns is dropped (the client gave up on it); when that answer is
RUNNING (the tick started something after the halt), ``on_halt`` runs again. A request-thread
hook holds its action's lock, so it must not call the server's ``request_*`` methods
for that action. A hook that raises, or returns something that is not a
:class:`Status`, makes the request answer a ``SkillError`` with the reason (the client
turns it into a FAILURE and a fault). A subclass's ``__init__`` must call
``super().__init__()``.

**Lease.** A server whose ``lease_s`` is set (``carve skills serve`` sets it for every
server it runs, :data:`DEFAULT_LEASE_S` unless its configuration says ``lease_s:``)
stops an action whose client is gone: every ``request_tick`` and ``request_status`` of
an action renews its lease, and an action still RUNNING ``lease_s`` [s] after its last
renewal is halted (its halt hooks run with the parameters of its last tick, as a halt
from its leaf would; the server logs it), and its status becomes HALTED. The next tick
of that action answers a ``SkillError`` that says so (once; the tick after starts it
again), so the tree learns it. A client that ticks, or asks the status of, each of its
RUNNING actions more often than ``lease_s`` keeps them (carve's leaves do, at every root
tick): ``lease_s`` must be longer than the tree's tick period. In-process servers
(``--skills local``) have no lease: their client cannot go away without them.

**Bounded state.** The server keeps one state per action that is active (RUNNING, or an
async routine not yet reported) and, besides, the ``max_actions`` most recently used
ones; the others are forgotten (their ``request_status`` answers IDLE, as for an action
never ticked). A new action when ``max_actions`` are active answers a ``SkillError``.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
import traceback
import weakref
from collections import OrderedDict
from typing import Any, Callable, Iterator, Mapping

from carve.runtime.elide import PRINTED, TRACED, elide
from carve.runtime.status import Status
from carve.skills.interface import (BT_ERROR, BT_FAILURE, BT_HALTED, BT_IDLE, BT_RUNNING, BT_SUCCESS, TO_WIRE,
                                    Action, SkillError, error_message, thrift)

logger = logging.getLogger(__name__)

Params = Mapping[str, str]

#: The lease ``carve skills serve`` gives its servers' actions, in [s].
DEFAULT_LEASE_S = 2.0
#: The most action states a server keeps besides the active ones.
MAX_ACTIONS = 1024
#: How long a halt waits for a tick of its action that has not answered, in [s].
TICK_WAIT_S = 0.2


class _ActionState:
    """What a server knows about one action. ``status`` is a ReturnStatus code."""

    __slots__ = ("lock", "status", "worker", "stop", "result", "error", "renewed", "lapsed", "params", "failed_hook",
                 "ticking_since", "overtaken", "halting")

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.status = BT_IDLE
        self.worker: threading.Thread | None = None
        self.stop = threading.Event()
        self.result: Status | None = None  # what the async routine returned, until reported
        self.error = ""  # why the async routine failed
        self.renewed = time.monotonic()  # when a tick or a status request last renewed the lease
        self.lapsed = False  # the lease lapsed and the action was halted; the next tick says so
        self.params: Params = {}  # those of the last tick, for a halt that comes with none
        self.failed_hook = ""  # the hook whose exception put the action in ERROR
        self.ticking_since: float | None = None  # monotonic() when the tick in progress began
        self.overtaken = 0  # halts that did not wait for a hung tick (its answer is then dropped)
        self.halting = threading.Lock()  # one such halt at a time


class TickServer:
    """A synchronous skill: override :meth:`on_tick` (and :meth:`on_halt` if needed).

    ``name`` appears in messages (``carve skills serve`` sets it to the registered
    name). ``service_name`` is the Thrift service the server speaks.
    """

    service_name = "BT_request"
    #: [s] a RUNNING action not ticked nor asked about for this long is halted (None: never).
    lease_s: float | None = None
    #: The most states of inactive actions kept (the least recently used are forgotten).
    max_actions: int = MAX_ACTIONS
    #: [s] how long a halt or a status request waits for a tick of the same action to answer
    #: before it goes ahead without it (less than the client's timeout, so the halt is answered).
    tick_wait_s: float = TICK_WAIT_S

    def __init__(self, name: str | None = None) -> None:
        self.name = name or type(self).__name__
        self._actions: OrderedDict[Action, _ActionState] = OrderedDict()
        self._actions_lock = threading.Lock()
        self._reaper: threading.Thread | None = None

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
        with self._locked(action, create=True) as (state, _):
            assert state is not None
            if self._lease_lapsed(state):
                self._lapse(state, action)
            if state.lapsed:
                state.lapsed = False
                state.renewed = time.monotonic()
                raise SkillError(f"{self.name}: {_described(action)} was halted: its lease lapsed (no tick nor status "
                                 f"request for {self.lease_s} s); the next tick starts it again")
            state.params = params or {}
            overtaken = state.overtaken
            state.ticking_since = time.monotonic()
            try:
                status = self._tick(state, action, state.params)
            except SkillError:
                if state.overtaken != overtaken:
                    state.status = BT_HALTED
                raise
            finally:
                state.ticking_since = None
                state.renewed = time.monotonic()
            if state.overtaken != overtaken:
                self._drop_late_answer(state, action, status)
            return TO_WIRE[status]

    def _drop_late_answer(self, state: _ActionState, action: Action, status: Status) -> None:
        """A tick answered after a halt that did not wait for it (``state.lock`` held): its
        answer is dropped; what it started after the halt is halted. Raises the SkillError that says so."""
        again = ""
        if self._active(state):
            try:
                self._halt(state, action, state.params)
                again = "; what it started was halted again"
            except SkillError as exc:
                again = f"; what it started could not be halted again: {error_message(exc)}"
        state.status = BT_HALTED
        logger.warning("%s: a tick of %s answered %s after its action was halted: dropped%s", self.name,
                       _described(action), status.name, again)
        raise SkillError(f"{self.name}: this tick of {_described(action)} answered {status.name} after the action "
                         f"was halted; the answer is dropped{again}")

    def request_tick_timed(self, target: Any, params: dict[str, str] | None = None) -> Any:
        """``request_tick`` with the server's clock [ns] when it began and answered."""
        received_ns = time.time_ns()
        status = self.request_tick(target, params)
        return thrift.TickReply(status, received_ns, time.time_ns())

    def request_halt(self, target: Any, params: dict[str, str] | None = None) -> int:
        action = Action.of(target)
        with self._locked(action, create=False, wait_s=self.tick_wait_s) as (state, locked):
            if state is not None:
                state.lapsed = False  # the client knows it is over
                if not locked:
                    self._overtake(state, action, params or state.params, "its halt came")
                elif self._active(state):
                    self._halt(state, action, params or state.params)
                    state.status = BT_HALTED
        return BT_HALTED

    def request_status(self, target: Any) -> int:
        """The action's state: IDLE (never ticked, or forgotten), RUNNING, SUCCESS, FAILURE, HALTED or
        ERROR. Renews the action's lease (or halts it first if it has lapsed). While a tick of the
        action has not answered, the state its last answer left (after ``tick_wait_s``)."""
        action = Action.of(target)
        with self._locked(action, create=False, wait_s=self.tick_wait_s) as (state, locked):
            if state is None:
                return BT_IDLE
            if not locked:
                return state.status
            if self._lease_lapsed(state):
                self._lapse(state, action)
            else:
                state.renewed = time.monotonic()
            return state.status

    def request_initialize(self) -> bool:
        return True

    def request_terminate(self) -> bool:
        """Halts every RUNNING action (as a halt from its leaf would), whatever some halts raise.

        Answers True when every halt succeeded; else, once all were tried, a SkillError
        naming each action that could not be halted and why.
        """
        with self._actions_lock:
            running = [action for action, state in self._actions.items() if self._active(state)]
        failures = []
        for action in running:
            try:
                self.request_halt(action.struct())
            except Exception as exc:
                message = error_message(exc) if isinstance(exc, SkillError) else f"{type(exc).__name__}: {exc}"
                logger.warning("%s: terminate could not halt %s: %s", self.name, _described(action), message)
                failures.append(f"{_described(action)}: {message}")
        if failures:
            raise SkillError(f"{self.name}: terminate halted {len(running) - len(failures)} of {len(running)} running "
                             f"actions; {len(failures)} could not be halted: " + "; ".join(failures))
        return True

    def actions(self) -> int:
        """How many action states the server keeps."""
        with self._actions_lock:
            return len(self._actions)

    # -- machinery ----------------------------------------------------------------------

    @contextlib.contextmanager
    def _locked(self, action: Action, create: bool,
                wait_s: float | None = None) -> Iterator[tuple[_ActionState | None, bool]]:
        """The state of ``action`` (None if it has none and not ``create``) and whether its lock
        is held: always, unless ``wait_s`` [s] passed and a tick in progress still holds it."""
        while True:
            state = self._state(action, create)
            if state is None:
                yield None, False
                return
            if not state.lock.acquire(timeout=-1 if wait_s is None else wait_s):
                yield state, False
                return
            try:
                if self._actions.get(action) is state:  # else it was forgotten meanwhile: look again
                    yield state, True
                    return
            finally:
                state.lock.release()

    def _overtake(self, state: _ActionState, action: Action, params: Params, why: str) -> None:
        """Halts ``action`` beside its tick that has not answered (``state.lock`` held by that tick)."""
        with state.halting:
            state.overtaken += 1
            since = state.ticking_since
            if since is None and not self._active(state):
                return  # the tick answered meanwhile, and left nothing to halt
            waited = f"{time.monotonic() - since:.2f} s" if since is not None else "long"
            logger.warning("%s: a tick of %s had not answered for %s when %s: halting it without waiting",
                           self.name, _described(action), waited, why)
            self._halt(state, action, params)
            state.status = BT_HALTED

    def _state(self, action: Action, create: bool) -> _ActionState | None:
        with self._actions_lock:
            state = self._actions.get(action)
            if state is not None:
                self._actions.move_to_end(action)
                return state
            if not create:
                return None
            self._forget_old()
            state = self._actions[action] = _ActionState()
        if self.lease_s is not None and self._reaper is None:
            self._start_reaper()
        return state

    def _forget_old(self) -> None:
        """With ``_actions_lock`` held: forgets the least recently used inactive states beyond
        ``max_actions``; a SkillError when there is no room for one more."""
        excess = len(self._actions) - self.max_actions + 1
        if excess <= 0:
            return
        victims: list[tuple[Action, _ActionState]] = []
        for action, state in self._actions.items():  # the least recently used first
            if len(victims) == excess:
                break
            if state.lock.acquire(blocking=False):  # else in use
                if self._active(state):
                    state.lock.release()
                else:
                    victims.append((action, state))  # its lock stays held until it is gone
        for action, state in victims:
            del self._actions[action]
            state.lock.release()
        if len(victims) < excess:
            raise SkillError(f"{self.name}: {len(self._actions)} actions are active at once, the most it keeps "
                             f"({self.max_actions}); halt some first")

    def _lease_lapsed(self, state: _ActionState) -> bool:
        return (self.lease_s is not None and not state.lapsed and self._active(state)
                and time.monotonic() - state.renewed > self.lease_s)

    def _lapse(self, state: _ActionState, action: Action) -> None:
        """Halts ``action``, whose lease lapsed (``state.lock`` held); logs it, never raises."""
        idle_s = time.monotonic() - state.renewed
        state.lapsed = True
        try:
            self._halt(state, action, state.params)
            state.status = BT_HALTED
        except Exception as exc:
            message = error_message(exc) if isinstance(exc, SkillError) else f"{type(exc).__name__}: {exc}"
            logger.warning("%s: the lease of %s lapsed (nothing for %.2f s, the lease is %s s) and its halt "
                           "failed: %s", self.name, _described(action), idle_s, self.lease_s, message)
            return
        logger.warning("%s: the lease of %s lapsed (nothing for %.2f s, the lease is %s s): halted it", self.name,
                       _described(action), idle_s, self.lease_s)

    def _start_reaper(self) -> None:
        with self._actions_lock:
            if self._reaper is not None:
                return
            self._reaper = threading.Thread(target=_reap, args=(weakref.ref(self),), name=f"{self.name} leases",
                                            daemon=True)
        self._reaper.start()

    def _reap_lapsed(self) -> None:
        """Halts every action whose lease lapsed, or whose tick has not answered for ``lease_s``
        (its client gave up long ago; the reaper thread's round)."""
        with self._actions_lock:
            states = [(action, state) for action, state in self._actions.items()
                      if self._lease_lapsed(state) or self._hung(state)]
        for action, state in states:
            if state.lock.acquire(blocking=False):  # else a request holds it, and renews the lease
                try:
                    if self._lease_lapsed(state):
                        self._lapse(state, action)
                finally:
                    state.lock.release()
            elif self._hung(state) and not state.lapsed:
                state.lapsed = True
                try:
                    self._overtake(state, action, state.params, f"its lease of {self.lease_s} s lapsed")
                except SkillError as exc:
                    logger.warning("%s: the halt of %s, whose tick hung, failed: %s", self.name, _described(action),
                                   error_message(exc))

    def _hung(self, state: _ActionState) -> bool:
        """A tick of the action has been in progress for longer than the lease."""
        since = state.ticking_since
        return self.lease_s is not None and since is not None and time.monotonic() - since > self.lease_s

    def _active(self, state: _ActionState) -> bool:
        """Whether a halt has something to stop: a RUNNING action, or one whose tick raised
        (it may have started the robot before it did: its halt must still stop it; a halt
        that raised is not tried again by itself)."""
        return state.status == BT_RUNNING or (state.status == BT_ERROR and state.failed_hook == "on_tick")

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
            state.failed_hook = hook
            raise SkillError(self._raised(hook, exc)) from None

    def _raised(self, hook: str, exc: Exception) -> str:
        """Says what a hook's exception was (a SkillError's own message), and logs others."""
        if isinstance(exc, SkillError):
            return elide(error_message(exc), TRACED)
        frames = "".join(traceback.format_tb(exc.__traceback__))
        logger.warning("%s.%s raised\nTraceback (most recent call last):\n%s%s: %s", self.name, hook, frames,
                       type(exc).__name__, elide(str(exc), PRINTED))  # a skill's message may be any size
        return elide(f"{self.name}: {hook} raised {type(exc).__name__}: {exc}", TRACED)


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


def _described(action: Action) -> str:
    return f"the action {action.action_id} (target '{action.target}', resources '{action.resources}')"


def _reap(server_ref: weakref.ReferenceType[TickServer]) -> None:
    """The reaper thread: halts lapsed actions until its server is gone."""
    while True:
        server = server_ref()
        if server is None:
            return
        if server.lease_s is None:
            server._reaper = None  # a lease given again starts another
            return
        pause_s = max(0.01, min(0.25, server.lease_s / 8))
        try:
            server._reap_lapsed()
        except Exception:  # never let the thread die: a lapsed lease would then halt nothing
            logger.exception("%s: the lease reaper failed a round", server.name)
        del server
        time.sleep(pause_s)
