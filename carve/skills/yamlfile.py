"""YAML (and so JSON) files whose mappings remember the line of each key.

The registry file and the ``carve skills serve`` configuration are small; their
problems are reported at ``file:line`` through :class:`Located` mappings.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from carve.errors import CarveError, SourceLocation


class Located(dict[str, Any]):
    """A mapping read from YAML, with the line of the mapping and of each key (from 1)."""

    def __init__(self, file: str, line: int) -> None:
        super().__init__()
        self.file = file
        self.line = line
        self.lines: dict[str, int] = {}

    def where(self, key: str | None = None) -> SourceLocation:
        """The location of ``key`` (of the mapping itself when None or absent)."""
        return SourceLocation(self.file, self.lines.get(key, self.line) if key is not None else self.line)


class _Loader(yaml.SafeLoader):
    file = "<yaml>"


def _mapping(loader: _Loader, node: yaml.MappingNode) -> Located:
    loader.flatten_mapping(node)
    result = Located(loader.file, node.start_mark.line + 1)
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        if not isinstance(key, str):
            raise CarveError("keys must be text", SourceLocation(loader.file, line), found=repr(key))
        if key in result:
            raise CarveError(f"duplicate key '{key}' (first at line {result.lines[key]})",
                             SourceLocation(loader.file, line))
        result[key] = loader.construct_object(value_node, deep=True)
        result.lines[key] = line
    return result


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


def load_yaml(path: str | Path) -> Any:
    """The document in ``path``; mappings are :class:`Located`. CarveError at file:line."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise CarveError(f"cannot read the file: {exc.strerror or exc}", SourceLocation(str(path))) from None
    loader = _Loader(text)
    loader.file = str(path)
    try:
        return loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = SourceLocation(str(path), mark.line + 1, mark.column + 1) if mark else SourceLocation(str(path))
        raise CarveError(f"not valid YAML: {exc.problem or exc.context}", where) from None
    except yaml.YAMLError as exc:
        raise CarveError(f"not valid YAML: {exc}", SourceLocation(str(path))) from None
    finally:
        loader.dispose()
