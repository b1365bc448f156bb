"""A plugin's declaration of one node type: :class:`NodeType` and its :class:`Port` list.

A declaration is checked when it is made, so a bad one is an error at the line of the
plugin that makes it (the plugin's import fails with that error). What needs the other
node types (an ID carve or another plugin has already) is checked when the plugin is
used (:mod:`carve.plugins.sources`).
"""

from __future__ import annotations

import inspect
import re
from dataclasses import dataclass, field
from typing import Sequence

from carve.errors import CarveError, SourceLocation
from carve.model.ir import Category, PortModel
from carve.model.node_spec import UNBOUNDED, NodeSpec
from carve.runtime.nodes.base import DecoratorRunner, Runner

#: The categories a plugin may declare, as written in ``NodeType(category=...)``.
CATEGORIES = {"control": Category.CONTROL, "decorator": Category.DECORATOR}
DIRECTIONS = ("input", "output", "inout")
#: A name usable as an XML tag (no ':', which XML keeps for namespaces).
_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]*")
#: BT.CPP 4's IsAllowedPortName: a letter first; ``ID`` and ``name`` are the node's own.
_PORT = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_RESERVED_PORTS = ("ID", "name")


@dataclass(frozen=True)
class Port:
    """One port of a node type, as BT.CPP's ``InputPort``/``OutputPort``/``BidirectionalPort``.

    ``default`` is the text the XML attribute would hold (``"3"``, ``"{goal}"``), used
    when the node does not set the port; ``required`` makes a node that does not set it
    an error when the tree is loaded.
    """

    name: str
    direction: str = "input"
    default: str | None = None
    type: str | None = None
    description: str = ""
    required: bool = False

    def model(self) -> PortModel:
        return PortModel(self.name, self.direction, self.type, self.default, self.description)


def input_port(name: str, default: str | None = None, description: str = "", *, type: str | None = None,
               required: bool = False) -> Port:
    """An input port (BT.CPP's ``InputPort<T>(name, default, description)``)."""
    return Port(name, "input", default, type, description, required)


def output_port(name: str, description: str = "", *, type: str | None = None) -> Port:
    """An output port (BT.CPP's ``OutputPort<T>(name, description)``)."""
    return Port(name, "output", None, type, description)


def inout_port(name: str, default: str | None = None, description: str = "", *, type: str | None = None,
               required: bool = False) -> Port:
    """A port the node reads and writes (BT.CPP's ``BidirectionalPort<T>``)."""
    return Port(name, "inout", default, type, description, required)


@dataclass(frozen=True)
class NodeType:
    """A control node or decorator that a plugin adds, and the runner that ticks it.

    ``category`` is ``"control"`` or ``"decorator"``; ``runner`` a class that extends
    :class:`~carve.runtime.nodes.base.Runner` (a control node's) or
    :class:`~carve.runtime.nodes.base.DecoratorRunner` (a decorator's). ``children`` is
    a control node's (fewest, most) children, most None for any number; the default is
    at least one. A decorator has exactly one.
    """

    id: str
    category: str
    runner: type[Runner]
    ports: Sequence[Port] = ()
    children: tuple[int, int | None] | None = None
    description: str = ""
    #: Where the plugin declares it (the line that constructs it), for its errors.
    location: SourceLocation = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "location", _declaring_line())
        object.__setattr__(self, "ports", tuple(self.ports))
        self._check_id()
        self._check_runner()
        self._check_children()
        self._check_ports()

    @property
    def node_category(self) -> Category:
        return CATEGORIES[self.category]

    def spec(self) -> NodeSpec:
        """What the loader must know of it."""
        low, high = self.child_range()
        return NodeSpec(self.id, self.node_category, low, UNBOUNDED if high is None else high,
                        tuple(port.model() for port in self.ports), self.description,
                        required=tuple(port.name for port in self.ports if port.required))

    def child_range(self) -> tuple[int, int | None]:
        if self.category == "decorator":
            return (1, 1)
        return self.children or (1, None)

    def _fail(self, message: str, expected: str, found: str, choices: Sequence[str] | None = None) -> CarveError:
        return CarveError(f"the node type {self.id!r}: {message}", self.location, expected=expected, found=found,
                          choices=choices)

    def _check_id(self) -> None:
        if not isinstance(self.id, str) or not _ID.fullmatch(self.id):
            raise self._fail("its id is not a node ID", "a name usable as an XML tag: a letter or '_', then "
                             "letters, digits, '_', '.' or '-'", repr(self.id))
        if self.category in ("action", "condition"):
            raise self._fail("a plugin adds control nodes and decorators, not leaves", "category 'control' or "
                             "'decorator'; a leaf is declared in the tree's <TreeNodesModel> or a palette given "
                             "with --nodes, and behaves as its contract or skill says", repr(self.category))
        if self.category not in CATEGORIES:
            raise self._fail("its category is not one a plugin declares", "'control' or 'decorator'",
                             repr(self.category), choices=tuple(CATEGORIES))

    def _check_runner(self) -> None:
        base = DecoratorRunner if self.category == "decorator" else Runner
        runner = self.runner
        if not (isinstance(runner, type) and issubclass(runner, base)):
            raise self._fail(f"its runner is not a class that extends {base.__name__}",
                             f"a subclass of carve.plugins.{base.__name__}", repr(runner))
        if self.category == "control" and issubclass(runner, DecoratorRunner):
            raise self._fail("a control node's runner extends DecoratorRunner, which ticks one child and resets it "
                             "as BT.CPP's decorators do", "a subclass of carve.plugins.Runner, not of "
                             "DecoratorRunner", runner.__name__)
        if runner.tick is Runner.tick:
            raise self._fail(f"its runner {runner.__name__} does not define tick()",
                             "def tick(self) -> int: ... returning the node's status", runner.__name__)
        if runner.reads_clock and runner.shift_clock is Runner.shift_clock:
            raise self._fail(f"its runner {runner.__name__} reads the clock but does not define shift_clock()",
                             "def shift_clock(self, memory, by_ms): ... (see docs/plugins.md), or "
                             "reads_clock = False", runner.__name__)

    def _check_children(self) -> None:
        if self.category == "decorator":
            if self.children not in (None, (1, 1)):
                raise self._fail("a decorator has exactly one child", "children=None", repr(self.children))
            return
        if self.children is None:
            return
        valid = isinstance(self.children, tuple) and len(self.children) == 2 and \
            isinstance(self.children[0], int) and self.children[0] >= 1 and \
            (self.children[1] is None or (isinstance(self.children[1], int) and self.children[1] >= self.children[0]))
        if not valid:
            raise self._fail("its children are not a range of counts", "(fewest, most) with 1 <= fewest <= most, "
                             "most None for any number", repr(self.children))

    def _check_ports(self) -> None:
        seen: set[str] = set()
        for port in self.ports:
            if not isinstance(port, Port):
                raise self._fail("a port is not a Port", "input_port(...), output_port(...) or inout_port(...)",
                                 repr(port))
            if not isinstance(port.name, str) or not _PORT.fullmatch(port.name) or port.name in _RESERVED_PORTS:
                raise self._fail("a port's name is not one BT.CPP allows", "a letter, then letters, digits or "
                                 "'_'; not ID nor name", repr(port.name))
            if port.name in seen:
                raise self._fail(f"the port {port.name!r} is declared twice", "each port once", port.name)
            seen.add(port.name)
            if port.direction not in DIRECTIONS:
                raise self._fail(f"the port {port.name!r} has no direction", "input, output or inout",
                                 repr(port.direction), choices=DIRECTIONS)
            if port.default is not None and not isinstance(port.default, str):
                raise self._fail(f"the default of the port {port.name!r} is not text", "the text the XML "
                                 f"attribute would hold, e.g. {str(port.default)!r}", repr(port.default))
            if port.required and port.default is not None:
                raise self._fail(f"the port {port.name!r} is required and has a default", "required=True or a "
                                 "default, not both", f"default={port.default!r}")


def _declaring_line() -> SourceLocation:
    """The first line outside this module (and the dataclass's generated code) on the stack."""
    frame = inspect.currentframe()
    while frame is not None and (frame.f_code.co_filename == __file__ or frame.f_code.co_filename.startswith("<")):
        frame = frame.f_back
    if frame is None:
        return SourceLocation("<unknown>")
    return SourceLocation(frame.f_code.co_filename, frame.f_lineno)
