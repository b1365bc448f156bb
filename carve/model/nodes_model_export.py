"""carve's node library as a ``<TreeNodesModel>`` file: the palette Groot2 reads.

The file has the shape of BT.CPP 4's ``writeTreeNodesModelXML`` (``xml_parsing.cpp``)::

    <root BTCPP_format="4">
      <TreeNodesModel>
        <Action ID="GoTo">
          <input_port name="target" type="std::string" default="home">where to</input_port>
          <description>Drives the base to a named place.</description>
        </Action>
      </TreeNodesModel>
    </root>

one ``<Action|Condition|Control|Decorator ID=...>`` per node type, sorted by ID as
BT.CPP's writer sorts them, each with its ``<input_port>``, ``<output_port>`` and
``<inout_port>`` entries (``type`` and ``default`` only when carve knows them, the
port's description as its text), inputs first, then outputs, then inouts, each by name.
A node's own description is a ``<description>`` element after its ports, where BT.CPP
4's schema (``writeTreeXSD``) puts it; carve's loader takes it as documentation.

The node types are those carve knows: BT.CPP's own (left out by default, as BT.CPP's
writer leaves out the factory's built-ins unless asked: Groot2 has them already), Nav2's
control nodes and decorators, and the leaves a contracts file defines (their ports are
the ``$port`` references of their contracts, inputs without a type). The built-ins of
the chosen BT.CPP (3 or 4) are the ones a file of that format may use. ``SubTree`` is
never written: it is a part of the format, not a node of the palette.
"""

from __future__ import annotations

import re
from typing import Iterable, Iterator

from lxml import etree

from carve.model import nav2, registry
from carve.model.contracts import ContractSet, ContractTemplate, LeafKind
from carve.model.ir import Category, NodeModel, PortModel

#: The BT.CPP formats a model file can be written for.
FORMATS = (3, 4)
#: Port elements, in the order they are written.
_PORT_TAGS = {"input": "input_port", "output": "output_port", "inout": "inout_port"}
#: ``$port`` or ``${port}`` in a contract's texts (see :mod:`carve.model.contracts_yaml`).
_PORT_REF = re.compile(r"\$(?:\{([A-Za-z_][A-Za-z0-9_]*)\}|([A-Za-z_][A-Za-z0-9_]*))")
_NAV2_IDS = frozenset(spec.id for spec in nav2.SPECS)


def library_models(version: int = 4, include_builtin: bool = False) -> tuple[NodeModel, ...]:
    """The models of the node types carve's registry knows for a file of ``version``:
    Nav2's, and with ``include_builtin`` BT.CPP's own too."""
    models = []
    for node_id in registry.known_ids():
        spec = registry.lookup(node_id, version)
        if spec is None or spec.category is Category.SUBTREE:
            continue
        if node_id in registry.ALIASES and registry.lookup(registry.canonical_id(node_id), version) is not None:
            continue  # an old name of a node this format registers under its current name
        if node_id not in _NAV2_IDS and not include_builtin:
            continue
        models.append(NodeModel(node_id, spec.category, spec.ports, spec.description))
    return tuple(models)


def contract_models(contracts: ContractSet) -> tuple[NodeModel, ...]:
    """One model per contract: an Action or a Condition whose input ports are the ones
    its contract reads (``$port``), in the order they first appear."""
    models = []
    for template in contracts.templates:
        category = Category.ACTION if template.kind is LeafKind.ACTION else Category.CONDITION
        ports = tuple(PortModel(name, "input") for name in dict.fromkeys(_port_refs(template)))
        models.append(NodeModel(template.leaf_id, category, ports, template.description, template.location))
    return tuple(models)


def _port_refs(template: ContractTemplate) -> Iterator[str]:
    texts: list[str | None] = [template.requires, *template.resources, template.returns]
    for outcome in template.outcomes:
        texts.append(outcome.when)
        texts.extend(text for effect in outcome.effects for text in effect[:2])
    texts.extend(text for effect in template.halt_effects for text in effect[:2])
    for text in texts:
        for match in _PORT_REF.finditer(text or ""):
            yield match.group(1) or match.group(2)


def models_xml(models: Iterable[NodeModel], version: int = 4) -> str:
    """The ``<root BTCPP_format=...><TreeNodesModel>`` document of ``models`` (one per
    ID: a later model of an ID replaces an earlier one)."""
    if version not in FORMATS:
        raise ValueError(f"BTCPP_format {version}: expected one of {FORMATS}")
    by_id = {model.id: model for model in models}
    root = etree.Element("root", BTCPP_format=str(version))
    palette = etree.SubElement(root, "TreeNodesModel")
    for node_id in sorted(by_id):
        model = by_id[node_id]
        entry = etree.SubElement(palette, model.category.value, ID=model.id)
        for direction, tag in _PORT_TAGS.items():
            for port in sorted((p for p in model.ports if p.direction == direction), key=lambda p: p.name):
                element = etree.SubElement(entry, tag, name=port.name)
                if port.type:
                    element.set("type", port.type)
                if port.default is not None:
                    element.set("default", port.default)
                if port.description:
                    element.text = port.description
        if model.description:
            etree.SubElement(entry, "description").text = model.description
    etree.indent(root, space="  ")
    text: str = etree.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + text + "\n"
