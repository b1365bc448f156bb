"""The skill side of carve: the Thrift interface of the skills and of the blackboard.

Each BT leaf is a client of a "tick server" (a skill's glue code, usually another
process), as in the CARVE project; a blackboard service holds what the skills know
about targets. Modules (nothing is imported here, so ``carve.skills.contracts`` stays
free of thriftpy2):

- ``interface``: ``bt_request.thrift`` loaded as ``thrift``; ``Action``; status mapping.
- ``tick_server``: ``TickServer`` (synchronous skills) and ``AsyncTickServer``.
- ``blackboard``: ``BlackboardServer`` and its ``.ini`` files.
- ``registry``: names -> addresses (``FileRegistry``, ``NameServiceRegistry``, ``NameServer``).
- ``client``: ``RemoteLeaves``, the runtime's ``Leaves`` over the network.
- ``local``: ``LocalLeaves``, the same in-process.
- ``faults``: ``SkillFault``, ``FaultKind``, ``TickTiming``.
- ``serve``: ``carve skills serve CONFIG`` (``main(argv)``, ``Serving``).
- ``transport``, ``leaves``: what the others share (YAML files are read by
  :mod:`carve.model.yaml_source`).
"""
