"""Where ``carve init`` writes the starter files, and the refusal to overwrite them."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from carve.errors import CarveError
from carve.init.contracts import LeafTypes, starter_contracts
from carve.init.library import nav2_library
from carve.init.properties import starter_properties
from carve.model.ir import Tree


@dataclass(frozen=True)
class StarterFiles:
    """What ``carve init`` wrote."""

    contracts: Path
    properties: Path
    types: LeafTypes

    def summary(self, tree_file: str) -> str:
        lines = [f"wrote {self.contracts}", f"wrote {self.properties}"]
        if self.types.nav2:
            lines.append(f"Nav2 nodes (carve:contracts/nav2.yaml): {', '.join(self.types.nav2)}")
        if self.types.custom:
            lines.append("permissive contracts, to tighten: " + ", ".join(leaf.id for leaf in self.types.custom))
        lines.append(f"next: carve verify {tree_file} {self.properties}")
        return "\n".join(lines)


def starter_paths(tree_file: str, directory: str | None) -> tuple[Path, Path]:
    """``DIR/<stem>.contracts.yaml`` and ``DIR/<stem>.yaml`` (the properties file beside the
    tree, as ``carve verify DIR`` pairs them); DIR defaults to the tree's directory."""
    tree_path = Path(tree_file)
    folder = Path(directory) if directory is not None else tree_path.parent
    return folder / f"{tree_path.stem}.contracts.yaml", folder / f"{tree_path.stem}.yaml"


def write_starter(tree: Tree, tree_file: str, directory: str | None = None, force: bool = False) -> StarterFiles:
    """Write the starter contracts and properties of ``tree`` (loaded from ``tree_file``)."""
    contracts_path, properties_path = starter_paths(tree_file, directory)
    folder = contracts_path.parent
    if folder.exists() and not folder.is_dir():
        raise CarveError(f"-o {folder}: cannot write the starter files: it is a file, not a directory",
                         expected="a directory (created when missing)")
    existing = [str(path) for path in (contracts_path, properties_path) if path.exists()]
    if existing and not force:
        raise CarveError(f"carve init will not overwrite {' and '.join(existing)}",
                         expected="files that do not exist yet: another directory (-o DIR), or --force to "
                                  "replace them", found=", ".join(existing))
    types = LeafTypes.of(tree)
    custom = frozenset(leaf.id for leaf in types.custom)
    contracts_text = starter_contracts(tree, os.path.basename(tree_file), types)
    properties_text = starter_properties(tree, tree_file, str(properties_path), contracts_path.name,
                                         nav2_library(), custom)
    folder.mkdir(parents=True, exist_ok=True)
    contracts_path.write_text(contracts_text, encoding="utf-8")
    properties_path.write_text(properties_text, encoding="utf-8")
    return StarterFiles(contracts_path, properties_path, types)
