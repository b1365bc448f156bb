"""Node types the loader knows: their category, how many children they take, their ports.

This registry is how control nodes and decorators are defined. The built-ins below use
it; a project's own composite nodes come from a plugin (:mod:`carve.plugins`), which
:func:`extended` makes known for one command, as it does the leaf models of the node
palettes given with ``--nodes``. Leaves that are not registered load as external leaves
whose behaviour comes from a contract, a skill or a script.

A spec says which XML formats (``BTCPP_format`` 3 or 4) know its ID, because the two
factories differ: BT.CPP 3.8 has no ``Sleep``, ``Script`` or ``Precondition`` (in a v3
file those names are project nodes like any other), BT.CPP 4 dropped the
``BlackboardCheck*`` decorators, and the two ``Parallel`` nodes spell their ports
differently. Old names (:data:`ALIASES`) are accepted in both formats.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Iterable, Iterator, Mapping

from carve.model import loop_nodes, nav2
from carve.model.ir import Category, NodeModel, PortModel
from carve.model.node_spec import BOTH_FORMATS, UNBOUNDED, NodeSpec

__all__ = ["BOTH_FORMATS", "UNBOUNDED", "NodeSpec", "register", "lookup", "extended"]
_V3 = frozenset({3})
_V4 = frozenset({4})

def _in(name: str, default: str | None = None, type_: str | None = None, description: str = "") -> PortModel:
    return PortModel(name, "input", type_, default, description)


#: Specs by (ID, format).
_REGISTRY: dict[tuple[str, int], NodeSpec] = {}
#: The node models of the palettes in use (``--nodes``), by ID: every tree's, before its own.
_PALETTE: dict[str, NodeModel] = {}
#: The files the node types of :func:`extended` come from: what a tree's meaning depends on
#: besides its own files.
_SOURCES: list[str] = []
#: Old (BT.CPP v3 and earlier) names -> current names.
ALIASES: dict[str, str] = {
    "SequenceStar": "SequenceWithMemory",
    "SubTreePlus": "SubTree",
    "RetryUntilSuccesful": "RetryUntilSuccessful",
}
#: Names of older BT.CPP releases that carve deliberately does not map, and why: the
#: node of that name behaved differently from its successor.
RETIRED: dict[str, str] = {
    "ParallelNode": "it is BehaviorTree.CPP 2.x's parallel node, which re-ticked its finished "
                    "children on every tick; BT.CPP 3 replaced it with Parallel, which does not, "
                    "so carve cannot give a 2.x tree its 2.x meaning",
}


def register(spec: NodeSpec) -> NodeSpec:
    """Make a node type known to the loader (replacing an earlier spec of that ID)."""
    for version in spec.formats:
        _REGISTRY[(spec.id, version)] = spec
    return spec


def lookup(node_id: str, version: int = 4) -> NodeSpec | None:
    """The spec of the ID as written in a file of that format, or None if it has none.

    An old name is accepted in every format (``SequenceStar`` in a v4 file, as BT.CPP 4
    built with its old-names option does); a current name only where its factory knows
    it (``SequenceWithMemory`` is not a BT.CPP 3 name).
    """
    canonical = ALIASES.get(node_id, node_id)
    spec = _REGISTRY.get((canonical, version))
    if spec is None and canonical != node_id:
        spec = _REGISTRY.get((canonical, 4)) or _REGISTRY.get((canonical, 3))
    return spec


@contextmanager
def extended(specs: Iterable[NodeSpec], palette: Iterable[NodeModel] = (),
             sources: Iterable[str] = ()) -> Iterator[None]:
    """Within the block the loader also knows ``specs`` (a plugin's node types) and the
    models of ``palette`` (a ``--nodes`` file's), which ``sources`` define; after it, only
    what it knew before (so one command's plugins never leak into the next)."""
    saved = dict(_REGISTRY), dict(_PALETTE), list(_SOURCES)
    for spec in specs:
        register(spec)
    _PALETTE.update((model.id, model) for model in palette)
    _SOURCES.extend(source for source in sources if source not in _SOURCES)
    try:
        yield
    finally:
        _REGISTRY.clear()
        _REGISTRY.update(saved[0])
        _PALETTE.clear()
        _PALETTE.update(saved[1])
        _SOURCES[:] = saved[2]


def palette() -> Mapping[str, NodeModel]:
    """The node models of the palettes in use, by ID (see :func:`extended`)."""
    return dict(_PALETTE)


def sources() -> tuple[str, ...]:
    """The files the node types and models of :func:`extended` come from."""
    return tuple(_SOURCES)


def formats_of(node_id: str) -> tuple[int, ...]:
    """The formats that know ``node_id`` (to tell a user that a file names the wrong one)."""
    return tuple(v for v in sorted(BOTH_FORMATS) if lookup(node_id, v) is not None)


def canonical_id(node_id: str) -> str:
    return ALIASES.get(node_id, node_id)


def known_ids() -> tuple[str, ...]:
    return tuple(sorted({node_id for node_id, _ in _REGISTRY})) + tuple(sorted(ALIASES))


def composite_ids(version: int = 4) -> list[str]:
    """IDs of the control nodes and decorators a file of that format may use."""
    return sorted(node_id for (node_id, v), spec in _REGISTRY.items()
                  if v == version and spec.category in (Category.CONTROL, Category.DECORATOR))


def _control(node_id: str, *ports: PortModel, min_children: int = 1, max_children: int = UNBOUNDED,
             formats: frozenset[int] = BOTH_FORMATS) -> None:
    register(NodeSpec(node_id, Category.CONTROL, min_children, max_children, tuple(ports), formats=formats))


def _decorator(node_id: str, *ports: PortModel, required: tuple[str, ...] = (),
               formats: frozenset[int] = BOTH_FORMATS) -> None:
    register(NodeSpec(node_id, Category.DECORATOR, 1, 1, tuple(ports), required=required, formats=formats))


def _v4_leaf(node_id: str, category: Category, *ports: PortModel, required: tuple[str, ...] = ()) -> None:
    register(NodeSpec(node_id, category, 0, 0, tuple(ports), required=required, formats=_V4))


# Control nodes: BT.CPP 3.8 and 4.10 (plus BT.CPP 2.x's FallbackStar, which is what a
# v3 Fallback is).
for _id in ("Sequence", "ReactiveSequence", "Fallback", "ReactiveFallback", "FallbackStar"):
    _control(_id)
for _id in ("SequenceWithMemory", "AsyncSequence", "AsyncFallback"):
    _control(_id, formats=_V4)
_control("Parallel", _in("success_count", "-1", "int"), _in("failure_count", "1", "int"), formats=_V4)
# BT.CPP 3.8 spells them success_threshold/failure_threshold; 3.0-3.5 had one port,
# threshold. The loader maps both onto the ports above (see xml_loader._v3_parallel).
_control("Parallel", _in("success_threshold", None, "int"), _in("failure_threshold", "1", "int"),
         _in("threshold", None, "unsigned"), formats=_V3)
_control("ParallelAll", _in("max_failures", "1", "int"), formats=_V4)
_control("IfThenElse", min_children=2, max_children=3)
_control("WhileDoElse", min_children=2, max_children=3, formats=_V4)
_control("WhileDoElse", min_children=3, max_children=3, formats=_V3)  # 3.8 throws on 2 children
_control("TryCatch", _in("catch_on_halt", "false", "bool"), min_children=2, formats=_V4)
for _n in range(2, 7):
    _control(f"Switch{_n}", _in("variable"), *(_in(f"case_{i}") for i in range(1, _n + 1)),
             min_children=_n + 1, max_children=_n + 1)

# Decorators.
for _id in ("Inverter", "ForceSuccess", "ForceFailure", "KeepRunningUntilFailure"):
    _decorator(_id)
_decorator("Repeat", _in("num_cycles", None, "int"), required=("num_cycles",))
_decorator("RetryUntilSuccessful", _in("num_attempts", None, "int"), required=("num_attempts",))
_decorator("RunOnce", _in("then_skip", "true", "bool"), formats=_V4)
_decorator("Timeout", _in("msec", None, "unsigned"), required=("msec",))
_decorator("Delay", _in("delay_msec", None, "unsigned"), required=("delay_msec",))
_decorator("Precondition", _in("if", None, "string"), _in("else", "FAILURE", "NodeStatus"), required=("if",),
           formats=_V4)
for _kind in ("Int", "Double", "String", "Bool"):
    _decorator(f"BlackboardCheck{_kind}", _in("value_A"), _in("value_B"), _in("return_on_mismatch", "FAILURE", "NodeStatus"),
               formats=_V3)
register(NodeSpec("SubTree", Category.SUBTREE, 0, 0, (), open_ports=True))

# Built-in leaves. BT.CPP 3.8 has AlwaysSuccess, AlwaysFailure and SetBlackboard.
register(NodeSpec("AlwaysSuccess", Category.ACTION))
register(NodeSpec("AlwaysFailure", Category.ACTION))
register(NodeSpec("SetBlackboard", Category.ACTION, ports=(_in("value"), PortModel("output_key", "inout")),
                  required=("value", "output_key")))
_v4_leaf("Script", Category.ACTION, _in("code", None, "string"), required=("code",))
_v4_leaf("ScriptCondition", Category.CONDITION, _in("code", None, "string"), required=("code",))
_v4_leaf("UnsetBlackboard", Category.ACTION, _in("key"), required=("key",))
_v4_leaf("Sleep", Category.ACTION, _in("msec", None, "unsigned"), required=("msec",))

# BT.CPP 4's loops and entry-update nodes; Nav2's control nodes and decorators (a node
# library of both formats).
for _spec in loop_nodes.SPECS + nav2.SPECS:
    register(_spec)
