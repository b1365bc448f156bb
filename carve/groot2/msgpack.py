"""MessagePack, the encoding of the BLACKBOARD answer (BT.CPP: ``nlohmann::json::to_msgpack``).

Only what a blackboard dump holds: maps with text keys, lists, text, integers, floats,
booleans and null, each in the shortest form the MessagePack specification allows
(integers that are not negative in the unsigned forms, as nlohmann's encoder does;
every float as a 64-bit float). Big-endian, as the specification says.
"""

from __future__ import annotations

import struct
from typing import Mapping, Sequence, Union

Packable = Union[None, bool, int, float, str, Sequence["Packable"], Mapping[str, "Packable"]]


def pack(value: Packable) -> bytes:
    """``value`` in MessagePack."""
    out = bytearray()
    _pack(value, out)
    return bytes(out)


def _pack(value: Packable, out: bytearray) -> None:
    if value is None:
        out.append(0xC0)
    elif value is True:
        out.append(0xC3)
    elif value is False:
        out.append(0xC2)
    elif isinstance(value, int):
        _pack_int(value, out)
    elif isinstance(value, float):
        out += b"\xcb" + struct.pack(">d", value)
    elif isinstance(value, str):
        data = value.encode("utf-8")
        _length(len(data), out, fix=(0xA0, 32), forms=(b"\xd9", b"\xda", b"\xdb"))
        out += data
    elif isinstance(value, Mapping):
        _length(len(value), out, fix=(0x80, 16), forms=(None, b"\xde", b"\xdf"))
        for key, item in value.items():
            _pack(str(key), out)
            _pack(item, out)
    elif isinstance(value, Sequence):
        _length(len(value), out, fix=(0x90, 16), forms=(None, b"\xdc", b"\xdd"))
        for item in value:
            _pack(item, out)
    else:
        raise TypeError(f"MessagePack of a {type(value).__name__} is not written here")


def _pack_int(value: int, out: bytearray) -> None:
    if 0 <= value < 0x80:
        out.append(value)
    elif -32 <= value < 0:
        out.append(value & 0xFF)  # negative fixint
    elif value >= 0:
        for marker, form, limit in ((0xCC, ">B", 1 << 8), (0xCD, ">H", 1 << 16), (0xCE, ">I", 1 << 32),
                                    (0xCF, ">Q", 1 << 64)):
            if value < limit:
                out.append(marker)
                out += struct.pack(form, value)
                return
        raise OverflowError(f"{value} does not fit in 64 bits")
    else:
        for marker, form, limit in ((0xD0, ">b", 1 << 7), (0xD1, ">h", 1 << 15), (0xD2, ">i", 1 << 31),
                                    (0xD3, ">q", 1 << 63)):
            if value >= -limit:
                out.append(marker)
                out += struct.pack(form, value)
                return
        raise OverflowError(f"{value} does not fit in 64 bits")


def _length(length: int, out: bytearray, fix: tuple[int, int], forms: tuple[bytes | None, bytes, bytes]) -> None:
    """The header of a text, map or list of ``length`` items: the fix form, else 8-, 16- or 32-bit lengths."""
    base, fix_limit = fix
    if length < fix_limit:
        out.append(base | length)
        return
    for marker, form, limit in zip(forms, (">B", ">H", ">I"), (1 << 8, 1 << 16, 1 << 32)):
        if marker is not None and length < limit:
            out += marker + struct.pack(form, length)
            return
    raise OverflowError(f"{length} items are too many for MessagePack")
