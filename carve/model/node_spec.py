"""What the loader must know of a node type: a :class:`NodeSpec`."""

from __future__ import annotations

from dataclasses import dataclass

from carve.model.ir import Category, PortModel

UNBOUNDED = -1
#: The XML formats a spec belongs to when it does not say otherwise.
BOTH_FORMATS = frozenset({3, 4})


@dataclass(frozen=True, slots=True)
class NodeSpec:
    """What the loader must know of a node type."""

    id: str
    category: Category
    min_children: int = 0
    max_children: int = 0  # UNBOUNDED for any number
    ports: tuple[PortModel, ...] = ()
    description: str = ""
    #: True when attributes other than the declared ports are allowed (nodes whose
    #: ports are not known, such as third-party nodes registered without a model).
    open_ports: bool = False
    #: Ports without a default that BT.CPP requires when the node is ticked.
    required: tuple[str, ...] = ()
    #: The ``BTCPP_format`` versions whose factory registers this ID.
    formats: frozenset[int] = BOTH_FORMATS
    #: Where a node type that is not carve's own comes from ("the plugin X (file)"); "": carve's.
    origin: str = ""

    def port(self, name: str) -> PortModel | None:
        for port in self.ports:
            if port.name == name:
                return port
        return None

    def accepts_children(self, count: int) -> bool:
        return count >= self.min_children and (self.max_children == UNBOUNDED or count <= self.max_children)

    def arity_text(self) -> str:
        if self.max_children == UNBOUNDED:
            return f"at least {self.min_children} child" + ("ren" if self.min_children != 1 else "")
        if self.min_children == self.max_children:
            n = self.min_children
            return "no children" if n == 0 else f"exactly {n} child" + ("ren" if n != 1 else "")
        return f"{self.min_children} to {self.max_children} children"
