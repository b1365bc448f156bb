"""Perception and speech that take a fixed time: the part of the robot services that the
kinematic and the MuJoCo robot share.

A robot owns one :class:`TimedPerception` and one :class:`TimedSpeech`, hands them out as
its ``perception`` and ``speech`` services, and calls their ``advance(elapsed)`` once per
step of its own time, in the unit it counts time in (seconds for the kinematic robot,
physics steps for the MuJoCo robot); ``duration`` is in that unit too. What a finished
detection sees is the robot's to say (``sees``). Every call takes the robot's ``lock``.
"""

from __future__ import annotations

import threading
from typing import Callable

#: A remainder below this is zero (sums of 0.1 s are inexact).
_EPSILON = 1e-9


class TimedPerception:
    """The :class:`~carve.skills.seed.services.Perception` service: a detection of an
    object ends ``duration`` after it started and then saw what ``sees(obj)`` said."""

    def __init__(self, lock: threading.RLock, duration: float, sees: Callable[[str], bool]) -> None:
        self._lock = lock
        self._duration = duration
        self._sees = sees
        self._object: str | None = None  # the object of the running detection
        self._left = 0.0
        self._seen: dict[str, bool] = {}

    def look_for(self, obj: str) -> None:
        with self._lock:
            self._object, self._left = obj, self._duration

    def searching(self) -> bool:
        with self._lock:
            return self._object is not None

    def visible(self, obj: str) -> bool:
        with self._lock:
            return self._seen.get(obj, False)

    def stop(self) -> None:
        with self._lock:
            self._object = None

    def advance(self, elapsed: float) -> None:
        """Time moves on by ``elapsed`` (the robot's unit)."""
        with self._lock:
            if self._object is None:
                return
            self._left -= elapsed
            if self._left <= _EPSILON:
                obj, self._object = self._object, None
                self._seen[obj] = self._sees(obj)


class TimedSpeech:
    """The :class:`~carve.skills.seed.services.Speech` service: a request for help is
    said to the end ``duration`` after it started."""

    def __init__(self, lock: threading.RLock, duration: float) -> None:
        self._lock = lock
        self._duration = duration
        self._left: float | None = None  # while something is being said
        self._asked = False

    def ask_for_help(self, text: str) -> None:
        with self._lock:
            self._left = self._duration

    def speaking(self) -> bool:
        with self._lock:
            return self._left is not None

    def help_asked(self) -> bool:
        with self._lock:
            return self._asked

    def stop(self) -> None:
        with self._lock:
            self._left = None

    def advance(self, elapsed: float) -> None:
        """Time moves on by ``elapsed`` (the robot's unit)."""
        with self._lock:
            if self._left is None:
                return
            self._left -= elapsed
            if self._left <= _EPSILON:
                self._left = None
                self._asked = True
