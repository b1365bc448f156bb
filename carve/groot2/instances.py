"""The subtree instances of a tree, as BehaviorTree.CPP 4 builds them (``Tree::subtrees``).

BT.CPP's ``XMLParser`` instantiates the main tree, and every SubTree node anew, as one
``Tree::Subtree``: appended to the tree's list when its SubTree node is created, so the
list is the main tree, then the SubTree nodes in depth-first pre-order (uid order). Each
holds the nodes created while its own XML was walked: its SubTree nodes, not what they
instantiate. An instance's name (``instance_name``) is its parent's, ``/``, then the SubTree
node's ``name`` attribute, or else ``<ID>::<uid>``; the main tree's is empty, and the
publisher calls it by its tree ID. Groot2Publisher writes the status buffer, and
FULLTREE its ``<BehaviorTree>`` blocks, instance by instance in this order, and answers
BLACKBOARD for these names.

carve's IR keeps a SubTree node's name, not whether the attribute was written: a name
equal to the SubTree's ID is read as no name (BT.CPP would then name the instance
``<ID>`` instead of ``<ID>::<uid>``).
"""

from __future__ import annotations

from dataclasses import dataclass

from carve.model.ir import Node, Tree


@dataclass(frozen=True, slots=True)
class Instance:
    """One instantiated tree: the main tree (``subtree_uid`` 0) or what a SubTree node instantiates."""

    tree_id: str
    path: str  # BT.CPP's instance_name: "" for the main tree
    root: Node  # the first node of this instance
    subtree_uid: int  # the SubTree node that instantiates it; 0 for the main tree
    uids: tuple[int, ...]  # its nodes, in creation (uid) order, its SubTree nodes included
    scope: int  # the blackboard its nodes use: a SubTree node's uid, 0 for the root blackboard

    @property
    def name(self) -> str:
        """What BLACKBOARD requests call this instance's blackboard."""
        return self.path or self.tree_id


def subtree_path(parent: str, node: Node) -> str:
    """The instance name of what SubTree ``node`` instantiates, in an instance named ``parent``."""
    assert node.subtree is not None
    own = node.name if node.name != node.subtree.tree_id else f"{node.subtree.tree_id}::{node.uid}"
    return f"{parent}/{own}" if parent else own


def instances(tree: Tree) -> tuple[Instance, ...]:
    """Every instance of ``tree``, in BT.CPP's order (see the module's docstring)."""
    paths: dict[int, str] = {0: ""}
    roots: dict[int, Node] = {0: tree.root}
    ids: dict[int, str] = {0: tree.main_tree_id}
    members: dict[int, list[int]] = {0: []}
    order = [0]
    todo: list[tuple[Node, int]] = [(tree.root, 0)]  # iterative: trees may nest thousands of SubTrees
    while todo:
        node, owner = todo.pop()
        members[owner].append(node.uid)
        if node.subtree is not None and node.children:
            order.append(node.uid)
            paths[node.uid] = subtree_path(paths[owner], node)
            roots[node.uid] = node.children[0]
            ids[node.uid] = node.subtree.tree_id
            members[node.uid] = []
            todo.append((node.children[0], node.uid))
        else:
            todo.extend((child, owner) for child in reversed(node.children))
    return tuple(Instance(ids[uid], paths[uid], roots[uid], uid, tuple(members[uid]), roots[uid].scope)
                 for uid in order)
