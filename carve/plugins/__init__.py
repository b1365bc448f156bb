"""carve's plugin API: a project's own control nodes and decorators, without editing carve.

A plugin is a module that lists its node types::

    from carve.plugins import DecoratorRunner, NodeType, inout_port

    class RestoreConfigRunner(DecoratorRunner):
        def tick(self) -> int: ...

    CARVE_NODES = [NodeType(id="RestoreConfig", category="decorator", runner=RestoreConfigRunner,
                            ports=[inout_port("entry", required=True)])]

and ``carve verify|run|tick|lint|show --plugin my_nodes`` (or ``--plugin path/to/my_nodes.py``,
or an installed distribution's ``carve.nodes`` entry point) uses it. The runner extends
:class:`Runner` (a control node) or :class:`DecoratorRunner` (a decorator), the classes
carve's own nodes extend; its hooks are documented there and in carve's
``docs/plugins.md``. The explicit engine and the runtime tick it; the symbolic engines do
not translate it, and say UNKNOWN. Leaves are not plugins: a leaf declared in a tree's
``<TreeNodesModel>`` or in a palette (``--nodes FILE.xml``) behaves as its contract or
skill says.
"""

from carve.model.ir import Node
from carve.plugins.loading import ENTRY_POINT_GROUP, NODES_ATTRIBUTE, Plugin
from carve.plugins.node_type import NodeType, Port, inout_port, input_port, output_port
from carve.plugins.sources import NodeSources, node_sources
from carve.runtime.machine import Machine, TickError
from carve.runtime.nodes.base import DecoratorRunner, Runner, RunnerError, as_bool, as_int, port_bool
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS

__all__ = [
    "ENTRY_POINT_GROUP", "NODES_ATTRIBUTE", "NodeType", "Port", "input_port", "output_port", "inout_port",
    "Runner", "DecoratorRunner", "RunnerError", "TickError", "Machine", "Node", "as_bool", "as_int", "port_bool",
    "IDLE", "RUNNING", "SUCCESS", "FAILURE", "SKIPPED", "Plugin", "NodeSources", "node_sources",
]
