"""Script errors located in the file: a script offset becomes a file line and column.

A script usually sits inside an XML attribute, so the caller passes where the text
starts. An error at offset ``n`` is reported at that file position plus ``n``, and its
``source_line`` is the script line padded to its file column, so the plain
:class:`~carve.errors.CarveError` rendering puts the caret under the offending text
even when a caller re-raises it as a ``CarveError`` with the same fields.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

from carve.errors import CarveError, SourceLocation

Span = tuple[int, int]
"""Offsets ``[start, end)`` into the script text."""

SCRIPT_START = SourceLocation("<script>", 1, 1)


class ScriptError(CarveError):
    """A syntax, type or evaluation error in a BT.CPP script or a carve expression."""


class Fault(ValueError):
    """An operator failure without a location; the evaluator attaches the span."""


@dataclass(frozen=True, slots=True)
class Source:
    """The text an AST was parsed from and where that text starts."""

    text: str
    location: SourceLocation = SCRIPT_START

    def error(self, message: str, offset: int, *, found: str | None = None,
              choices: Iterable[str] | None = None) -> ScriptError:
        """A :class:`ScriptError` pointing at ``offset`` in the text."""
        text, base = self.text, self.location
        start = text.rfind("\n", 0, offset) + 1
        end = text.find("\n", offset)
        line_text = text[start:len(text) if end < 0 else end].rstrip("\r")
        row = text.count("\n", 0, offset)
        indent = (base.column or 1) - 1 if row == 0 else 0
        location = SourceLocation(base.file, base.line + row if base.line else 0, indent + offset - start + 1)
        return ScriptError(message, location, found=found, choices=choices, source_line=" " * indent + line_text)


def locate(source: Source | None, message: str, span: Span, *, found: str | None = None,
           choices: Iterable[str] | None = None) -> ScriptError:
    """An error at ``span`` of ``source``; without a source, an unlocated error."""
    if source is None:
        return ScriptError(message, found=found, choices=choices)
    return source.error(message, span[0], found=found, choices=choices)
