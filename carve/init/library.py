"""The node library carve ships for Nav2 (``carve/contracts/nav2.yaml``), as init reads it."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from carve.model.contracts import ContractSet
from carve.model.contracts_yaml import PACKAGE_PREFIX, load_contracts, resolve_path

#: How a contracts file includes the library.
NAV2_LIBRARY = PACKAGE_PREFIX + "contracts/nav2.yaml"


def library_path() -> Path:
    return resolve_path(NAV2_LIBRARY, None)


@lru_cache(maxsize=1)
def nav2_library() -> ContractSet:
    """The library's contracts and world, loaded (and so checked) once."""
    return load_contracts(library_path())


def known_ids() -> frozenset[str]:
    """The leaf IDs the library has a contract for."""
    return frozenset(template.leaf_id for template in nav2_library().templates)
