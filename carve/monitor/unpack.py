"""MessagePack decoding of the BLACKBOARD answer (BT.CPP: ``nlohmann::json::to_msgpack``).

The answer is JSON-shaped: maps, arrays, text, integers, floats, booleans and null, which
is what :func:`unpack` reads; binary, extension types and non-text map keys are
refused (:class:`UnpackError`), as no blackboard dump holds them. Written here rather
than taken from the ``msgpack`` package so that the ``groot2`` extra stays pyzmq alone;
the tests check it against ``msgpack`` and against :mod:`carve.groot2.msgpack`.
"""

from __future__ import annotations

import struct
from typing import Union

Unpacked = Union[None, bool, int, float, str, list["Unpacked"], dict[str, "Unpacked"]]

#: Containers nested deeper than this are refused (a malformed answer must not exhaust the stack).
MAX_DEPTH = 200

_FIXED = {0xCC: ">B", 0xCD: ">H", 0xCE: ">I", 0xCF: ">Q", 0xD0: ">b", 0xD1: ">h", 0xD2: ">i", 0xD3: ">q",
          0xCA: ">f", 0xCB: ">d"}
_LENGTHS = {0xD9: ">B", 0xDA: ">H", 0xDB: ">I", 0xDC: ">H", 0xDD: ">I", 0xDE: ">H", 0xDF: ">I"}


class UnpackError(ValueError):
    """Bytes that are not one MessagePack value of the JSON shape."""


def unpack(data: bytes) -> Unpacked:
    """The one value ``data`` encodes (nothing may follow it)."""
    reader = _Reader(bytes(data))
    value = reader.value(0)
    if reader.offset != len(reader.data):
        raise UnpackError(f"{len(reader.data) - reader.offset} bytes follow the value at byte {reader.offset}")
    return value


class _Reader:
    def __init__(self, data: bytes) -> None:
        self.data = data
        self.offset = 0

    def take(self, count: int) -> bytes:
        end = self.offset + count
        if end > len(self.data):
            raise UnpackError(f"the answer ends at byte {len(self.data)}; a value needs {count} bytes from byte "
                              f"{self.offset}")
        chunk = self.data[self.offset:end]
        self.offset = end
        return chunk

    def number(self, form: str) -> int | float:
        value: int | float = struct.unpack(form, self.take(struct.calcsize(form)))[0]
        return value

    def value(self, depth: int) -> Unpacked:
        if depth > MAX_DEPTH:
            raise UnpackError(f"containers nested more than {MAX_DEPTH} deep")
        marker = self.take(1)[0]
        if marker <= 0x7F:
            return marker
        if marker >= 0xE0:
            return marker - 0x100
        if 0xA0 <= marker <= 0xBF:
            return self.text(marker & 0x1F)
        if 0x90 <= marker <= 0x9F:
            return self.array(marker & 0x0F, depth)
        if 0x80 <= marker <= 0x8F:
            return self.map(marker & 0x0F, depth)
        if marker == 0xC0:
            return None
        if marker in (0xC2, 0xC3):
            return marker == 0xC3
        form = _FIXED.get(marker)
        if form is not None:
            return self.number(form)
        form = _LENGTHS.get(marker)
        if form is not None:
            length = int(self.number(form))
            if marker <= 0xDB:
                return self.text(length)
            return self.array(length, depth) if marker <= 0xDD else self.map(length, depth)
        raise UnpackError(f"byte {self.offset - 1}: marker 0x{marker:02x} (binary or extension data) is not "
                          "JSON-shaped")

    def text(self, length: int) -> str:
        start = self.offset
        try:
            return self.take(length).decode("utf-8")
        except UnicodeDecodeError:
            raise UnpackError(f"byte {start}: a text of {length} bytes is not UTF-8") from None

    def array(self, length: int, depth: int) -> list[Unpacked]:
        return [self.value(depth + 1) for _ in range(length)]

    def map(self, length: int, depth: int) -> dict[str, Unpacked]:
        out: dict[str, Unpacked] = {}
        for _ in range(length):
            at = self.offset
            key = self.value(depth + 1)
            if not isinstance(key, str):
                raise UnpackError(f"byte {at}: a map key is {type(key).__name__}, not text")
            out[key] = self.value(depth + 1)
        return out
