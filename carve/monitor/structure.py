"""Is the executor's tree the tree carve loaded? FULLTREE compared with TREE.xml, node by node.

The FULLTREE answer (BT.CPP's ``WriteTreeToXML(tree, true, true)``) holds one
``<BehaviorTree ID=... _fullpath=...>`` block per subtree instance, each node with its
``_uid``; a SubTree node is written without children, and what it instantiates is the
block whose ``_fullpath`` is its own. :func:`executor_nodes` reads it into one
:class:`NodeShape` per uid: the node's registration ID (the element's tag), its name, the
ID a SubTree node instantiates, and its parent's uid (0 for the main tree's root).
carve's side is the same reading of the XML :func:`carve.groot2.tree_xml.fulltree_xml`
writes for the loaded tree (uids in BT.CPP's order), so :func:`first_difference` compares
like with like: the first uid whose shape differs, or a node only one side has.
Ports and scripts are not compared (BT.CPP writes them with its own defaults and types).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from carve.errors import CarveError
from carve.groot2.tree_xml import fulltree_xml
from carve.model.ir import Tree


@dataclass(frozen=True, slots=True)
class NodeShape:
    """What FULLTREE says of one node."""

    uid: int
    node_id: str  # the registration ID: "Sequence", "GoTo", "SubTree"
    name: str | None  # None for a SubTree node (FULLTREE writes none)
    subtree: str | None  # the ID a SubTree node instantiates
    parent: int  # 0: the main tree's root

    def __str__(self) -> str:
        what = f"SubTree {self.subtree}" if self.subtree is not None else f"{self.node_id} '{self.name}'"
        return what + (f" under uid {self.parent}" if self.parent else " as the root")


class TreeDiffers(CarveError):
    """The executor runs another tree than TREE.xml."""


def executor_nodes(xml_text: str) -> dict[int, NodeShape]:
    """The nodes of a FULLTREE answer, by uid (a ValueError for XML that is not one)."""
    try:
        root = ET.fromstring(xml_text)
    except ET.ParseError as exc:
        raise ValueError(f"the FULLTREE answer is not XML: {exc}") from None
    blocks = [element for element in root if element.tag == "BehaviorTree"]
    if not blocks:
        raise ValueError("the FULLTREE answer has no <BehaviorTree>")
    subtree_uids: dict[str, int] = {}  # _fullpath of a SubTree node -> its uid
    shapes: dict[int, NodeShape] = {}
    pending: list[tuple[ET.Element, str]] = []  # (block, its _fullpath)
    for block in blocks:
        pending.append((block, block.get("_fullpath", "")))
    for block, path in pending:
        parent = 0 if not path else subtree_uids.get(path)
        if parent is None:
            raise ValueError(f"the block of instance '{path}' has no SubTree node before it")
        todo = [(child, parent) for child in reversed(list(block))]
        while todo:
            element, owner = todo.pop()
            uid_text = element.get("_uid")
            if uid_text is None or not uid_text.isdigit():
                raise ValueError(f"<{element.tag}> has no _uid")
            uid = int(uid_text)
            is_subtree = element.tag == "SubTree"
            shapes[uid] = NodeShape(uid, element.tag, None if is_subtree else element.get("name", element.tag),
                                    element.get("ID") if is_subtree else None, owner)
            if is_subtree:
                subtree_uids[element.get("_fullpath", "")] = uid
            else:
                todo.extend((child, uid) for child in reversed(list(element)))
    return shapes


def carve_nodes(tree: Tree) -> dict[int, NodeShape]:
    """The nodes of ``tree`` as a BT.CPP 4 executor's FULLTREE gives them."""
    return executor_nodes(fulltree_xml(tree))


def first_difference(tree: Tree, found: dict[int, NodeShape]) -> str | None:
    """Where the executor's tree (``found``) first differs from ``tree``, in uid order; None when it does not."""
    expected = carve_nodes(tree)
    for uid in sorted(set(expected) | set(found)):
        mine, theirs = expected.get(uid), found.get(uid)
        if mine == theirs:
            continue
        where = f" ({tree.node(uid).location})" if uid in expected else ""
        if theirs is None:
            return f"uid {uid}: expected {mine}{where}, found no node (the executor's tree has {len(found)} nodes, " \
                   f"TREE.xml {len(expected)})"
        if mine is None:
            return f"uid {uid}: expected no node (TREE.xml has {len(expected)}), found {theirs}"
        return f"uid {uid}: expected {mine}{where}, found {theirs}"
    return None


def check_same_tree(tree: Tree, xml_text: str, tree_file: str, address: str) -> None:
    """Raises :class:`TreeDiffers` (exit code 2) when the executor at ``address`` runs another tree."""
    try:
        found = executor_nodes(xml_text)
    except ValueError as exc:
        raise TreeDiffers(f"{address} answered FULLTREE with what carve cannot read: {exc}") from None
    difference = first_difference(tree, found)
    if difference is not None:
        raise TreeDiffers(f"the executor at {address} runs another tree than {tree_file}: {difference}",
                          expected=f"the executor's tree to be {tree_file} (the same nodes, names and structure, "
                                   "in BT.CPP's uid order)")
