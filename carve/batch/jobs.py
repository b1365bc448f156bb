"""What ``carve verify PATH...`` verifies: (tree, properties) pairs.

The paths are read left to right:

- a tree file (``.xml``) is followed by its properties file (``.yaml``): the classic
  ``carve verify TREE PROPS``;
- a directory stands for every tree under it (recursively, in name order) that has a
  properties file of the same name beside it (``mission.xml`` with ``mission.yaml``);
  trees without one are listed in :attr:`Jobs.unpaired`;
- any other ``.yaml`` file is a list of pairs, paths relative to the list::

      - tree: nav/mission.xml
        properties: nav/mission.props.yaml
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from carve.errors import CarveError
from carve.model.yaml_source import as_list, as_map, as_text, check_keys, error_at, load_yaml

_TREE_SUFFIX = ".xml"
_YAML_SUFFIXES = (".yaml", ".yml")
_LIST_KEYS = ("tree", "properties", "description")
_USAGE = "TREE.xml PROPS.yaml, a directory of trees with PROPS beside them, or a list file (.yaml)"


@dataclass(frozen=True)
class Job:
    """One tree with the properties file it is verified against."""

    tree: str
    properties: str

    @property
    def label(self) -> str:
        return f"{self.tree} with {self.properties}"


@dataclass(frozen=True)
class Jobs:
    """The pairs to verify, in the order given, and the trees of directories left out."""

    pairs: tuple[Job, ...]
    unpaired: tuple[str, ...] = ()


def collect(paths: Sequence[str]) -> Jobs:
    """The jobs ``paths`` name (see the module's docstring); a pair named twice is kept once."""
    pairs: list[Job] = []
    unpaired: list[str] = []
    rest = list(paths)
    while rest:
        path = rest.pop(0)
        target = Path(path)
        if target.is_dir():
            found, missing = _directory(target)
            pairs.extend(found)
            unpaired.extend(missing)
        elif target.suffix == _TREE_SUFFIX:
            if not rest or Path(rest[0]).suffix not in _YAML_SUFFIXES:
                raise CarveError(f"the tree '{path}' is not followed by its properties file",
                                 expected="TREE.xml PROPS.yaml", found=rest[0] if rest else "nothing after it")
            _must_exist(path)
            properties = rest.pop(0)
            _must_exist(properties)
            pairs.append(Job(path, properties))
        elif target.suffix in _YAML_SUFFIXES:
            _must_exist(path)
            pairs.extend(_list_file(path))
        else:
            _must_exist(path)
            raise CarveError(f"'{path}' is neither a tree, a directory nor a list of trees", expected=_USAGE,
                             found=path)
    if not pairs:
        raise CarveError("no tree to verify" + (f": no properties file beside {', '.join(unpaired)}"
                                                 if unpaired else ""), expected=_USAGE)
    return Jobs(tuple(dict.fromkeys(pairs)), tuple(unpaired))


def _must_exist(path: str) -> None:
    if not Path(path).exists():
        parent = Path(path).parent
        siblings = sorted(p.name for p in parent.iterdir()) if parent.is_dir() else None
        raise CarveError(f"no such file: '{path}'", found=Path(path).name, choices=siblings)


def _directory(root: Path) -> tuple[list[Job], list[str]]:
    pairs: list[Job] = []
    unpaired: list[str] = []
    for tree in sorted(root.rglob(f"*{_TREE_SUFFIX}")):
        beside = [tree.with_suffix(suffix) for suffix in _YAML_SUFFIXES]
        properties = next((p for p in beside if p.is_file()), None)
        if properties is None:
            unpaired.append(str(tree))
        else:
            pairs.append(Job(str(tree), str(properties)))
    return pairs, unpaired


def _list_file(path: str) -> list[Job]:
    base = Path(path).parent
    jobs: list[Job] = []
    for item in as_list(load_yaml(path), "a list of trees"):
        entry = as_map(item, "an entry of a list of trees")
        check_keys(entry, "an entry of a list of trees", _LIST_KEYS, ("tree", "properties"))
        named = {key.text: value for key, value in entry}
        resolved = []
        for key in ("tree", "properties"):
            target = base / as_text(named[key], f"'{key}'")
            if not target.is_file():
                raise error_at(named[key], f"the {key} file '{target}' does not exist", found=str(target))
            resolved.append(str(target))
        jobs.append(Job(resolved[0], resolved[1]))
    return jobs
