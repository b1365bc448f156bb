"""The node types one command uses besides carve's own: plugins and palettes.

:func:`node_sources` reads the plugins (``--plugin``, and the installed ones) and the
palettes (``--nodes``), checks that no two of them declare one ID (nor one that carve
has), and makes the loader and the runtime know them for the duration of a block:
:func:`carve.model.registry.extended` and :func:`carve.runtime.registry.extended`.
"""

from __future__ import annotations

import dataclasses

from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

from carve.errors import CarveError
from carve.model import registry as model_registry
from carve.model.ir import LoadWarning, NodeModel
from carve.model.xml_loader import read_palette
from carve.plugins.guard import guarded
from carve.plugins.loading import Plugin, installed_plugins, load_plugin
from carve.plugins.node_type import NodeType
from carve.runtime import registry as runtime_registry


@dataclass(frozen=True)
class NodeSources:
    """What a command uses besides carve's own node types."""

    plugins: tuple[Plugin, ...]
    warnings: tuple[LoadWarning, ...]  # of reading the palettes


@contextmanager
def node_sources(plugins: Sequence[str] = (), palettes: Sequence[str] = (),
                 installed: bool = True) -> Iterator[NodeSources]:
    """Within the block, the node types of ``plugins`` (and, with ``installed``, of the
    installed plugins) and the models of ``palettes`` are known to every tree loaded."""
    loaded = [load_plugin(name) for name in dict.fromkeys(plugins)]
    if installed:
        named = {Path(plugin.file).resolve() for plugin in loaded if plugin.file}  # each once, however named
        loaded += [plugin for plugin in installed_plugins() if plugin.file is None or
                   Path(plugin.file).resolve() not in named]
    types = _distinct(loaded)
    models, warnings = _palette_models(palettes)
    sources = list(dict.fromkeys(palettes)) + [plugin.file for plugin in loaded if plugin.file]
    specs = [dataclasses.replace(node_type.spec(), origin=str(plugin)) for node_type, plugin in types]
    with model_registry.extended(specs, models, sources), \
            runtime_registry.extended({node_type.id: guarded(node_type.runner, node_type.id, plugin)
                                       for node_type, plugin in types}):
        yield NodeSources(tuple(loaded), warnings)


def _distinct(plugins: Sequence[Plugin]) -> list[tuple[NodeType, Plugin]]:
    """Every plugin's node types, none of an ID that carve or an earlier plugin has."""
    found: dict[str, tuple[NodeType, Plugin]] = {}
    for plugin in plugins:
        for node_type in plugin.node_types:
            known = model_registry.lookup(node_type.id, 4) or model_registry.lookup(node_type.id, 3)
            if known is not None or node_type.id in model_registry.RETIRED:
                raise CarveError(f"{plugin} declares the node type {node_type.id}, which carve has already",
                                 node_type.location, expected="an ID that is not one of carve's (or BT.CPP's) own",
                                 found=node_type.id)
            if node_type.id in found:
                first, other = found[node_type.id]
                raise CarveError(f"{plugin} declares the node type {node_type.id}, which {other} declares too "
                                 f"({first.location})", node_type.location,
                                 expected="each node type in one plugin", found=node_type.id)
            found[node_type.id] = (node_type, plugin)
    return list(found.values())


def _palette_models(paths: Sequence[str]) -> tuple[tuple[NodeModel, ...], tuple[LoadWarning, ...]]:
    """The models of the palettes, each ID modelled once (or the same way by each)."""
    models: dict[str, NodeModel] = {}
    warnings: list[LoadWarning] = []
    for path in dict.fromkeys(paths):
        palette = read_palette(path)
        warnings += palette.warnings
        for model in palette.models:
            first = models.setdefault(model.id, model)
            if (first.category, first.ports) != (model.category, model.ports):
                raise CarveError(f"two palettes model {model.id} differently (the first at {first.location})",
                                 model.location, expected=f"one model of {model.id}, or the same in each palette",
                                 found=f"{model.category.value} with the ports "
                                       f"{', '.join(p.name for p in model.ports) or '(none)'}")
    return tuple(models.values()), tuple(warnings)
