"""``carve monitor groot2://HOST:PORT TREE.xml PROPS.yaml``: a running BT.CPP 4 executor, monitored live.

1. FULLTREE: the executor's tree must be TREE.xml, node for node in BT.CPP's uid order
   (:mod:`.structure`); else a clear error and exit code 2.
2. TOGGLE_RECORDING ``start``, then STATUS. A tree whose nodes are all IDLE is followed
   from its next root tick; one attached while it runs is followed from its next run
   (the memory of its nodes, a Sequence's current child, cannot be read), after the root
   finished or was halted.
3. GET_TRANSITIONS (and BLACKBOARD, when there are contracts or properties) every
   ``--poll-ms`` on a thread of its own (:mod:`.poller`); the transitions are cut into
   root ticks (:mod:`.steps`), each replayed on carve's engine and checked against the
   stream (:mod:`.follow`).
4. Every tick goes to the same monitors as ``carve run``'s
   (:class:`~carve.runtime.monitoring.run_monitor.RunMonitor`: contracts, properties,
   resource exclusion), and to the same JSON-lines trace (``--trace-out``), which
   ``carve replay`` steps through the model.
5. It ends when the root returns SUCCESS or FAILURE, when the executor halts the tree,
   after ``--duration-s``, on Ctrl-C/SIGTERM/SIGHUP (the summary is printed), at the
   first violation with ``--on-violation stop``, or when the stream cannot be followed:
   transitions lost (1,000 recorded between two polls, BT.CPP's bound), a tick carve's
   model of BT.CPP does not reproduce, the executor gone.

What the monitors can and cannot know (said in the summary's notes):

- a **tick** is a burst of transitions: the ticks that changed no status are not in the
  stream, and not monitored (the summary estimates how many there were, from the time
  between bursts and ``--period-ms``). Bounds in ticks (``within``, a contract's
  ``max_ticks``) count the ticks seen: a violation is real, as at least that many ticks
  passed; a contract's ``min_ticks`` is not checked (fewer RUNNING answers may be seen
  than were given). Timers (Delay, Timeout) read the executor's clock: the time of the
  tick's first transition since the first tick's;
- what every node did in a tick (``ticked``, ``started``, ``skipped``, ``halted``) is
  carve's replay of it, kept only when it leaves every node as the stream does: a
  SKIPPED node, a condition answering the same again, leave no transition of their own;
- the **world** is not observed (the protocol carries node statuses and blackboard
  entries only): a formula or contract effect over a world variable stays pending, with
  the reason, never violated nor satisfied;
- **blackboard** values are sampled between polls, not at the end of each tick: a value
  that was set and overwritten between two polls is not seen, and one written by a tick
  that changed no status is seen at the first tick after the sample.

Exit codes: 0 no monitor violated and the stream followed to its end; 1 some monitor
violated; 2 bad input (a file that does not load, the executor's tree differs, no
executor answers); 3 no violation, but the stream could not be followed to the end
(the verdicts hold for the ticks followed).
"""

from __future__ import annotations

import dataclasses
import queue
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Sequence

from carve.errors import CarveError
from carve.groot2 import DEFAULT_PORT, zmq_missing
from carve.groot2.instances import instances
from carve.groot2.protocol import ProtocolError, RequestType, Transition, decode_statuses, split_status_byte
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.model.world import Kind
from carve.monitor.client import Groot2Client, NoAnswer, Refused
from carve.monitor.follow import Follower, StreamMismatch
from carve.monitor.poller import Batch, Poller
from carve.monitor.steps import ObservedStep, Segmenter, unseen_ticks
from carve.monitor.structure import check_same_tree
from carve.monitor.unpack import Unpacked
from carve.runtime.elide import printable
from carve.runtime.executor import TickRecord
from carve.runtime.stop_signals import OnStopSignals
from carve.runtime.machine import TickMode
from carve.runtime.monitoring.facts import Answer
from carve.runtime.monitoring.run_monitor import MonitorSettings, RunMonitor
from carve.runtime.monitoring.verdicts import PENDING, VIOLATED, Violation
from carve.runtime.state import TreeState, Value
from carve.runtime.status import FAILURE, IDLE, RUNNING, SUCCESS
from carve.runtime.trace import Trace, TraceStep, TraceWriter, format_step

POLICIES = ("log", "stop")
SCHEME = "groot2://"
#: A burst that does not replay as one tick is tried as ticks cut at its longest pauses, this many times deep...
MAX_SPLITS = 3
#: ...at pauses of at least this long, in [us] (within one tick, setStatus calls are microseconds apart).
MIN_PAUSE_US = 500


@dataclass(frozen=True)
class MonitorOptions:
    """What ``carve monitor`` was asked (times in the names' units)."""

    address: str  # groot2://HOST:PORT
    tree: str
    properties: str
    period_ms: int = 100  # the executor's tick period
    gap_ms: float | None = None  # a tick boundary: transitions this far apart (default: half a period)
    poll_ms: float = 5.0
    duration_s: float | None = None
    trace_out: str | None = None
    on_violation: str = "log"
    exactly: bool = False
    semantics: str | None = None
    enums: tuple[str, ...] = ()
    timeout_s: float = 1.0  # every request
    quiet: bool = False


def parse_address(text: str) -> tuple[str, int]:
    """(host, port) of ``groot2://HOST[:PORT]`` (the scheme may be left out; the port defaults to 1667)."""
    rest = text[len(SCHEME):] if text.startswith(SCHEME) else text
    if "://" in rest or not rest:
        raise CarveError(f"'{text}' is not a Groot2 address", expected="groot2://HOST:PORT, e.g. "
                         f"groot2://127.0.0.1:{DEFAULT_PORT}", found=text)
    host, colon, port_text = rest.rpartition(":")
    if not colon:
        return rest, DEFAULT_PORT
    if not port_text.isdigit() or not 0 < int(port_text) < 65536 or not host:
        raise CarveError(f"'{text}' is not a Groot2 address", expected="groot2://HOST:PORT with a port from 1 "
                         "to 65535", found=text)
    return host.strip("[]"), int(port_text)


class Monitor:
    """One ``carve monitor`` (see the module's docstring): ``prepare()``, then ``execute()``."""

    def __init__(self, options: MonitorOptions, out: IO[str] | None = None, err: IO[str] | None = None) -> None:
        if options.on_violation not in POLICIES:
            raise CarveError(f"unknown --on-violation '{options.on_violation}'", choices=POLICIES)
        for flag, value in (("--period-ms", options.period_ms), ("--poll-ms", options.poll_ms),
                            ("--timeout", options.timeout_s)):
            if value <= 0:
                raise CarveError(f"{flag} must be positive", found=str(value))
        if options.gap_ms is not None and not 0 < options.gap_ms < options.period_ms:
            raise CarveError("--gap-ms cuts the transitions into ticks: it must be less than a period",
                             expected=f"0 < --gap-ms < --period-ms ({options.period_ms})", found=str(options.gap_ms))
        if options.duration_s is not None and options.duration_s <= 0:
            raise CarveError("--duration-s must be positive", found=str(options.duration_s))
        self.options = options
        self.host, self.port = parse_address(options.address)
        self.out = out or sys.stdout
        self.err = err or sys.stderr
        self.stop_reason = ""
        self._stop = threading.Event()
        self.notes: list[str] = []

    # -- inputs ----------------------------------------------------------------------------

    def prepare(self) -> None:
        from carve.model.contracts_yaml import load_enums
        from carve.model.enums import enums_from_options, with_enums
        from carve.model.properties_yaml import contract_paths, load_for_tree
        from carve.model.semantics import Semantics
        from carve.model.xml_loader import load_tree

        options = self.options
        missing = zmq_missing()
        if missing is not None:
            raise CarveError(missing.replace("--groot2", "carve monitor"))
        tree = load_tree(options.tree).with_semantics(Semantics.parse(options.semantics) if options.semantics
                                                      else None)
        if tree.semantics is Semantics.BTCPP_3_8:
            raise CarveError(f"{options.tree} is ticked with BT.CPP 3.8's semantics; Groot2Publisher is BT.CPP 4's",
                             expected="a BTCPP_format=\"4\" tree, or --semantics 4")
        declared = load_enums(*contract_paths(options.properties))
        self.tree: Tree = with_enums(tree, declared + enums_from_options(options.enums))
        self.mode = TickMode.for_semantics(self.tree.semantics, TickMode.EXACTLY if options.exactly else None)
        self.bound: BoundModel
        self.bound, props = load_for_tree(options.properties, self.tree)
        self.monitored = _without_lower_bounds(self.bound)
        if self.monitored != self.bound:
            self.notes.append("the contracts' min_ticks are not checked: a tick in which a leaf answered RUNNING "
                              "again and nothing changed is not in the stream, so fewer RUNNING answers may be seen "
                              "than were given")
        if any(p.within is not None for p in props.properties) or any(c.max_ticks is not None
                                                                       for _, c in self.bound.contracts):
            self.notes.append("bounds in ticks (within, max_ticks) count the ticks seen in the stream: a violation "
                              "is real (at least that many ticks passed), satisfied means within that many ticks "
                              "seen")
        self.property_list: Sequence[Property] = props.properties
        self.trace_path = options.trace_out or f"{Path(options.tree).stem}.monitor.jsonl"
        self._bool_entries = frozenset(v.name for v in self.bound.world.variables
                                       if v.blackboard and v.domain.kind is Kind.BOOL)

    # -- the run --------------------------------------------------------------------------

    def request_stop(self, reason: str) -> None:
        """Thread-safe, and safe from a signal handler: end after the step under way."""
        self.stop_reason = self.stop_reason or reason
        self._stop.set()

    def execute(self) -> int:
        options = self.options
        address = f"{SCHEME}{self.host}:{self.port}"
        client = Groot2Client(self.host, self.port, options.timeout_s)
        try:
            return self._execute(client, address)
        finally:
            client.close()

    def _connect(self, client: Groot2Client, address: str) -> tuple[float, list[int]]:
        """FULLTREE checked, recording started, STATUS read: (the recording's origin on this clock, kept statuses)."""
        try:
            xml = client.request(RequestType.FULLTREE)
            check_same_tree(self.tree, xml[0].decode("utf-8", "replace") if xml else "", self.options.tree, address)
            sent = time.monotonic()
            client.request(RequestType.TOGGLE_RECORDING, b"start")
            origin = (sent + time.monotonic()) / 2
            reply = client.request(RequestType.STATUS)
        except NoAnswer as exc:
            raise CarveError(f"no Groot2 publisher answers at {address}: {exc}",
                             expected="a BT.CPP 4 executor with a Groot2Publisher on that port (default 1667)") \
                from None
        except (Refused, ProtocolError) as exc:
            raise CarveError(f"{address} does not answer as a Groot2Publisher: {exc}") from None
        kept = [IDLE] * (len(self.tree.nodes) + 1)
        for uid, byte in decode_statuses(reply[0] if reply else b""):
            if 1 <= uid < len(kept):
                kept[uid] = split_status_byte(byte)[0]
        return origin, kept

    def _execute(self, client: Groot2Client, address: str) -> int:
        options, tree = self.options, self.tree
        origin, kept = self._connect(client, address)
        follower = Follower(tree, self.mode)
        running = any(status != IDLE for status in kept[1:])
        self._names = {instance.name: instance.scope for instance in instances(tree)}
        print(f"{address}: the executor runs {options.tree} ({len(tree.nodes)} nodes, the same uids); "
              + ("it is running: waiting for it to finish or halt, then following its next run"
                 if running else "following its next root tick"), file=self.err, flush=True)
        writer = TraceWriter(self.trace_path)
        writer.header(Trace(tree.files[0] if tree.files else options.tree, tree.main_tree_id, self.mode.value,
                            options.period_ms, properties=options.properties))

        def on_step(step: TraceStep) -> None:
            writer.step(step)
            if not options.quiet:
                print(_tick_line(step, self._tick_ms), file=self.out, flush=True)

        settings = MonitorSettings(options.period_ms, self.mode, False, options.period_ms / 1000, float("inf"))
        self.answers = _HeldAnswers()
        self.monitor = RunMonitor(tree, self.monitored, self.property_list, self.answers, None, None,  # type: ignore[arg-type]
                                  settings,
                                  on_step=on_step, on_violation=self._on_violation)
        gap_us = int((options.gap_ms if options.gap_ms is not None else options.period_ms / 2) * 1000)
        segmenter = Segmenter(tree.root.uid, gap_us)
        poller = Poller(client, origin, options.poll_ms / 1000,
                        ";".join(self._names) if self.bound.world.variables or self.property_list else "")
        self.follower, self.kept, self.waiting = follower, kept, running
        self.started = False
        self.outcome, self.lost = "", ""
        self.samples: list[tuple[int, dict[str, Value]]] = []
        self.previous_start_us: int | None = None
        self.origin_us: int | None = None
        self._tick_ms = 0  # the executor's clock at the tick being emitted [ms]
        self.held: tuple[TickRecord, list[Answer], tuple[TreeState, tuple[int, ...], int], tuple[Transition, ...]] | None = None
        self.steps_seen = self.unseen = 0
        deadline = time.monotonic() + options.duration_s if options.duration_s is not None else None
        start_wall = time.monotonic()
        poller.start()
        try:
            with _StopSignals(self):
                self._follow(poller, segmenter, deadline)
            if not self.lost:
                self._release()  # the last tick: nothing more came to join it
        finally:
            poller.stop()
            try:
                client.request(RequestType.TOGGLE_RECORDING, b"stop")
            except (NoAnswer, Refused, ProtocolError):
                pass
            outcome = self.outcome or ("LOST" if self.lost else "STOPPED")
            reason = self.lost or self.stop_reason or None
            writer.end(outcome, reason, follower.ticks)
            writer.close()
        self.wall_s = time.monotonic() - start_wall
        self.rounds, self.transitions = poller.rounds, poller.transitions
        return self._summary()

    def _follow(self, poller: Poller, segmenter: Segmenter, deadline: float | None) -> None:
        while not self.outcome and not self.lost:
            if self._stop.is_set():
                return
            if deadline is not None and time.monotonic() >= deadline:
                self.request_stop(f"--duration-s {self.options.duration_s:g} reached")
                return
            try:
                batch = poller.batches.get(timeout=0.05)
            except queue.Empty:
                batch = None
            if batch is not None:
                if batch.error is not None:
                    for step in segmenter.flush():
                        self._step(step)
                    if not self.outcome:
                        self.lost = f"the executor stopped answering: {batch.error}"
                    return
                self._sample(batch)
                if batch.zeroed:
                    self.lost = (f"the publisher's answer held {batch.zeroed} zeroed transitions (uid 0): lost "
                                 "(BT.CPP 4.8's GET_TRANSITIONS sizes its answer before it locks its buffer, so "
                                 "what is recorded meanwhile is overwritten)")
                if batch.full:
                    self.lost = (f"{len(batch.transitions)} transitions were recorded between two polls, the "
                                 "publisher's limit: older ones may have been dropped (poll more often: --poll-ms)")
                segmenter.add(batch.transitions)
            for step in segmenter.take(poller.publisher_now_us()):
                self._step(step)
                if self.outcome or self.lost or self._stop.is_set():
                    return

    def _sample(self, batch: Batch) -> None:
        if batch.blackboard is None:
            return
        entries: dict[str, Value] = {}
        engine = self.follower.engine
        for name, board in batch.blackboard.items():
            scope = self._names.get(name)
            if scope is None or not isinstance(board, dict):
                continue
            for key, value in board.items():
                converted = self._value(key, value, scope == 0)
                if converted is not None:
                    entries[engine.storage_key(key, scope)] = converted
        self.samples.append((batch.sampled_us, entries))

    def _value(self, key: str, value: Unpacked, root: bool) -> Value | None:
        """A blackboard value as carve reads it: scalars; a declared bool entry's 0 or 1 as false or true."""
        if isinstance(value, (bool, int, float, str)):
            if root and key in self._bool_entries and not isinstance(value, bool) and value in (0, 1):
                return bool(value)
            return value
        return None  # null (created, never written), or a structure carve's expressions do not read

    def _blackboard(self, after_us: int, before_us: int | None) -> None:
        """The executor's blackboard after the tick that ended at ``after_us``: the first sample
        taken after it (and before the next tick, at ``before_us``), when there is one."""
        for sampled_us, entries in self.samples:
            if sampled_us >= after_us and (before_us is None or sampled_us < before_us):
                self.follower.observe_blackboard(entries)
                break
        self.samples = [s for s in self.samples if s[0] >= after_us][-50:]

    # -- one step ----------------------------------------------------------------------------

    def _step(self, step: ObservedStep) -> None:
        if self.waiting:  # attached while the tree ran: follow its statuses until it is all IDLE
            for transition in step.transitions:
                self.kept[transition.uid] = transition.status
            if all(status == IDLE for status in self.kept[1:]):
                self.waiting = False
                print("the tree's run ended (its nodes are all IDLE): following its next run", file=self.err,
                      flush=True)
            return
        follower, monitor = self.follower, self.monitor
        if not self.started:
            self._blackboard(0, step.start_us)  # the entries before the first tick: the initial state's
            self._declared_initial()
            monitor.state = follower.state
            monitor.start()
            self._note_unobserved()
            self.started = True
        try:
            self._unseen_before(step)
            self.steps_seen += 1
            root = self.tree.root.uid
            root_moves = [t.status for t in step.transitions if t.uid == root]
            if root_moves and root_moves[-1] == IDLE and SUCCESS not in root_moves and FAILURE not in root_moves:
                self._halted(step)
                return
            self._ticks(step.transitions)
        except StreamMismatch as exc:
            self._release()  # it replayed alone: only what came after it does not
            self.lost = (f"tick {follower.ticks + 1} (at {step.start_us / 1000:.1f} ms of the recording) does not "
                         f"replay on carve's model of BT.CPP: {exc}")
        self.previous_start_us = step.start_us

    def _ticks(self, transitions: Sequence[Transition], splits: int = MAX_SPLITS) -> None:
        """One tick; when it does not replay and its transitions have a pause in them, two ticks cut
        at the longest pause (a late tick came closer than ``--gap-ms`` to the one before)."""
        try:
            self._replay(transitions)
        except StreamMismatch:
            pauses = [transitions[i + 1].time_us - transitions[i].time_us for i in range(len(transitions) - 1)]
            if splits <= 0 or not pauses or max(pauses) < MIN_PAUSE_US:
                raise
            cut = pauses.index(max(pauses)) + 1
            self._ticks(transitions[:cut], splits - 1)
            self._ticks(transitions[cut:], splits - 1)

    def _replay(self, transitions: Sequence[Transition]) -> None:
        """Replays a tick and holds it until the next one replays too: a tick the executor was
        interrupted in (a pause longer than the gap) comes as two bursts, and the second does not
        replay alone; the two are then replayed as one tick, before the monitors saw the first."""
        follower = self.follower
        before = follower.snapshot()
        try:
            record = follower.tick(transitions, transitions[0].time_us / 1e6, self._clock_ms(transitions[0]))
        except StreamMismatch as exc:
            if self.held is None:
                raise
            _, _, held_before, held_transitions = self.held
            joined = tuple(held_transitions) + tuple(transitions)
            follower.restore(held_before)
            try:
                record = follower.tick(joined, joined[0].time_us / 1e6, self._clock_ms(joined[0]))
            except StreamMismatch:
                follower.restore(before)
                raise exc from None
            answers = follower.recording.take()
            self._blackboard(joined[-1].time_us, None)
            self.held = (dataclasses.replace(record, state=follower.state), answers, held_before, joined)
            self._release_if_done()
            return
        self._release()
        answers = follower.recording.take()
        self._blackboard(transitions[-1].time_us, None)  # the executor's entries: what the monitors read
        self.held = (dataclasses.replace(record, state=follower.state), answers, before, tuple(transitions))
        self._release_if_done()

    def _release_if_done(self) -> None:
        assert self.held is not None
        if self.held[0].result.status in (SUCCESS, FAILURE):
            self.outcome = self.held[0].result.status.name
            self._release()

    def _release(self) -> None:
        """The held tick to the monitors."""
        if self.held is not None:
            record, answers, _, _ = self.held
            self.held = None
            self._tick_ms = record.time_ms
            self.answers.next = answers
            self.monitor.on_tick(record)

    def _declared_initial(self) -> None:
        """The typed blackboard entries the executor has not set yet start at their declared
        initial value, as ``carve verify`` assumes (only those with one initial value)."""
        follower = self.follower
        present = dict(follower.state.blackboard)
        missing = {follower.engine.storage_key(v.name): v.initial[0] for v in self.bound.world.variables
                   if v.blackboard and len(v.initial) == 1 and follower.engine.storage_key(v.name) not in present}
        if missing:
            follower.state = follower.state.with_entries(missing)
            shown = ", ".join(f"{name}={_show(value)}" for name, value in sorted(missing.items()))
            self.notes.append(f"not in the executor's blackboard before its first tick, so read as declared until "
                              f"it sets them: {shown}")

    def _unseen_before(self, step: ObservedStep) -> None:
        """Counts (for the summary only) the ticks between the last step and this one that changed
        nothing, were the executor ticking every period: they are not monitored (see the module's docstring)."""
        previous = self.previous_start_us
        if previous is not None and self.follower.kept[self.tree.root.uid] == RUNNING:
            self.unseen += unseen_ticks(previous, step.start_us, self.options.period_ms * 1000)

    def _clock_ms(self, first: Transition) -> int:
        """The executor's clock at a tick, [ms] since its first tick followed: what carve's timers read."""
        if self.origin_us is None:
            self.origin_us = first.time_us
        return (first.time_us - self.origin_us) // 1000

    def _halted(self, step: ObservedStep) -> None:
        """The executor halted the tree (``haltTree``), maybe right after a tick in the same burst."""
        transitions = step.transitions
        last_tick = max((i for i, t in enumerate(transitions) if t.status != IDLE), default=-1)
        root_idle = max(i for i, t in enumerate(transitions) if t.uid == self.tree.root.uid)
        problem: StreamMismatch | None = None
        self._release()
        for cut in ([0] if last_tick < 0 else range(last_tick + 1, root_idle + 1)):
            before = self.follower.snapshot()
            try:
                if cut:
                    self._replay(transitions[:cut])
                events = self.follower.halt(transitions[cut:], step.end_us / 1e6)
                break
            except StreamMismatch as exc:
                self.held = None
                self.follower.restore(before)
                self.follower.recording.take()
                problem = problem or exc
        else:
            raise problem or StreamMismatch("the halt does not replay")
        self._release()
        self.answers.next = self.follower.recording.take()
        self.monitor.on_halt(self.follower.ticks, events)
        self.outcome = "HALTED"
        self.stop_reason = "the executor halted the tree"

    def _on_violation(self, events: list[Violation]) -> None:
        for event in events:
            print(f"       !! {event.shown()}", file=self.out, flush=True)
        if self.options.on_violation == "stop":
            self.request_stop(f"--on-violation stop: {events[0].monitor} violated at tick {events[0].tick}")

    def _note_unobserved(self) -> None:
        unobserved = self.monitor.unobserved()
        if unobserved:
            self.notes.append(f"the world ({', '.join(unobserved)}) is not observed through the Groot2 protocol "
                              "(node statuses and blackboard entries only): what reads it stays pending")

    # -- the end -------------------------------------------------------------------------------

    def _summary(self) -> int:
        out, monitor = self.out, self.monitor
        follower = self.follower
        verdicts = list(monitor.board.verdicts.values())
        counts = {state: sum(v.state == state for v in verdicts) for state in ("satisfied", PENDING, VIOLATED)}
        if self.outcome in ("SUCCESS", "FAILURE"):
            how = f"the root returned {self.outcome}"
        elif self.outcome == "HALTED":
            how = "the executor halted the tree"
        elif self.lost:
            how = "the stream could not be followed further"
        elif not self.started:
            how = "the tree did not start a run" + (" (it was still running its earlier one)" if self.waiting else "")
        else:
            how = f"stopped: {self.stop_reason or 'stopped'}"
        unseen = f"; about {self.unseen} more changed nothing, were it ticked every {self.options.period_ms} ms" \
            if self.unseen else ""
        print(f"\nfollowed {follower.ticks} ticks (those the stream shows{unseen}): {how}; {self.transitions} "
              f"transitions in {self.rounds} polls over {self.wall_s:.1f} s", file=out)
        if self.lost:
            print(f"not followed to the end: {printable(self.lost)}", file=out)
        print(f"monitors: {counts['satisfied']} satisfied, {counts[VIOLATED]} violated, {counts[PENDING]} pending",
              file=out)
        for verdict in verdicts:
            print(verdict.summary_line(), file=out)
        for note in self.notes:
            print(f"note: {note}", file=out)
        print(f"trace: {self.trace_path} (carve replay {self.trace_path})", file=out)
        code = 1 if monitor.board.violated() else 3 if self.lost else 0
        meaning = {0: "no monitor was violated", 1: "a monitor was violated",
                   3: "no monitor was violated in the ticks followed, but the stream was not followed to its end"}
        print(f"exit code {code}: {meaning[code]}", file=out, flush=True)
        return code


def _tick_line(step: TraceStep, at_ms: int) -> str:
    """``   3 @200ms RUNNING a:S b:R``: the tick, when it started on the executor's clock, what it did."""
    if step.tick == 0:
        board = ", ".join(f"{k}={_show(v)}" for k, v in step.blackboard)
        return "   0 initial state" + (f": {printable(board)}" if board else "")
    text = format_step(step)
    return f"{step.tick:>4} @{at_ms}ms {text[len(str(step.tick)) + 1:]}" + (" (halt)" if step.root == "IDLE" else "")


class _StopSignals(OnStopSignals):
    """On the main thread, SIGINT, SIGTERM and SIGHUP end the monitor after the step under way, with the summary."""

    def __init__(self, monitor: Monitor) -> None:
        self.monitor = monitor

    def on_signal(self, reason: str) -> None:
        self.monitor.request_stop(reason)


def monitor_command(options: MonitorOptions, out: IO[str] | None = None, err: IO[str] | None = None) -> int:
    """``carve monitor``: the exit code (a CarveError propagates: exit code 2)."""
    monitor = Monitor(options, out, err)
    monitor.prepare()
    return monitor.execute()


class _HeldAnswers:
    """What the monitors take as the leaf calls of the tick they are given: the held tick's."""

    def __init__(self) -> None:
        self.next: list[Answer] = []

    def take(self) -> list[Answer]:
        answers, self.next = self.next, []
        return answers


def _without_lower_bounds(bound: BoundModel) -> BoundModel:
    """``bound`` with every contract's ``min_ticks`` 0: the stream cannot show that many RUNNING answers."""
    contracts = tuple((uid, dataclasses.replace(c, min_ticks=0) if c.min_ticks else c) for uid, c in bound.contracts)
    return dataclasses.replace(bound, contracts=contracts)


def _show(value: Value) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)
