"""The names a property formula may use besides world variables: node observables.

``status(n) ticked(n) halted(n) running(n) started(n) skipped(n)`` take a node as a bare name
(``Call.symbolic``); :mod:`carve.model.properties` defines what each observes. They
have no implementation here: every engine computes them from its own state.
``root`` and ``tick`` are reserved variable names, the status names are enum constants
with BT.CPP's ``NodeStatus`` numbers.

After :func:`~carve.model.properties_yaml.load_properties`, the argument of every
observable call is the node's uid in decimal (``Name("8")``), whatever the formula
said (instance name, alias), so an engine reads it with :func:`observed_uid`.
"""

from __future__ import annotations

from typing import Sequence

from carve.errors import CarveError, SourceLocation
from carve.model.expr import BUILTIN_FUNCTIONS, Call, FunctionRegistry, FunctionSpec, Name, ValueType
from carve.model.ir import Tree

#: BT.CPP's NodeStatus values.
STATUS_VALUES: dict[str, int] = {"IDLE": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3, "SKIPPED": 4}
#: Variables every formula may read: the status the root tick returned, root ticks so far.
ROOT, TICK = "root", "tick"
RESERVED_VARIABLES = frozenset({ROOT, TICK})


def _status(_args: Sequence[ValueType]) -> ValueType:
    return ValueType.INT


def _boolean(_args: Sequence[ValueType]) -> ValueType:
    return ValueType.BOOL


NODE_OBSERVABLES: tuple[FunctionSpec, ...] = (
    FunctionSpec("status", 1, 1, _status, symbolic=True),
    FunctionSpec("ticked", 1, 1, _boolean, symbolic=True),
    FunctionSpec("halted", 1, 1, _boolean, symbolic=True),
    FunctionSpec("running", 1, 1, _boolean, symbolic=True),
    FunctionSpec("started", 1, 1, _boolean, symbolic=True),
    FunctionSpec("skipped", 1, 1, _boolean, symbolic=True),
)
OBSERVABLE_NAMES = frozenset(spec.name for spec in NODE_OBSERVABLES)
#: The functions of property formulas: ``min max abs`` and the node observables.
PROPERTY_FUNCTIONS: FunctionRegistry = BUILTIN_FUNCTIONS.with_functions(*NODE_OBSERVABLES)


def observed_uid(call: Call) -> int:
    """The uid of the node an observable call (in a loaded property) observes."""
    if call.func not in OBSERVABLE_NAMES:
        raise ValueError(f"'{call.func}' is not a node observable")
    arg = call.args[0]
    assert isinstance(arg, Name)
    return int(arg.key)


def resolve_node(tree: Tree, name: str, location: SourceLocation | None = None) -> int:
    """The uid of the node called ``name``: an instance name, a uid or a path.

    A path (``FetchBottle/fetch/go_kitchen``, as in ``Node.path``) or a uid always
    names one node; an instance name must be unique in the expanded tree (a SubTree
    used twice repeats its names), else the error lists the paths to choose from.
    """
    text = name.strip()
    if text.isdigit():
        uid = int(text)
        if 1 <= uid <= len(tree.nodes):
            return uid
        raise CarveError(f"there is no node with uid {uid}", location, expected=f"a uid from 1 to {len(tree.nodes)}",
                         found=text)
    for node in tree.nodes:
        if node.path == text:
            return node.uid
    named = [node for node in tree.nodes if node.name == text]
    if len(named) == 1:
        return named[0].uid
    if named:
        paths = ", ".join(node.path for node in named)
        raise CarveError(f"the name '{text}' is shared by {len(named)} nodes: {paths}", location,
                         expected="a path or a uid (or an alias under 'nodes:')", found=text,
                         choices=[node.path for node in named])
    if "/" in text:
        raise CarveError(f"no node has the path '{text}'", location, found=text,
                         choices=[node.path for node in tree.nodes])
    raise CarveError(f"no node is named '{text}'", location, expected="a node's instance name, uid or path",
                     found=text, choices=[node.name for node in tree.nodes])
