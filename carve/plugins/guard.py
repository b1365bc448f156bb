"""A plugin's runner whose own code raises is the plugin's error, not carve's.

:func:`guarded` wraps a plugin's runner class: an exception raised in the plugin's own
file (its innermost frame is there) by the constructor, ``tick`` or ``halt`` becomes a
:class:`~carve.runtime.machine.TickError` at the node that names the plugin and the line
that raised, so the user sees their bug as bad input (exit 2), not as a failure of
carve. Exceptions that only pass through the plugin's code (a child's tick error, the
explicit engine's own signals) and carve's errors (a RunnerError the plugin raises on
purpose) go on untouched.
"""

from __future__ import annotations

import traceback
from pathlib import Path

from carve.errors import CarveError
from carve.model.ir import Node
from carve.plugins.loading import Plugin
from carve.runtime.machine import Machine, TickError
from carve.runtime.nodes.base import Runner


def guarded(runner: type[Runner], node_id: str, plugin: Plugin) -> type[Runner]:
    """``runner`` with its exceptions blamed on ``plugin`` (unchanged when the plugin has no file)."""
    if plugin.file is None:
        return runner
    home = Path(plugin.file).resolve()

    def blamed(exc: Exception, node: Node, hook: str) -> Exception:
        frames = traceback.extract_tb(exc.__traceback__)
        if isinstance(exc, CarveError) or not frames or Path(frames[-1].filename).resolve() != home:
            return exc
        where = f"{frames[-1].filename}:{frames[-1].lineno}"
        return TickError(f"{node.name}: {node_id}'s {hook} in {plugin} raised {type(exc).__name__}: {exc} "
                         f"(at {where})", node.location,
                         expected="a runner that returns a status, or raises carve.plugins.TickError",
                         found=f"{type(exc).__name__} at {where}")

    class Guarded(runner):  # type: ignore[valid-type, misc]
        def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
            try:
                super().__init__(node, machine, children)
            except Exception as exc:
                raise blamed(exc, node, "constructor") from exc

        def tick(self) -> int:
            try:
                return int(super().tick())
            except Exception as exc:
                raise blamed(exc, self.node, "tick") from exc

        def halt(self) -> None:
            try:
                super().halt()
            except Exception as exc:
                raise blamed(exc, self.node, "halt") from exc

    Guarded.__name__ = Guarded.__qualname__ = runner.__name__
    return Guarded
