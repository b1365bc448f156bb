"""The FULLTREE answer: the instantiated tree as XML, as BT.CPP 4's ``WriteTreeToXML(tree, true, true)`` writes it.

``<root BTCPP_format="4">`` holds one ``<BehaviorTree ID=... _fullpath=...>`` per
instance (:mod:`carve.groot2.instances`, in that order; the main tree's ``_fullpath`` is
empty), each with its nodes; a SubTree node is written ``<SubTree ID=... _fullpath=...
_uid=...>`` without children (what it instantiates is the next block of its ID), every
other node ``<ID name=... _uid=...>``. Then come the node's ports, with the input
defaults of its model it does not set (and the output defaults that name an entry), and
its pre- and post-condition scripts. ``_uid`` is the node's uid, which is BT.CPP's, so
Groot2 shows the same tree as it does with BT.CPP. Last, ``<TreeNodesModel>``: the
models of BT.CPP 4.10's built-ins and of the tree's own node types, by ID.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Iterable

from carve.groot2.instances import Instance, instances, subtree_path
from carve.model.builtins import BTCPP_4_10
from carve.model.ir import POST_CONDITIONS, PRE_CONDITIONS, Category, Node, PortModel, Tree
from carve.model.registry import lookup

#: carve's port type names as BT.CPP demangles the C++ types.
_CPP_TYPES = {"string": "std::string", "unsigned": "unsigned int", "NodeStatus": "BT::NodeStatus"}
_PORT_TAGS = {"input": "input_port", "output": "output_port", "inout": "inout_port"}
_SCRIPT_ORDER = {name: index for index, name in enumerate(PRE_CONDITIONS + POST_CONDITIONS)}


def fulltree_xml(tree: Tree) -> str:
    """The XML Groot2Publisher answers FULLTREE with, for ``tree``."""
    root = ET.Element("root", {"BTCPP_format": "4"})
    for instance in instances(tree):
        block = ET.SubElement(root, "BehaviorTree", {"ID": instance.tree_id, "_fullpath": instance.path})
        _write_nodes(tree, instance, block)
    models = ET.SubElement(root, "TreeNodesModel")
    for node_id, category, ports in _models(tree):
        model = ET.SubElement(models, category.value, {"ID": node_id})
        for port in ports:
            element = ET.SubElement(model, _PORT_TAGS.get(port.direction, "input_port"), {"name": port.name})
            if port.type:
                element.set("type", _CPP_TYPES.get(port.type, port.type))
            if port.default is not None:
                element.set("default", port.default)
            if port.description:
                element.text = port.description
    ET.indent(root, space="    ")
    return ET.tostring(root, encoding="unicode")


def _write_nodes(tree: Tree, instance: Instance, block: ET.Element) -> None:
    todo: list[tuple[Node, ET.Element]] = [(instance.root, block)]
    while todo:
        node, parent = todo.pop()
        element = ET.SubElement(parent, node.id, _attributes(tree, node, instance.path))
        if node.subtree is None:
            todo.extend((child, element) for child in reversed(node.children))


def _attributes(tree: Tree, node: Node, owner_path: str) -> dict[str, str]:
    """A node's attributes; ``owner_path``: the name of the instance the node belongs to."""
    attributes: dict[str, str] = {}
    if node.subtree is not None:
        attributes["ID"] = node.subtree.tree_id
        attributes["_fullpath"] = subtree_path(owner_path, node)
    else:
        attributes["name"] = node.name
    attributes["_uid"] = str(node.uid)
    for port in node.ports:
        attributes[port.name] = port.text
    if node.subtree is None:
        for model in _ports(tree, node):  # BT.CPP fills in the defaults of the ports left out
            if model.default is None or model.name in attributes:
                continue
            if model.direction != "output" or _is_entry(model.default):
                attributes[model.name] = model.default
    for script in sorted(node.scripts, key=lambda s: _SCRIPT_ORDER.get(s.attribute, len(_SCRIPT_ORDER))):
        attributes[script.attribute] = script.program.text
    return attributes


def _is_entry(text: str) -> bool:
    stripped = text.strip()
    return len(stripped) >= 3 and stripped[0] == "{" and stripped[-1] == "}"


def _ports(tree: Tree, node: Node) -> tuple[PortModel, ...]:
    model = tree.model(node.id)
    if model is not None:
        return model.ports
    spec = lookup(node.id, tree.format_version)
    return spec.ports if spec is not None else ()


def _models(tree: Tree) -> Iterable[tuple[str, Category, tuple[PortModel, ...]]]:
    """(ID, category, ports) of every node type the tree's factory would know, sorted by ID."""
    models: dict[str, tuple[Category, tuple[PortModel, ...]]] = {}
    for node_id in BTCPP_4_10:
        spec = lookup(node_id, 4)
        if spec is not None:
            models[node_id] = (spec.category, spec.ports)
    for node in tree.nodes:  # what the tree uses, with the ports of its own format
        if node.subtree is None:
            models[node.id] = (node.category, _ports(tree, node))
    for model in tree.models:
        models[model.id] = (model.category, model.ports)
    models.setdefault("SubTree", (Category.SUBTREE, ()))
    return [(node_id, *models[node_id]) for node_id in sorted(models)]
