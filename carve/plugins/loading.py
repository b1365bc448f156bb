"""Finding plugins and reading their node types: ``--plugin`` and the ``carve.nodes`` entry points.

A plugin is a Python module whose top level defines :data:`NODES_ATTRIBUTE`, an explicit
list of :class:`~carve.plugins.node_type.NodeType`: importing it registers nothing, carve
reads the list. ``--plugin my_nodes`` imports a module from the Python path,
``--plugin path/to/my_nodes.py`` a file. An installed distribution offers one through
the entry point group :data:`ENTRY_POINT_GROUP` (``my_nodes = "my_pkg.nodes"``, or
``"my_pkg.nodes:CARVE_NODES"`` for the list itself), which every command that loads a
tree uses.

Every failure (the module cannot be found or imported, it has no list, a node type in
it is badly declared) is a :class:`~carve.errors.CarveError` naming the plugin, at the
plugin's line where carve can tell it.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import re
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Callable

from carve.errors import CarveError, SourceLocation
from carve.plugins.node_type import NodeType

#: The entry point group of installed plugins.
ENTRY_POINT_GROUP = "carve.nodes"
#: The module attribute that lists a plugin's node types.
NODES_ATTRIBUTE = "CARVE_NODES"


@dataclass(frozen=True)
class Plugin:
    """A plugin's node types, and where they come from."""

    name: str  # as the user knows it: the --plugin argument, or the entry point's name
    origin: str  # how carve found it
    file: str | None  # the module's file (what the tree's meaning depends on)
    node_types: tuple[NodeType, ...]

    def __str__(self) -> str:
        return f"the plugin {self.name} ({self.origin})"


def load_plugin(name: str) -> Plugin:
    """The plugin ``--plugin name`` names: a module on the Python path, or a ``.py`` file."""
    is_file = _is_file(name)
    origin = f"--plugin {name}"
    module = _imported(name, origin, (lambda: _import_file(name)) if is_file else (lambda: _import_module(name)),
                       name)
    assert isinstance(module, ModuleType)  # what both importers return
    # a file as named (the verdict cache keys on the names too: the same on every checkout)
    return Plugin(name, origin, name if is_file else module.__file__, _node_types(name, origin, module))


def installed_plugins() -> tuple[Plugin, ...]:
    """The plugins of the installed distributions' ``carve.nodes`` entry points."""
    plugins = []
    for point in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        distribution = point.dist.name if point.dist is not None else "an unnamed distribution"
        origin = f"entry point {ENTRY_POINT_GROUP}: {point.name} = {point.value}, of {distribution}"
        loaded = _imported(point.name, origin, point.load, point.module)
        module = loaded if isinstance(loaded, ModuleType) else None
        listed = _node_types(point.name, origin, module) if module is not None else \
            _listed(point.name, origin, loaded, f"{point.value} (the entry point's object)")
        plugins.append(Plugin(point.name, origin, getattr(module or sys.modules.get(point.module), "__file__", None),
                              listed))
    return tuple(plugins)


def _is_file(name: str) -> bool:
    """Whether ``--plugin name`` names a file rather than a module."""
    return name.endswith(".py") or "/" in name or "\\" in name


def _import_module(name: str) -> ModuleType:
    return importlib.import_module(name)


def _import_file(name: str) -> ModuleType:
    path = Path(name)
    if not path.is_file():
        raise CarveError(f"the plugin {name} is not found", SourceLocation(name),
                         expected="a Python file (path/to/my_nodes.py), or a module on the Python path (my_nodes)",
                         found="no such file" if not path.exists() else "not a file")
    # a module name of its own per file: two plugins may share a file name
    digest = hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:8]
    module_name = f"carve_plugin_{re.sub(r'[^0-9A-Za-z_]', '_', path.stem)}_{digest}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise CarveError(f"the plugin {name} cannot be imported: Python does not load files of this kind",
                         SourceLocation(name), expected="a .py file", found=path.suffix or "no suffix")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # dataclasses and pickling look the module up by name
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[module_name]
        raise
    return module


def _imported(name: str, origin: str, load: Callable[[], object], module: str) -> object:
    """What ``load`` returns; every way it fails as an error that names the plugin (whose
    code is the file or module ``module``)."""
    try:
        return load()
    except CarveError as error:
        if error.message.startswith(f"the plugin {name} "):
            raise
        # a NodeType of the plugin refused its declaration, at the plugin's line
        raise CarveError(f"the plugin {name} ({origin}) declares a bad node: {error.message}", error.location,
                         expected=error.expected, found=error.found, choices=error.choices) from None
    except SyntaxError as error:
        raise CarveError(f"the plugin {name} ({origin}) cannot be imported: a syntax error: {error.msg}",
                         SourceLocation(error.filename or name, error.lineno or 0, error.offset or 0),
                         source_line=error.text) from None
    except ModuleNotFoundError as error:
        if error.name is not None and name.split(".")[:len(error.name.split("."))] == error.name.split("."):
            raise CarveError(f"the plugin {name} is not found: there is no module {error.name} on the Python path",
                             expected="a module on the Python path (install it, or add its directory to "
                                      "PYTHONPATH), or a file: --plugin path/to/my_nodes.py",
                             found=name) from None
        raise _import_failure(name, origin, error, module) from None
    except (Exception, SystemExit) as error:
        raise _import_failure(name, origin, error, module) from None


def _import_failure(name: str, origin: str, error: BaseException, module: str) -> CarveError:
    """The error of a plugin whose code raised while it was imported, at the plugin's line
    that raised (the innermost in its directory: not in a library it called)."""
    frames = [frame for frame in traceback.extract_tb(error.__traceback__) if not frame.filename.startswith("<")]
    home = _directory(module)
    own = [frame for frame in frames if home is not None and Path(frame.filename).resolve().is_relative_to(home)]
    message = f"the plugin {name} ({origin}) cannot be imported: {type(error).__name__}: {error}"
    if not frames:
        return CarveError(message)
    frame = (own or frames)[-1]
    return CarveError(message, SourceLocation(frame.filename, frame.lineno or 0), source_line=frame.line)


def _directory(module: str) -> Path | None:
    """The directory of the plugin's code: its file's, or its module's (or package's)."""
    if _is_file(module):
        return Path(module).resolve().parent
    try:
        spec = importlib.util.find_spec(module.split(".")[0])
    except (ImportError, ValueError):
        return None
    if spec is None or spec.origin is None:
        return None
    return Path(spec.origin).resolve().parent


def _node_types(name: str, origin: str, module: ModuleType) -> tuple[NodeType, ...]:
    if not hasattr(module, NODES_ATTRIBUTE):
        raise CarveError(f"the plugin {name} ({origin}) defines no {NODES_ATTRIBUTE}",
                         SourceLocation(module.__file__) if module.__file__ else None,
                         expected=f"{NODES_ATTRIBUTE} = [NodeType(...), ...] at the top level of the module",
                         found=", ".join(sorted(n for n in vars(module) if n.isupper())) or "no upper-case name")
    return _listed(name, origin, getattr(module, NODES_ATTRIBUTE), NODES_ATTRIBUTE)


def _listed(name: str, origin: str, listed: object, what: str) -> tuple[NodeType, ...]:
    if not isinstance(listed, (list, tuple)):
        raise CarveError(f"the plugin {name} ({origin}): {what} is not a list of node types",
                         expected="a list of carve.plugins.NodeType", found=type(listed).__name__)
    for index, item in enumerate(listed):
        if not isinstance(item, NodeType):
            raise CarveError(f"the plugin {name} ({origin}): item {index} of {what} is not a NodeType",
                             expected="carve.plugins.NodeType(id=..., category=..., runner=...)",
                             found=f"{type(item).__name__}: {item!r}"[:200])
    return tuple(listed)
