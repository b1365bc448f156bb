"""The signals that stop a run as Ctrl-C does, and the base of their handlers."""

from __future__ import annotations

import signal
import threading
from types import FrameType

#: The signals that stop a run as Ctrl-C does, and the reason each gives.
STOP_SIGNALS: dict[signal.Signals, str] = {signal.SIGINT: "interrupted (Ctrl-C)",
                                           signal.SIGTERM: "terminated (SIGTERM)",
                                           signal.SIGHUP: "hung up (SIGHUP)"}


class OnStopSignals:
    """While a ``with`` block runs on the main thread, :data:`STOP_SIGNALS` call
    :meth:`on_signal` with their reason; the handlers before are restored after the block.
    Elsewhere than on the main thread nothing is installed (Python delivers signals to
    the main thread only).

    :meth:`on_signal` runs inside the signal handler, between two bytecodes of whatever
    the main thread was doing: it must only note a request (or raise to interrupt), never
    block or take a lock the interrupted code may hold.
    """

    def __enter__(self) -> OnStopSignals:
        self._previous: dict[signal.Signals, object] = {}
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.on_signal(STOP_SIGNALS.get(signal.Signals(signum), f"signal {signum}"))

    def on_signal(self, reason: str) -> None:
        raise NotImplementedError

    def __exit__(self, *exc: object) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous if previous is not None else signal.SIG_DFL)  # type: ignore[arg-type]
        self._previous = {}
