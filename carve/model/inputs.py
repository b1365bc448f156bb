"""A tree as the commands load it: its BT.CPP semantics and its scripting enums applied."""

from __future__ import annotations

from typing import Sequence

from carve.model.contracts_yaml import load_enums
from carve.model.enums import enums_from_options, with_enums
from carve.model.ir import Tree
from carve.model.properties_yaml import contract_paths
from carve.model.semantics import Semantics
from carve.model.xml_loader import load_tree


def load_for_command(path: str, semantics: str | None, enums: Sequence[str] = (),
                     properties: str | None = None) -> Tree:
    """The tree at ``path``, ticked with ``semantics`` ("3" or "4") when given, else its
    file's, with the scripting enums that ``properties``' contracts declare and ``enums``
    (``NAME=VALUE``, from ``--enum``). Its loader warnings are in ``Tree.warnings``."""
    tree = load_tree(path).with_semantics(Semantics.parse(semantics) if semantics else None)
    return with_enums_of(tree, enums, properties)


def with_enums_of(tree: Tree, enums: Sequence[str], properties: str | None) -> Tree:
    """``tree`` with the enums of ``properties``' contracts and of ``enums``."""
    declared = load_enums(*contract_paths(properties)) if properties else ()
    return with_enums(tree, declared + enums_from_options(enums))
