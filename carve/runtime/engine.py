"""The step function: one root tick of a tree over explicit state.

``Engine(tree).step(state, leaves, mode)`` loads ``state``, ticks the root once the
way BT.CPP's ``tickOnce``/``tickExactlyOnce`` does, and returns the new state with the
leaf events of each pass. The engine is reusable and keeps nothing between calls that a
caller could observe: the same (state, leaf results) always give the same answer.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from carve.errors import CarveError
from carve.model.ir import Node, Tree
from carve.model.semantics import Semantics
from carve.runtime.blackboard import ScopeResolver
from carve.runtime.machine import HALTED, EndlessTick, LeafEvent, Leaves, Machine, TickError, TickMode
from carve.runtime.nodes.base import Runner
from carve.runtime.nodes.entry_updates import count_writes
from carve.runtime.nodes.leaves import ExternalLeafRunner
from carve.runtime.nodes.timers import TimerRunner
from carve.runtime.registry import runner_factory, semantics_of
from carve.runtime.state import TreeState, Value
from carve.runtime.status import FAILURE, RUNNING, SKIPPED, SUCCESS, Status

_STATUSES = tuple(Status)
_OUTCOME = {int(Status.SUCCESS): "S", int(Status.FAILURE): "F", int(Status.RUNNING): "R", HALTED: "H"}


RawEvents = tuple[tuple[int, int], ...]


@dataclass(frozen=True, slots=True)
class TickResult:
    """What one root tick did: the root's status and the leaf events of each pass.

    Events are kept as ``(uid, code)`` pairs and named only when asked for, so that a
    tick of a large tree does not pay for objects nobody reads.
    """

    status: Status
    raw_passes: tuple[RawEvents, ...]
    names: Mapping[int, str] = field(compare=False, repr=False, default_factory=dict)
    #: With an observing engine: every node return (uid, status) and every halt of a
    #: RUNNING node (uid), in order; empty otherwise.
    returned: tuple[tuple[int, int], ...] = ()
    halted: tuple[int, ...] = ()
    #: With an engine observing starts too: the nodes whose own tick ran while they were
    #: IDLE, in order, and for each leaf tick event of ``raw_passes`` (halts aside),
    #: whether it found the leaf IDLE.
    started: tuple[int, ...] = ()
    leaf_starts: tuple[bool, ...] = ()
    observed: bool = False  # made by an observing engine
    #: With an observing engine: one entry per return of ``returned`` that a pre-condition
    #: decided without the node's own tick.
    decided: tuple[int, ...] = ()

    @property
    def ticked(self) -> frozenset[int]:
        """The nodes whose own tick ran in this root tick (``ticked(n)``): every node that
        returned, less those whose every return a pre-condition decided."""
        returned = [uid for uid, _ in self.returned]
        if not self.decided:
            return frozenset(returned)
        counts: dict[int, int] = {}
        for uid in returned:
            counts[uid] = counts.get(uid, 0) + 1
        for uid in self.decided:
            counts[uid] -= 1
        return frozenset(uid for uid, count in counts.items() if count > 0)

    @property
    def skipped(self) -> frozenset[int]:
        """The nodes that returned SKIPPED in this root tick (``skipped(n)``)."""
        return frozenset(uid for uid, status in self.returned if status == SKIPPED)

    @property
    def passes(self) -> tuple[tuple[LeafEvent, ...], ...]:
        names = self.names
        return tuple(tuple(LeafEvent(uid, names[uid], _OUTCOME[code]) for uid, code in events)
                     for events in self.raw_passes)

    @property
    def events(self) -> tuple[LeafEvent, ...]:
        return tuple(event for events in self.passes for event in events)


class Engine:
    """A compiled tree: runners for every node over one working :class:`Machine`.

    ``max_passes`` bounds the wake-up re-ticks inside one ``tickOnce`` (BT.CPP would
    loop forever, e.g. on a Repeat of -1 cycles over a synchronous child). ``observe``
    records every node's returns and halts in each :class:`TickResult`; ``starts`` (with
    ``observe``) also the ticks that found a node IDLE.
    """

    def __init__(self, tree: Tree, enums: Mapping[str, int] | None = None, max_passes: int = 10_000,
                 observe: bool = False, starts: bool = False) -> None:
        self.tree = tree
        self.max_passes = max_passes
        self.semantics = tree.semantics
        self.default_mode = TickMode.for_semantics(self.semantics)
        self.modes = (TickMode.ROOT,) if self.semantics is Semantics.BTCPP_3_8 else (TickMode.ONCE, TickMode.EXACTLY)
        self.resolver = ScopeResolver(tree)
        self.machine = Machine(self.resolver, dict(tree.enums) | dict(enums or {}))
        count_writes(self.machine, tree)  # before any runner: the write counts the entry-update nodes read
        self.machine.max_loop_iterations = max_passes
        runners: dict[int, Runner] = {}
        self.root = self._build(tree.root, runners)
        self.runners = [runners[uid] for uid in sorted(runners)]
        self.timers = [r for r in self.runners if isinstance(r, TimerRunner)]
        self.clock_readers = [r for r in self.runners if r.reads_clock]
        self.names = {node.uid: node.name for node in tree.nodes}
        self.observing = observe
        if observe:
            self.machine.observing = True
            for runner in self.runners:
                runner.observe(starts)

    def _build(self, node: Node, runners: dict[int, Runner]) -> Runner:
        children = [self._build(child, runners) for child in node.children]
        runner: Runner
        if node.external:
            model = self.tree.model(node.id)
            defaults = {p.name: p.default for p in model.ports if p.default is not None} if model else {}
            runner = ExternalLeafRunner(node, self.machine, children, defaults)
        else:
            factory = runner_factory(node.id, self.semantics)
            if factory is None:
                raise self._no_semantics(node)
            runner = factory(node, self.machine, children)
        if node.scripts and self.semantics is Semantics.BTCPP_3_8:
            script = node.scripts[0]
            raise CarveError(f"{node.name} has a {script.attribute} script, and {self.semantics.label} has no "
                             "scripting", node.location, expected="no _skipIf/_successIf/_failureIf/_while/_on* "
                             "attributes, or BT.CPP 4.10 semantics (BTCPP_format=\"4\" or --semantics 4)")
        runners[node.uid] = runner
        return runner

    def _no_semantics(self, node: Node) -> CarveError:
        """The error of a node type that cannot be ticked under the tree's semantics."""
        elsewhere = [s.label for s in semantics_of(node.id)]
        if elsewhere:
            return CarveError(f"{node.id} is not a {self.semantics.label} node (it is one of {', '.join(elsewhere)})",
                              node.location, expected=f"a node type of {self.semantics.label}, or --semantics "
                              f"{3 if self.semantics is Semantics.BTCPP_4_10 else 4}")
        return CarveError(f"node type '{node.id}' has no registered semantics", node.location,
                          expected="a runner registered with carve.runtime.registry.register_runner")

    def initial_state(self, entries: Mapping[str, Value] | None = None, now_ms: int = 0) -> TreeState:
        """The state of a tree that was never ticked, with root-blackboard ``entries``."""
        size = len(self.tree.nodes) + 1
        memory = [None] * size
        for runner in self.runners:
            memory[runner.uid] = runner.initial_memory()  # type: ignore[call-overload]
        board: dict[str, Value] = dict(self.resolver.initial_entries())
        board.update(entries or {})
        return TreeState((0,) * size, tuple(memory), tuple(sorted(board.items())), now_ms, False, 0)

    def step(self, state: TreeState, leaves: Leaves, mode: TickMode | None = None) -> tuple[TreeState, TickResult]:
        """One root tick from ``state``; ``leaves`` answers the external leaves; ``mode``
        one of the tree's semantics (None: its default)."""
        if mode is None:
            mode = self.default_mode
        elif mode not in self.modes:
            TickMode.for_semantics(self.semantics, mode)  # raises, naming the modes there are
        m = self._load(state, leaves)
        root = self.root
        passes: list[RawEvents] = []
        try:
            self._fire_timers()
            status = root.execute()
            passes.append(self._take_events())
            if mode is TickMode.ONCE:
                while status == RUNNING:
                    self._fire_timers()
                    if not m.wake_up:
                        break
                    m.wake_up = False
                    if len(passes) >= self.max_passes:
                        raise EndlessTick(f"this tick does not return: tickOnce re-ticked the tree {self.max_passes} "
                                          "times on its wake-up signal, the most carve allows in one tick "
                                          "(BT.CPP goes on until the tree stops re-ticking itself, forever if it "
                                          "never does)",
                                          root.node.location,
                                          expected="a tree that stops re-ticking itself (e.g. no Repeat or "
                                                   "RetryUntilSuccessful of -1 over a child that finishes at once)")
                    status = root.execute()
                    passes.append(self._take_events())
            else:
                self._fire_timers()
                passes[-1] = passes[-1] + self._take_events()
            if status == SUCCESS or status == FAILURE:
                m.status[root.uid] = 0
        finally:
            m.leaves = None
        result = TickResult(_STATUSES[status], tuple(passes), self.names, tuple(m.returned), tuple(m.halted),
                            tuple(m.started), tuple(m.leaf_starts), self.observing, tuple(m.decided))
        return self._save(state.ticks + 1), result

    def halt_tree(self, state: TreeState, leaves: Leaves) -> tuple[TreeState, tuple[LeafEvent, ...]]:
        """BT.CPP's Tree::haltTree: halt the root, then every node, whatever its status."""
        self._load(state, leaves)
        events = self._halt_everything()
        return self._save(state.ticks), events

    def shift_clock(self, state: TreeState, by_ms: int) -> TreeState:
        """``state`` on a clock set back by ``by_ms`` [ms]: the clock and every time in the
        memory of the nodes that read it (:meth:`Runner.shift_clock`), saturated where
        those nodes cannot tell times apart. Every later tick goes as it would from
        ``state``: the closed system keeps its clock at 0 this way."""
        if not self.clock_readers:
            return state.with_time(state.now_ms - by_ms)
        memory = list(state.memory)
        for runner in self.clock_readers:
            memory[runner.uid] = runner.shift_clock(memory[runner.uid], by_ms)
        return TreeState(state.status, tuple(memory), state.blackboard, state.now_ms - by_ms, state.wake_up,
                         state.ticks)

    def halt_after_error(self, leaves: Leaves) -> tuple[LeafEvent, ...]:
        """After :meth:`step` raised: halt the whole tree as the failed tick left it, so that
        no leaf it started (or had running) keeps running; that state is not kept."""
        self.machine.leaves = leaves
        return self._halt_everything()

    def _halt_everything(self) -> tuple[LeafEvent, ...]:
        """Halt the root, then every node, on the loaded machine; the leaf events."""
        m = self.machine
        try:
            self.root.halt_node()
            for runner in self.runners:
                runner.halt_node()
            m.status[self.root.uid] = 0
        finally:
            m.leaves = None
        names = self.names
        return tuple(LeafEvent(uid, names[uid], _OUTCOME[code]) for uid, code in self._take_events())

    def storage_key(self, key: str, scope: int = 0) -> str:
        """Where the entry ``key`` of a scope (0 = root blackboard) is stored."""
        return self.resolver.resolve(scope, key)

    def _fire_timers(self) -> None:
        for timer in self.timers:
            timer.fire()

    def _take_events(self) -> RawEvents:
        events = self.machine.events
        if not events:
            return ()
        taken = tuple(events)
        events.clear()
        return taken

    def _load(self, state: TreeState, leaves: Leaves) -> Machine:
        m = self.machine
        m.status[:] = state.status
        m.memory[:] = state.memory
        m.blackboard.clear()
        m.blackboard.update(state.blackboard)
        m.now_ms = state.now_ms
        m.wake_up = state.wake_up
        m.events.clear()
        m.returned.clear()
        m.halted.clear()
        m.decided.clear()
        m.started.clear()
        m.leaf_starts.clear()
        m.leaves = leaves
        return m

    def _save(self, ticks: int) -> TreeState:
        m = self.machine
        return TreeState(tuple(m.status), tuple(m.memory), tuple(sorted(m.blackboard.items())), m.now_ms,
                         m.wake_up, ticks)
