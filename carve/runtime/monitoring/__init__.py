"""Runtime monitors: the contracts and properties ``carve verify`` checks, checked on a run.

Built from the same contracts and properties files, evaluated after every tick on what
actually happened (the leaves' answers, the nodes' returns, the world as the observers
report it, the skills' tick timings and faults). Modules:

- ``facts``: what each node did, from the executor's observing engine and the recorded leaf calls.
- ``expressions``: contract and property expressions on observed states.
- ``verdicts``: satisfied / violated / pending, per monitor, and violation events.
- ``contracts``: per skill leaf: precondition, outcome guards and effects, durations, halts.
- ``world``: initial values, domains, the frame (nothing changes unexplained), observability.
- ``propagation``: every tick sent, received, answered in time; skill faults.
- ``properties``: the properties file's monitors (safety live, liveness at the end).
- ``run_monitor``: ``RunMonitor``, the executor's observer tying them together.
"""
