"""The executor's stream, read on a thread of its own: GET_TRANSITIONS and BLACKBOARD every ``poll_s``.

BT.CPP's publisher keeps at most 1,000 transitions between two GET_TRANSITIONS (older
ones are dropped), so they are asked for often and at a steady pace, on a thread that
does nothing else: the monitors' work never delays a request. Each answer is queued as
a :class:`Batch`; a batch of exactly 1,000 transitions says that some may be lost
(``full``). Blackboard samples are timed on the publisher's clock (microseconds since
recording started), from the midpoint of the request and its reply, offset by the
midpoint of the ``start`` request that began the recording: off by at most half a round
trip.

The BLACKBOARD request names the subtree instances (``Main;Main/fetch``...); the answer
maps each to its entries. A sample is taken right after the transitions of the same
round: it shows the blackboard between two ticks unless the executor ticked in between.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass

from carve.groot2.protocol import ProtocolError, RequestType, Transition, decode_transitions
from carve.monitor.client import Groot2Client, NoAnswer, Refused
from carve.monitor.unpack import UnpackError, Unpacked, unpack

#: BT.CPP's bound on the transitions kept between two requests.
MAX_TRANSITIONS = 1000
#: Requests in a row without an answer before the executor is taken as gone.
MISSED_ANSWERS = 3


@dataclass(frozen=True, slots=True)
class Batch:
    """One round of requests: the transitions since the last round, and a blackboard sample."""

    transitions: tuple[Transition, ...]
    full: bool  # exactly MAX_TRANSITIONS: older ones may have been dropped
    blackboard: dict[str, Unpacked] | None  # instance name -> its entries (None: not asked, or no answer)
    sampled_us: int  # when the sample was taken, on the publisher's clock
    error: str | None = None  # the executor is gone (the last batch)
    #: transitions of uid 0 (no node has it): zeroed in the answer, lost. BT.CPP 4.8's GET_TRANSITIONS
    #: sizes its answer before it locks the buffer; what is recorded in between is overwritten with zeros
    zeroed: int = 0


class Poller:
    """Polls ``client`` every ``poll_s`` [s] until :meth:`stop`; ``blackboards``: the instance names to ask for ("" : none)."""

    def __init__(self, client: Groot2Client, origin_s: float, poll_s: float, blackboards: str) -> None:
        self.client = client
        self.origin_s = origin_s  # time.monotonic() when recording started on the publisher
        self.poll_s = poll_s
        self.blackboards = blackboards.encode("utf-8")
        self.batches: queue.Queue[Batch] = queue.Queue()
        self.rounds = 0
        self.transitions = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="carve monitor poller", daemon=True)

    def publisher_now_us(self) -> int:
        return int((time.monotonic() - self.origin_s) * 1e6)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def _run(self) -> None:
        missed = 0
        next_s = time.monotonic()
        while not self._stop.is_set():
            try:
                batch = self._round()
                missed = 0
            except NoAnswer as exc:
                missed += 1
                if missed >= MISSED_ANSWERS:
                    self.batches.put(Batch((), False, None, self.publisher_now_us(), f"{exc} ({missed} times in a row)"))
                    return
                continue
            except (Refused, ProtocolError, UnpackError) as exc:
                self.batches.put(Batch((), False, None, self.publisher_now_us(), f"{type(exc).__name__}: {exc}"))
                return
            self.rounds += 1
            self.transitions += len(batch.transitions)
            self.batches.put(batch)
            next_s += self.poll_s
            delay = next_s - time.monotonic()
            if delay > 0:
                self._stop.wait(delay)
            else:
                next_s = time.monotonic()  # behind: no burst of requests to catch up

    def _round(self) -> Batch:
        reply = self.client.request(RequestType.GET_TRANSITIONS)
        transitions = tuple(decode_transitions(reply[0] if reply else b""))
        board: dict[str, Unpacked] | None = None
        sampled_us = self.publisher_now_us()
        if self.blackboards:
            sent_s = time.monotonic()
            answer = self.client.request(RequestType.BLACKBOARD, self.blackboards)
            sampled_us = int(((sent_s + time.monotonic()) / 2 - self.origin_s) * 1e6)
            value = unpack(answer[0]) if answer else None
            board = value if isinstance(value, dict) else {}
        zeroed = sum(1 for t in transitions if t.uid == 0)
        return Batch(tuple(t for t in transitions if t.uid != 0), len(transitions) >= MAX_TRANSITIONS, board,
                     sampled_us, zeroed=zeroed)
