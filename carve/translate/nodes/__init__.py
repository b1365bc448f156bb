"""The symbolic tick semantics of each node family, one module per :mod:`carve.runtime.nodes`
module of the same name; :mod:`carve.translate.semantics` dispatches to them."""
