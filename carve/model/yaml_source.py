"""YAML read with the file, line and column of every key and value: carve's one YAML reader.

carve's YAML files (contracts, properties, the ``carve skills serve`` configuration, the
registry file) are read here, and every problem in them must be reported at its line.
PyYAML's constructed Python objects forget where they came from, so the file is composed
(``yaml.compose``) once and the node graph read in one of two ways:

- :func:`load_yaml` / :func:`parse_yaml` (contracts, properties): the nodes wrapped in
  three small immutable types, :class:`YMap`, :class:`YList` and :class:`YScalar`, each
  with its location and line, read with the ``as_*`` helpers;
- :func:`load_data` (small configuration files): plain Python values, whose mappings
  are :class:`Located` dicts remembering the line of each key (merge keys ``<<`` allowed).

With the wrapped nodes, keys are compared by their text as written: YAML 1.1 reads a
plain ``no`` or ``on`` as a boolean, but ``precedence: {no: P, before: Q}`` must keep
its key ``no``. A scalar with an unknown tag is an error, because it is nearly always an
expression starting with ``!`` that YAML took for a tag (``requires: !found``). With
plain data, keys must be text. Either way duplicate keys, which PyYAML accepts
silently, are errors.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Union

import yaml
from yaml.constructor import ConstructorError, SafeConstructor

from carve.errors import CarveError, SourceLocation
from carve.textfile import clip, read_bytes, decode_utf8

_STANDARD_TAG = "tag:yaml.org,2002:"


class LocatedText(str):
    """Text that remembers where it was written (a ``str`` everywhere else).

    Contract templates keep their expression texts until a leaf's ports are known;
    carrying the location inside the text lets an error found at bind time still
    point at the YAML line without widening the template dataclasses.
    """

    location: SourceLocation
    source_line: str  # the file's line where the text starts

    def __new__(cls, text: str, location: SourceLocation, source_line: str = "") -> LocatedText:
        self = super().__new__(cls, text)
        self.location = location
        self.source_line = source_line
        return self

    def __reduce__(self) -> tuple[type[LocatedText], tuple[str, SourceLocation, str]]:
        # pickled (for --jobs' worker processes) with its location, not as a plain str
        return LocatedText, (str(self), self.location, self.source_line)


def location_of(text: str, default: SourceLocation) -> SourceLocation:
    """Where ``text`` was written, when it is a :class:`LocatedText`."""
    return text.location if isinstance(text, LocatedText) else default


@dataclass(frozen=True, slots=True)
class YScalar:
    """A scalar: ``value`` as YAML resolves it, ``text`` as written (unquoted)."""

    value: object
    text: str
    style: str | None  # None for a plain scalar, else one of ' " | >
    location: SourceLocation
    source_line: str

    @property
    def is_null(self) -> bool:
        return self.value is None

    def expression_location(self) -> SourceLocation:
        """Where the scalar's content starts, so a caret lands inside an expression."""
        if self.style in ("'", '"'):
            return SourceLocation(self.location.file, self.location.line, self.location.column + 1)
        if self.style in ("|", ">"):
            return SourceLocation(self.location.file, self.location.line + 1, 0)
        return self.location

    def located(self) -> LocatedText:
        block = self.style in ("|", ">")
        return LocatedText(self.text, self.expression_location(), "" if block else self.source_line)


@dataclass(frozen=True, slots=True)
class YList:
    items: tuple[YNode, ...]
    location: SourceLocation
    source_line: str

    def __iter__(self) -> Iterator[YNode]:
        return iter(self.items)


@dataclass(frozen=True, slots=True)
class YMap:
    entries: tuple[tuple[YScalar, YNode], ...]
    location: SourceLocation
    source_line: str

    def get(self, key: str) -> YNode | None:
        for name, value in self.entries:
            if name.text == key:
                return value
        return None

    def key(self, key: str) -> YScalar | None:
        for name, _ in self.entries:
            if name.text == key:
                return name
        return None

    def keys(self) -> tuple[str, ...]:
        return tuple(name.text for name, _ in self.entries)

    def __iter__(self) -> Iterator[tuple[YScalar, YNode]]:
        return iter(self.entries)


YNode = Union[YScalar, YList, YMap]


def _read(path: str | os.PathLike[str], what: str) -> str:
    """The file's text; CarveError when it cannot be read, is too large or is not UTF-8."""
    return decode_utf8(read_bytes(path, what), str(path), "the YAML file")


def _reader_error(error: yaml.reader.ReaderError, text: str, filename: str) -> CarveError:
    """A character YAML refuses (a control character...), at its line and column."""
    position = min(max(error.position, 0), len(text))
    line = text.count("\n", 0, position) + 1
    start = text.rfind("\n", 0, position) + 1
    end = text.find("\n", position)
    shown = text[start:end if end >= 0 else len(text)]
    return CarveError(f"invalid YAML: {error.reason}", SourceLocation(filename, line, 0),
                      expected="printable text", found=f"the character #x{error.character:04x}"
                      if isinstance(error.character, int) else clip(repr(error.character), 20),
                      source_line=clip(shown))


def _marked(error: yaml.MarkedYAMLError, filename: str) -> SourceLocation:
    """Where a PyYAML error points (its problem, else its context)."""
    mark = error.problem_mark or error.context_mark
    return SourceLocation(filename, mark.line + 1, mark.column + 1) if mark is not None else SourceLocation(filename)


def load_yaml(path: str | os.PathLike[str]) -> YNode:
    """Read and compose a YAML file; an empty file is an empty mapping."""
    file = Path(path)
    return parse_yaml(_read(file, str(file)), str(file))


@functools.lru_cache(maxsize=64)
def parse_yaml(text: str, filename: str) -> YNode:
    """The YAML ``text`` of ``filename`` as immutable nodes; kept by content, because
    every tree of a run may include the same contracts files."""
    lines = text.splitlines()
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as error:
        where = _marked(error, filename)
        problem = error.problem or error.context or "invalid YAML"
        hint = " (quote an expression that contains ': ', '#', or starts with '!', '&', '*', '[' or '{')"
        raise CarveError(f"invalid YAML: {problem}{hint}", where,
                         source_line=clip(lines[where.line - 1]) if 0 < where.line <= len(lines) else None) from None
    except yaml.reader.ReaderError as error:
        raise _reader_error(error, text, filename) from None
    except yaml.YAMLError as error:
        raise CarveError(f"invalid YAML: {error}", SourceLocation(filename)) from None
    if node is None:
        return YMap((), SourceLocation(filename, 1, 1), lines[0] if lines else "")
    return _Wrapper(filename, lines).wrap(node)


class Located(dict[str, Any]):
    """A mapping read by :func:`load_data`, with the line of the mapping and of each key (from 1)."""

    def __init__(self, file: str, line: int) -> None:
        super().__init__()
        self.file = file
        self.line = line
        self.lines: dict[str, int] = {}

    def where(self, key: str | None = None) -> SourceLocation:
        """The location of ``key`` (of the mapping itself when None or absent)."""
        return SourceLocation(self.file, self.lines.get(key, self.line) if key is not None else self.line)


def load_data(path: str | os.PathLike[str]) -> Any:
    """The document in ``path`` as plain values (None when empty); mappings are :class:`Located`.

    CarveError at file:line: the file cannot be read, is not YAML, has a key that is not
    text or a key given twice.
    """
    filename = str(path)
    text = _read(path, "the file")
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        return None if node is None else _Plain(filename).value(node)
    except yaml.MarkedYAMLError as error:
        raise CarveError(f"not valid YAML: {error.problem or error.context}", _marked(error, filename)) from None
    except yaml.reader.ReaderError as error:
        raise _reader_error(error, text, filename) from None
    except yaml.YAMLError as error:
        raise CarveError(f"not valid YAML: {error}", SourceLocation(filename)) from None


class _Plain:
    """A composed node graph as plain values, the way PyYAML's safe loader builds them."""

    _MAP = "tag:yaml.org,2002:map"
    _SEQ = "tag:yaml.org,2002:seq"

    def __init__(self, filename: str) -> None:
        self.filename = filename
        self.constructor = SafeConstructor()
        self.made: dict[int, Any] = {}  # id(node) -> its value, shared by the aliases of the node
        self.making: set[int] = set()

    def value(self, node: yaml.Node) -> Any:
        key = id(node)
        if key in self.made:
            return self.made[key]
        if key in self.making:
            raise ConstructorError(None, None, "found unconstructable recursive node", node.start_mark)
        self.making.add(key)
        if isinstance(node, yaml.MappingNode) and node.tag == self._MAP:
            value: Any = self.mapping(node)
        elif isinstance(node, yaml.SequenceNode) and node.tag == self._SEQ:
            value = [self.value(item) for item in node.value]
        else:  # scalars, and collections with other tags
            value = self.constructor.construct_object(node, deep=True)
        self.making.discard(key)
        self.made[key] = value
        return value

    def mapping(self, node: yaml.MappingNode) -> Located:
        self.constructor.flatten_mapping(node)
        result = Located(self.filename, node.start_mark.line + 1)
        for key_node, value_node in node.value:
            key = self.value(key_node)
            line = key_node.start_mark.line + 1
            if not isinstance(key, str):
                raise CarveError("keys must be text", SourceLocation(self.filename, line), found=repr(key))
            if key in result:
                raise CarveError(f"duplicate key '{key}' (first at line {result.lines[key]})",
                                 SourceLocation(self.filename, line))
            result[key] = self.value(value_node)
            result.lines[key] = line
        return result


class _Wrapper:
    def __init__(self, filename: str, lines: list[str]) -> None:
        self.filename = filename
        self.lines = lines
        self.constructor = SafeConstructor()

    def where(self, node: yaml.Node) -> tuple[SourceLocation, str]:
        mark = node.start_mark
        line = self.lines[mark.line] if mark.line < len(self.lines) else ""
        if len(line) > 1000:  # a message shows the line: a long one is shown cut (the column stays right)
            line = line[:1000]
        return SourceLocation(self.filename, mark.line + 1, mark.column + 1), line

    def wrap(self, node: yaml.Node) -> YNode:
        location, line = self.where(node)
        if isinstance(node, yaml.MappingNode):
            return self.mapping(node, location, line)
        if isinstance(node, yaml.SequenceNode):
            return YList(tuple(self.wrap(item) for item in node.value), location, line)
        assert isinstance(node, yaml.ScalarNode)
        return self.scalar(node, location, line)

    def scalar(self, node: yaml.ScalarNode, location: SourceLocation, line: str) -> YScalar:
        if not str(node.tag).startswith(_STANDARD_TAG):
            raise CarveError(f"YAML reads '{node.tag}' as a tag", location, source_line=line,
                             expected="an expression starting with '!' in quotes, e.g. \"!found\"")
        try:
            value = self.constructor.construct_object(node)
        except ConstructorError as error:
            raise CarveError(f"invalid YAML value: {error.problem}", location, source_line=line) from None
        return YScalar(value, str(node.value), node.style, location, line)

    def mapping(self, node: yaml.MappingNode, location: SourceLocation, line: str) -> YMap:
        entries: list[tuple[YScalar, YNode]] = []
        seen: dict[str, YScalar] = {}
        for key_node, value_node in node.value:
            key = self.wrap(key_node)
            if not isinstance(key, YScalar):
                raise error_at(key, "a mapping key must be a name", expected="a name", found=describe(key))
            if key.text in seen:
                raise error_at(key, f"the key '{key.text}' appears twice (first at line {seen[key.text].location.line})")
            seen[key.text] = key
            entries.append((key, self.wrap(value_node)))
        return YMap(tuple(entries), location, line)


def error_at(node: YNode, message: str, *, expected: str | None = None, found: str | None = None,
             choices: Iterable[str] | None = None) -> CarveError:
    """A :class:`CarveError` at ``node``'s line, showing the line."""
    return CarveError(message, node.location, expected=expected, found=found, choices=choices,
                      source_line=node.source_line)


def describe(node: YNode) -> str:
    """What a node is, for the ``found:`` part of a message."""
    if isinstance(node, YMap):
        return "a mapping" if node.entries else "an empty mapping"
    if isinstance(node, YList):
        return "a list"
    value = node.value
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (int, float)):
        return f"the number {node.text}"
    return f"the text '{node.text}'"


def check_keys(node: YMap, what: str, allowed: Iterable[str], required: Iterable[str] = ()) -> None:
    """Reject unknown keys (suggesting the closest) and report missing required ones."""
    allowed = tuple(allowed)
    for key, _ in node:
        if key.text not in allowed:
            raise error_at(key, f"unknown key '{key.text}' in {what}", found=key.text, choices=allowed)
    for name in required:
        if node.get(name) is None:
            raise error_at(node, f"{what} needs the key '{name}'", expected=f"{name}: ...",
                           found="keys " + ", ".join(node.keys()) if node.entries else "no keys")


def description_of(spec: YMap) -> str:
    """The optional ``description:`` of a mapping ("" when absent or empty)."""
    node = spec.get("description")
    return "" if node is None or (isinstance(node, YScalar) and node.is_null) else as_text(node, "a description")


def as_map(node: YNode, what: str) -> YMap:
    if not isinstance(node, YMap):
        if isinstance(node, YScalar) and node.is_null:
            return YMap((), node.location, node.source_line)
        raise error_at(node, f"{what} must be a mapping", expected="key: value lines", found=describe(node))
    return node


def as_list(node: YNode, what: str, *, single: bool = False) -> YList:
    """A list; with ``single`` a lone scalar is read as a list of one."""
    if isinstance(node, YList):
        return node
    if isinstance(node, YScalar) and node.is_null:
        return YList((), node.location, node.source_line)
    if single and isinstance(node, YScalar):
        return YList((node,), node.location, node.source_line)
    raise error_at(node, f"{what} must be a list", expected="[a, b] or '- item' lines", found=describe(node))


def as_scalar(node: YNode, what: str) -> YScalar:
    if not isinstance(node, YScalar) or node.is_null:
        raise error_at(node, f"{what} must be a single value", found=describe(node))
    return node


def as_text(node: YNode, what: str) -> str:
    return as_scalar(node, what).text


def as_bool(node: YNode, what: str) -> bool:
    scalar = as_scalar(node, what)
    if not isinstance(scalar.value, bool):
        raise error_at(node, f"{what} must be true or false", expected="true or false", found=describe(node))
    return scalar.value


def as_int(node: YNode, what: str, *, minimum: int | None = None) -> int:
    scalar = as_scalar(node, what)
    value = scalar.value
    if not isinstance(value, int) or isinstance(value, bool):
        raise error_at(node, f"{what} must be an integer", expected="an integer", found=describe(node))
    if minimum is not None and value < minimum:
        raise error_at(node, f"{what} must be at least {minimum}", expected=f"an integer >= {minimum}",
                       found=str(value))
    return value
