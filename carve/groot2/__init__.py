"""Groot2's monitoring protocol: ``carve run --groot2`` serves a run as BT.CPP 4's Groot2Publisher does.

- :mod:`.protocol`: the wire format (headers, request types, status bytes, transitions);
- :mod:`.instances`: the subtree instances BT.CPP builds for the XML, in its order;
- :mod:`.tree_xml`: the tree as the FULLTREE request answers it (``_uid``, ``_fullpath``);
- :mod:`.msgpack`: the encoding of the BLACKBOARD answer;
- :mod:`.statuses`: the status bytes and transitions, tick by tick;
- :mod:`.publisher`: the server (needs pyzmq: ``pip install '.[groot2]'``).

Only :mod:`.publisher` imports pyzmq; everything else is pure encoding, usable by a client.
"""

from __future__ import annotations

#: Groot2Publisher's default server port; it binds this port and the next one.
DEFAULT_PORT = 1667

#: How to get pyzmq, said by every error about it.
INSTALL_HINT = "pip install '.[groot2]'"


def zmq_missing() -> str | None:
    """Why the publisher cannot run here (pyzmq is not installed), or None when it can."""
    try:
        import zmq  # noqa: F401
    except ImportError as exc:
        return f"--groot2 needs pyzmq ({exc}): {INSTALL_HINT}"
    return None
