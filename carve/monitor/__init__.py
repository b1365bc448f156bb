"""``carve monitor``: a running BehaviorTree.CPP 4 executor, checked live through its Groot2Publisher.

- :mod:`.client`: the ZeroMQ REQ client of the Groot2 protocol;
- :mod:`.unpack`: MessagePack decoding of the BLACKBOARD answer;
- :mod:`.structure`: FULLTREE compared with the tree carve loaded;
- :mod:`.poller`: GET_TRANSITIONS and BLACKBOARD, polled on a thread of their own;
- :mod:`.steps`: root ticks cut out of the transition stream;
- :mod:`.follow`: each tick replayed on carve's engine and checked against the stream;
- :mod:`.session`: the command, which feeds the ticks to ``carve run``'s monitors.

Only :mod:`.client` (and what uses it) needs pyzmq: ``pip install '.[groot2]'``.
"""
