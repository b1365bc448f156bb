"""Load BehaviorTree.CPP XML (v4, and v3-era files) into the expanded tree IR.

Every problem is a :class:`~carve.errors.CarveError` naming the file and line, what was
expected, what was found and the valid choices. The loader never runs anything.

A file is read by the rules of its format (``BTCPP_format``; a file without it was
written for BT.CPP 3, whose writers never set it): which built-in nodes exist, how a
v3 ``Parallel`` spells its thresholds, and how a v3 ``SubTree``/``SubTreePlus`` maps
its blackboard (BT.CPP 3.8's ``xml_parsing.cpp`` and ``blackboard.cpp``).

What carve loads is bounded, and a file past a bound is refused with the bound named:
a file of at most ``MAX_FILE_BYTES``, names (tags, IDs, instance names) of at most
``MAX_NAME_CHARS`` characters, an expanded tree of at most ``MAX_NODES`` nodes nested
at most ``MAX_DEPTH`` levels deep (a chain of SubTrees nests two levels per SubTree)
whose node paths add up to at most ``MAX_PATH_CHARS`` characters (every node's path
repeats the names above it: deep trees of long names would take gigabytes). carve's
tree walks are recursive, one or a few Python frames per level: loading a deep tree
raises the interpreter's recursion limit to what that depth needs (Python 3.11 keeps
Python-to-Python calls off the C stack, so the limit is the only bound they meet).
"""

from __future__ import annotations

import os
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from carve.errors import CarveError, SourceLocation, closest
from carve.model import registry, xml_repair
from carve.model.expr import Program, ScriptError, parse_script
from carve.model.ir import (
    POST_CONDITIONS,
    PRE_CONDITIONS,
    Category,
    LoadWarning,
    Node,
    NodeModel,
    NodeScript,
    PortKind,
    PortModel,
    PortValue,
    SubTreeScope,
    Tree,
)
from carve.textfile import clip, read_bytes, window

#: The largest tree file carve reads, in bytes (BT.CPP trees are kilobytes).
MAX_FILE_BYTES = 8 * 1024 * 1024
#: The longest tag, ID or instance name, in characters.
MAX_NAME_CHARS = 1_000
#: The most nodes of an expanded tree (SubTrees inlined).
MAX_NODES = 200_000
#: The deepest expanded tree, in levels (a SubTree and its tree's root are two).
MAX_DEPTH = 4_000
#: The most characters all node paths of an expanded tree may add up to.
MAX_PATH_CHARS = 64_000_000
#: Python frames a level of the tree may take in carve's recursive walks (the loader's
#: expansion, the runtime's ticks and halts, the translation), with room to spare.
FRAMES_PER_LEVEL = 12

_EXPLICIT_TAGS = {
    "Action": Category.ACTION,
    "Condition": Category.CONDITION,
    "Control": Category.CONTROL,
    "Decorator": Category.DECORATOR,
    "SubTree": Category.SUBTREE,
    "SubTreePlus": Category.SUBTREE,
}
_SCRIPT_ATTRIBUTES = frozenset(PRE_CONDITIONS + POST_CONDITIONS)
#: Ports whose value is a script, parsed at load time so lint reports their errors.
_SCRIPT_PORTS = {"Script": "code", "ScriptCondition": "code", "Precondition": "if"}


@dataclass
class _Source:
    """One parsed XML file."""

    path: str
    lines: list[str]
    version: int
    #: True when the file does not say its format (then it is read as BT.CPP 3).
    guessed: bool = False


@dataclass
class _TreeDef:
    tree_id: str
    element: etree._Element
    source: _Source


@dataclass
class _Document:
    trees: dict[str, _TreeDef] = field(default_factory=dict)
    models: dict[str, NodeModel] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)
    main_tree: str | None = None
    root_line: int = 1  # the line of the first file's <root>, where main_tree_to_execute is
    version: int = 4
    warnings: list[LoadWarning] = field(default_factory=list)
    #: The IDs whose model comes from a palette (``--nodes``): their ports are checked.
    strict: frozenset[str] = frozenset()


def _tree_document() -> _Document:
    """The document of a tree to load: it starts with the models of the palettes in use."""
    models = dict(registry.palette())
    return _Document(models=models, strict=frozenset(models))


def allow_depth(depth: int) -> None:
    """Raise the interpreter's recursion limit to what walking a tree ``depth`` levels
    deep needs (never lower it)."""
    needed = 1_000 + FRAMES_PER_LEVEL * depth
    if sys.getrecursionlimit() < needed:
        sys.setrecursionlimit(needed)


def load_tree(path: str | os.PathLike[str], main_tree: str | None = None) -> Tree:
    """Load and expand the tree to execute from ``path`` (and the files it includes)."""
    doc = _tree_document()
    root_source = _read_file(Path(path), doc, include_stack=())
    main_id = main_tree or doc.main_tree
    if main_id is None:
        if len(doc.trees) == 1:
            main_id = next(iter(doc.trees))
        elif not doc.trees:
            raise CarveError("the file defines no <BehaviorTree>", SourceLocation(root_source.path, doc.root_line),
                             expected='at least one <BehaviorTree ID="...">')
        else:
            raise CarveError(
                "several trees are defined but none is named to execute",
                SourceLocation(root_source.path, doc.root_line),
                expected='main_tree_to_execute="..." on <root>',
                found=f"{len(doc.trees)} trees",
                choices=doc.trees,
            )
    if main_id not in doc.trees:
        raise CarveError("main_tree_to_execute names an unknown tree", SourceLocation(root_source.path, doc.root_line),
                         expected="the ID of a <BehaviorTree>", found=main_id, choices=doc.trees)
    return _Expander(doc).expand(main_id)


@dataclass(frozen=True, slots=True)
class ModelsFile:
    """A file of node models only (Groot's <TreeNodesModel> file): nothing to tick."""

    models: tuple[str, ...]  # the node IDs it models
    warnings: tuple[LoadWarning, ...]


def load_models_file(path: str | os.PathLike[str]) -> ModelsFile | None:
    """The models of a file that defines no <BehaviorTree> but models nodes, read and
    checked as :func:`load_tree` reads them (for ``carve lint``); None for any other file."""
    doc = _Document()
    _read_file(Path(path), doc, include_stack=())
    if doc.trees or not doc.models:
        return None
    return ModelsFile(tuple(doc.models), tuple(doc.warnings))


@dataclass(frozen=True, slots=True)
class Palette:
    """The node models of a palette file (Groot2's, ``carve nodes export``'s): ``--nodes``."""

    models: tuple[NodeModel, ...]
    warnings: tuple[LoadWarning, ...]


def read_palette(path: str | os.PathLike[str]) -> Palette:
    """The models of a file of node models only (a <root> whose children are <TreeNodesModel>
    sections), read as a tree's own <TreeNodesModel> is; any other file is an error."""
    doc = _Document()
    what = "a palette of node models (a <root> with a <TreeNodesModel> of Action, Condition, Control and " \
           "Decorator entries, as Groot2 and carve nodes export write it)"
    try:
        source = _read_file(Path(path), doc, include_stack=())
    except CarveError as error:
        raise CarveError(f"{path} is not {what}: {error.message}", error.location, expected=error.expected,
                         found=error.found, choices=error.choices, source_line=error.source_line) from None
    if doc.trees:
        tree = next(iter(doc.trees.values()))
        raise CarveError(f"{path} is not {what}: it defines the tree '{tree.tree_id}'",
                         _loc(tree.source, tree.element), expected="only <TreeNodesModel> under <root>",
                         found="<BehaviorTree>", source_line=_line(tree.source, _lineno(tree.element)))
    if not doc.models:
        raise CarveError(f"{path} is not {what}: it models no node", SourceLocation(source.path, doc.root_line),
                         expected='<TreeNodesModel><Action ID="..."/>...</TreeNodesModel>', found="no model")
    return Palette(tuple(doc.models.values()), tuple(doc.warnings))


def load_tree_string(text: str, filename: str = "<string>", main_tree: str | None = None) -> Tree:
    """Load a tree from XML text (includes resolve relative to the working directory)."""
    doc = _tree_document()
    if len(text) > MAX_FILE_BYTES:
        raise CarveError(f"the tree is too large: carve reads trees of at most {MAX_FILE_BYTES:,} bytes",
                         SourceLocation(filename), expected=f"at most {MAX_FILE_BYTES:,} bytes",
                         found=f"{len(text):,} characters")
    source = _parse_source(text.encode(), filename)
    _read_document(source, _parse_root(text.encode(), source, doc.warnings), doc, include_stack=(filename,))
    main_id = main_tree or doc.main_tree or (next(iter(doc.trees)) if len(doc.trees) == 1 else None)
    if main_id is None or main_id not in doc.trees:
        raise CarveError("cannot tell which tree to execute", SourceLocation(filename, doc.root_line),
                         expected='main_tree_to_execute="..." naming a tree', found=str(main_id), choices=doc.trees)
    return _Expander(doc).expand(main_id)


def _read_file(path: Path, doc: _Document, include_stack: tuple[str, ...]) -> _Source:
    data = read_bytes(path, "the tree file", MAX_FILE_BYTES)
    source = _parse_source(data, str(path))
    _read_document(source, _parse_root(data, source, doc.warnings), doc, include_stack + (str(path.resolve()),))
    return source


def _parse_source(data: bytes, filename: str) -> _Source:
    # the lines are only shown in messages: bytes that are not UTF-8 show as \xNN
    text = data.decode("utf-8", errors="backslashreplace")
    return _Source(filename, text.splitlines(), 4)


def _parse_root(data: bytes, source: _Source, warnings: list[LoadWarning]) -> etree._Element:
    root = _parse_xml(data, source, warnings)
    if root.tag != "root":
        raise CarveError("the document element is not <root>", _loc(source, root),
                         expected='<root BTCPP_format="4">', found=f"<{clip(str(root.tag), 80)}>",
                         source_line=_line(source, _lineno(root)))
    _check_names(root, source)
    return root


def _check_names(root: etree._Element, source: _Source) -> None:
    """Every tag, ID and instance name within ``MAX_NAME_CHARS`` (one pass, no recursion)."""
    for element in root.iter():
        if not isinstance(element.tag, str):
            continue
        for what, text in (("tag", element.tag), ("ID", element.get("ID")), ("name", element.get("name"))):
            if text is not None and len(text) > MAX_NAME_CHARS:
                raise CarveError(f"a {what} of {len(text):,} characters: carve reads names of at most "
                                 f"{MAX_NAME_CHARS:,} characters", _loc(source, element),
                                 expected=f"a {what} of at most {MAX_NAME_CHARS:,} characters",
                                 found=clip(text, 60), source_line=_line(source, _lineno(element)))


def _parse_xml(data: bytes, source: _Source, warnings: list[LoadWarning]) -> etree._Element:
    """The document as tinyxml2 reads it: what only tinyxml2 accepts is repaired, with a warning."""
    parser = etree.XMLParser(remove_comments=True, resolve_entities=False, no_network=True)
    try:
        return etree.fromstring(data, parser)
    except etree.XMLSyntaxError:
        pass  # perhaps only what tinyxml2 accepts: the error is the repaired file's, if any
    repaired = xml_repair.repair(data)
    try:
        root = etree.fromstring(repaired.data, parser)
    except etree.XMLSyntaxError as exc:
        line, column = exc.position if exc.position else (0, 0)  # libxml2 counts both from 1
        column = repaired.original_column(line, column) if column else 0
        shown, caret = window(source.lines[line - 1], column) if 0 < line <= len(source.lines) else (None, 0)
        raise CarveError(
            f"malformed XML: {clip(exc.msg, 300)}",
            SourceLocation(source.path, line, column if caret == column else 0),
            source_line=shown,
        ) from None
    warnings.extend(LoadWarning(r.rule, _REPAIRED[r.rule], SourceLocation(source.path, r.line, r.column))
                    for r in repaired.repairs)
    return root


#: What each repair of :mod:`carve.model.xml_repair` tells the user.
_REPAIRED = {
    xml_repair.UNESCAPED_LT: "'<' inside an attribute value is not XML (write '&lt;'); BT.CPP's tinyxml2 accepts "
                             "it, and so does carve",
    xml_repair.COMMENT_DASHES: "'--' inside a comment (or a comment ending in '--->') is not XML; BT.CPP's tinyxml2 "
                               "accepts it, and so does carve",
}


def _read_document(source: _Source, root: etree._Element, doc: _Document, include_stack: tuple[str, ...]) -> None:
    fmt = root.get("BTCPP_format")
    if fmt is not None and fmt.strip() not in ("3", "4"):
        raise CarveError("unsupported BTCPP_format", _loc(source, root), expected="3 or 4", found=fmt,
                         source_line=_line(source, _lineno(root)))
    source.version = int(fmt.strip()) if fmt is not None else _guess_version(root)
    source.guessed = fmt is None
    doc.files.append(source.path)
    if len(doc.files) == 1:  # the file that was asked for, not an included one
        doc.root_line = _lineno(root) or 1
    if not doc.trees and doc.main_tree is None:
        doc.version = source.version
    main = root.get("main_tree_to_execute") or root.get("main_tree")
    if main and doc.main_tree is None:
        doc.main_tree = main.strip()
    for child in _elements(root):
        if child.tag == "BehaviorTree":
            _add_tree(source, child, doc)
        elif child.tag == "include":
            _include(source, child, doc, include_stack)
        elif child.tag == "TreeNodesModel":
            _read_models(source, child, doc)
        else:
            raise CarveError(
                f"unexpected element <{child.tag}> under <root>", _loc(source, child),
                expected="<BehaviorTree>, <include> or <TreeNodesModel>", found=f"<{child.tag}>",
                choices=("BehaviorTree", "include", "TreeNodesModel"),
                source_line=_line(source, _lineno(child)),
            )


def _guess_version(root: etree._Element) -> int:
    """Files without BTCPP_format were written for BT.CPP 3 (v4 always writes the attribute)."""
    return 3


def _add_tree(source: _Source, element: etree._Element, doc: _Document) -> None:
    tree_id = element.get("ID")
    if not tree_id:
        parent = element.getparent()
        if doc.trees or (parent is not None and len(parent.findall("BehaviorTree")) > 1):
            raise CarveError("a <BehaviorTree> has no ID", _loc(source, element), expected='ID="..."',
                             source_line=_line(source, _lineno(element)))
        tree_id = "MainTree"
    if tree_id in doc.trees:
        other = doc.trees[tree_id]
        raise CarveError(f"tree '{tree_id}' is defined twice (first at {other.source.path}:{_lineno(other.element)})",
                         _loc(source, element), source_line=_line(source, _lineno(element)))
    doc.trees[tree_id] = _TreeDef(tree_id, element, source)


def _include(source: _Source, element: etree._Element, doc: _Document, include_stack: tuple[str, ...]) -> None:
    rel = element.get("path")
    if not rel:
        raise CarveError("<include> without a path", _loc(source, element), expected='path="file.xml"',
                         source_line=_line(source, _lineno(element)))
    if element.get("ros_pkg"):
        raise CarveError("<include ros_pkg=...> needs a ROS package path, which carve cannot resolve",
                         _loc(source, element), expected="a path relative to the including file",
                         found=f'ros_pkg="{element.get("ros_pkg")}"', source_line=_line(source, _lineno(element)))
    target = (Path(source.path).parent / rel).resolve()
    if str(target) in include_stack:
        chain = " -> ".join(include_stack + (str(target),))
        raise CarveError("recursive include", _loc(source, element), found=chain,
                         source_line=_line(source, _lineno(element)))
    if not target.is_file():
        raise CarveError("included file not found", _loc(source, element), expected="an existing file",
                         found=str(target), source_line=_line(source, _lineno(element)))
    if str(target) in (str(Path(f).resolve()) for f in doc.files):
        return
    _read_file(target, doc, include_stack)


def _read_models(source: _Source, element: etree._Element, doc: _Document) -> None:
    """The node models of a <TreeNodesModel>.

    BT.CPP builds nodes from their C++ registrations and reads nothing of this section
    but, in BT.CPP 4, the ports of ``<SubTree>`` entries; Groot writes the rest. So an
    entry carve cannot use (no ID, an unknown element such as Groot's ``<Undefined>``)
    is skipped with a warning, not refused.
    """
    for child in _elements(element):
        category = _EXPLICIT_TAGS.get(str(child.tag))
        node_id = child.get("ID", "").strip()
        if category is None or not node_id:
            what = f"<{child.tag}> without an ID" if category is not None else f"<{child.tag}>"
            doc.warnings.append(LoadWarning(_MODEL_ENTRY, f"{what} in <TreeNodesModel> is skipped: BT.CPP does not "
                                            'read it (expected <Action|Condition|Control|Decorator|SubTree ID="...">)',
                                            _loc(source, child)))
            continue
        ports = tuple(_port_models(source, child, node_id, category, doc))
        model = NodeModel(node_id, category, ports, child.get("description", ""), _loc(source, child))
        palette = doc.models.get(node_id) if node_id in doc.strict else None
        if palette is None:
            doc.models[node_id] = model
        elif (palette.category, palette.ports) != (model.category, model.ports):
            doc.warnings.append(LoadWarning(_MODEL_REPLACED, f"the model of {node_id} is the one of the palette "
                                            f"given with --nodes ({palette.location}), not this one, which differs",
                                            model.location or _loc(source, child)))


_PORT_TAGS = {"input_port": "input", "output_port": "output", "inout_port": "inout"}
#: Elements of a model entry that are documentation only (Groot writes them).
_MODEL_DOCUMENTATION = frozenset({"MetadataFields", "description"})
#: The rule of warnings about <TreeNodesModel> content carve skips.
_MODEL_ENTRY = "model-entry-skipped"
#: The rule of warnings about a tree's model of a node that a palette (--nodes) models too.
_MODEL_REPLACED = "model-from-palette"


def _port_models(source: _Source, entry: etree._Element, node_id: str, category: Category,
                 doc: _Document) -> list[PortModel]:
    ports = []
    for port in _elements(entry):
        direction = _PORT_TAGS.get(str(port.tag))
        name = port.get("name", "").strip()
        if direction is not None and name:
            ports.append(PortModel(name, direction, port.get("type"), port.get("default"), (port.text or "").strip()))
        elif direction is not None and category is Category.SUBTREE and source.version == 4:
            # BT.CPP 4 reads the ports of a SubTree model (their defaults) and throws here.
            raise CarveError(f"a port of the SubTree model {node_id} has no name", _loc(source, port),
                             expected=f'<{port.tag} name="...">', source_line=_line(source, _lineno(port)))
        elif str(port.tag) not in _MODEL_DOCUMENTATION:
            what = f"<{port.tag}> without a name" if direction is not None else f"<{port.tag}>"
            doc.warnings.append(LoadWarning(_MODEL_ENTRY, f"{what} in the model of {node_id} is skipped (expected "
                                            '<input_port|output_port|inout_port name="...">)', _loc(source, port)))
    return ports


def _elements(element: etree._Element) -> list[etree._Element]:
    """The child elements (not comments nor processing instructions)."""
    return [child for child in element if isinstance(child.tag, str)]


def _loc(source: _Source, element: etree._Element) -> SourceLocation:
    return SourceLocation(source.path, _lineno(element))


def _lineno(element: etree._Element) -> int:
    """The element's line (lxml's stubs leave ``sourceline`` untyped), 0 when unknown."""
    line: object = element.sourceline
    return line if isinstance(line, int) else 0


def _line(source: _Source, line: int | None) -> str | None:
    """The line as a message shows it: control characters escaped, a long line cut."""
    if line and 0 < line <= len(source.lines):
        return clip(source.lines[line - 1], 400)
    return None


#: Where a project's own node types come from, as the refusals of unknown nodes say.
_PLUGIN_HINT = "--plugin MODULE (or FILE.py), or an installed plugin of the entry point group carve.nodes " \
               "(carve's docs/plugins.md)"
_LEAF_HINT = 'declare it in the file\'s <TreeNodesModel> (<Action ID="...">) or in a palette given with ' \
             "--nodes FILE.xml"


def _why_unknown(written_id: str, source: _Source) -> str:
    """The reason an unregistered composite name is unknown, when carve can tell one."""
    if written_id in registry.RETIRED:
        return f": {registry.RETIRED[written_id]}"
    formats = registry.formats_of(written_id)
    if not formats:
        return ""
    said = "its <root> has no BTCPP_format" if source.guessed else f'it says BTCPP_format="{source.version}"'
    return (f": {written_id} is a BT.CPP {formats[0]} node, and this file is read as BT.CPP {source.version} "
            f"because {said}")


def _v3_parallel(ports: tuple[PortValue, ...], element: etree._Element, source: _Source) -> tuple[PortValue, ...]:
    """A v3 Parallel's thresholds as the ports of carve's Parallel (success/failure_count).

    BT.CPP 3.8 (``parallel_node.cpp``) succeeds when ``success_threshold`` children
    succeeded and fails when ``failure_threshold`` (default 1) failed or success became
    impossible, negatives counting from the number of children: the rules of BT.CPP 4's
    Parallel under other port names. BT.CPP 3.0-3.5 had only ``threshold``: succeed at
    that many successes, fail only when success became impossible, which is
    ``failure_count="-1"``. Both releases throw when the success threshold is missing.
    """
    names = {p.name for p in ports}
    if "threshold" in names and names & {"success_threshold", "failure_threshold"}:
        raise CarveError("a v3 Parallel has both 'threshold' and the newer success/failure thresholds",
                         _loc(source, element), expected="threshold (BT.CPP 3.0-3.5) or "
                         "success_threshold/failure_threshold (BT.CPP 3.8), not both",
                         source_line=_line(source, _lineno(element)))
    if not names & {"threshold", "success_threshold"}:
        raise CarveError("Parallel needs a success threshold", _loc(source, element),
                         expected='success_threshold="N" (BT.CPP 3.8) or threshold="N" (earlier 3.x)',
                         source_line=_line(source, _lineno(element)))
    renamed = {"threshold": "success_count", "success_threshold": "success_count",
               "failure_threshold": "failure_count"}
    mapped = [PortValue.parse(renamed[p.name], p.text) if p.name in renamed else p for p in ports]
    if "threshold" in names:
        mapped.append(PortValue.parse("failure_count", "-1"))
    return tuple(mapped)


#: Attributes that BT.CPP and Groot 2 write for their own use (BT.CPP 4 ignores them).
_METADATA_ATTRIBUTES = frozenset({"_description", "_uid", "_fullpath"})


def _is_port_name(attr: str, version: int, category: Category) -> bool:
    """Whether the attribute sets a port (or a SubTree's switch) rather than nothing.

    BT.CPP 3.8 takes every attribute but ID and name as a port; BT.CPP 4 only names
    that start with a letter (``IsAllowedPortName``), besides the SubTree's
    ``_autoremap`` (and the v3 spellings carve accepts as old names).
    """
    if version == 3 or (attr[:1].isascii() and attr[:1].isalpha()):
        return True
    return category is Category.SUBTREE and attr in _subtree_flags(4, plus=False)


def _port_value(attr: str, text: str, version: int, is_script: bool) -> PortValue:
    """How the attribute's text refers to its value, as the file's BT.CPP reads it.

    A script port (Script's ``code``...) is read by BT.CPP as an entry only when it is
    ``{key}``: ``@var:=3`` is a script that writes the root entry ``var``, not the entry
    ``var:=3``. BT.CPP 3 also reads the older ``${key}`` as the entry ``key``.
    """
    stripped = text.strip()
    if is_script and not (stripped.startswith("{") and stripped.endswith("}")):
        return PortValue(attr, text, PortKind.LITERAL)
    key = _v3_pointer(stripped[1:]) if version == 3 and stripped.startswith("${") else None
    if key is not None:
        return PortValue(attr, text, PortKind.ENTRY, key)
    return PortValue.parse(attr, text)


class _Expander:
    """Expands the main tree, SubTrees inlined, numbering nodes depth-first."""

    def __init__(self, doc: _Document) -> None:
        self.doc = doc
        self.nodes: list[Node] = []
        self.next_uid = 1
        self.depth = 0  # of the node being expanded
        self.deepest = 0
        self.path_chars = 0

    def expand(self, main_id: str) -> Tree:
        tree = self.doc.trees[main_id]
        body = self._body(tree)
        root = self._node(body, tree.source, scope=0, path=main_id, stack=(main_id,))
        nodes = sorted(self.nodes, key=lambda n: n.uid)
        allow_depth(self.deepest)  # for every walk of the tree after this one
        # the files of the palettes and plugins in use too: the tree's meaning depends on them
        files = tuple(self.doc.files) + tuple(f for f in registry.sources() if f not in self.doc.files)
        return Tree(root, main_id, tuple(nodes), tuple(self.doc.models.values()), files,
                    self.doc.version, warnings=self._warnings())

    def _node(self, element: etree._Element, source: _Source, scope: int, path: str,
              stack: tuple[str, ...]) -> Node:
        """The node of ``element`` and its expanded children, within carve's bounds."""
        self.depth += 1
        if self.depth > self.deepest:
            self.deepest = self.depth
            if self.depth > MAX_DEPTH:
                chain = f"{len(stack) - 1} nested SubTrees: {' -> '.join(stack)}" if len(stack) > 1 else None
                raise CarveError(f"the tree is nested more than {MAX_DEPTH:,} levels deep: carve loads trees of at "
                                 f"most {MAX_DEPTH:,} levels (a SubTree and the root of its tree are two)",
                                 _loc(source, element), expected=f"at most {MAX_DEPTH:,} levels",
                                 found=clip(chain, 300) if chain else None,
                                 source_line=_line(source, _lineno(element)))
            if self.depth % 250 == 0:
                allow_depth(self.depth + 250)
        if self.next_uid > MAX_NODES:
            raise CarveError(f"the expanded tree has more than {MAX_NODES:,} nodes (each use of a SubTree inlines "
                             f"its tree): carve loads trees of at most {MAX_NODES:,} nodes", _loc(source, element),
                             expected=f"at most {MAX_NODES:,} nodes", source_line=_line(source, _lineno(element)))
        self.path_chars += len(path)
        if self.path_chars > MAX_PATH_CHARS:
            raise CarveError(f"the node paths of the expanded tree add up to more than {MAX_PATH_CHARS:,} characters "
                             "(every path repeats the names above it): carve loads trees whose paths add up to at "
                             f"most {MAX_PATH_CHARS:,}", _loc(source, element),
                             expected="shorter names, or a shallower tree", found=f"{self.next_uid - 1:,} nodes so far, "
                             f"{self.deepest:,} levels deep", source_line=_line(source, _lineno(element)))
        node = self._make(element, source, scope, path, stack)
        self.nodes.append(node)
        self.depth -= 1
        return node

    def _warnings(self) -> tuple[LoadWarning, ...]:
        """Each warning once (a SubTree used twice warns once), in file and line order."""
        files = self.doc.files

        def place(warning: LoadWarning) -> tuple[int, int, int]:
            where = warning.location
            return files.index(where.file) if where.file in files else 0, where.line, where.column

        return tuple(sorted(dict.fromkeys(self.doc.warnings), key=place))

    def _body(self, tree: _TreeDef) -> etree._Element:
        children = _elements(tree.element)
        if len(children) != 1:
            raise CarveError(f"tree '{tree.tree_id}' must have exactly one root node", _loc(tree.source, tree.element),
                             expected="exactly 1 child element", found=f"{len(children)}",
                             source_line=_line(tree.source, _lineno(tree.element)))
        return children[0]

    def _make(self, element: etree._Element, source: _Source, scope: int, path: str,
              stack: tuple[str, ...]) -> Node:
        loc = _loc(source, element)
        written_id, explicit = self._written_id(element, source)
        node_id = registry.canonical_id(written_id)
        spec = registry.lookup(written_id, source.version)
        model = self.doc.models.get(node_id)
        if len(element) > MAX_NODES:  # before making a list of them
            raise CarveError(f"<{clip(str(element.tag), 80)}> has {len(element):,} children: carve loads trees of at "
                             f"most {MAX_NODES:,} nodes", loc, expected=f"at most {MAX_NODES:,} nodes",
                             source_line=_line(source, _lineno(element)))
        children_xml = _elements(element)
        tree_id = element.get("ID", "") if explicit is Category.SUBTREE else self._v3_subtree(element, source, spec)
        if tree_id is not None:
            category = Category.SUBTREE
        elif spec is None:
            category = self._external_category(element, source, written_id, explicit, model, children_xml)
        else:
            category = spec.category
        uid = self.next_uid
        self.next_uid += 1
        name = element.get("name") or written_id
        ports, scripts = self._attributes(element, source, written_id, node_id, spec, model, category)
        if spec is not None and spec.id == "Parallel" and source.version == 3:
            ports = _v3_parallel(ports, element, source)
        if tree_id is not None:
            return self._subtree(element, source, uid, name, ports, scripts, scope, path, stack, written_id, tree_id)
        if spec is not None and not spec.accepts_children(len(children_xml)):
            raise CarveError(f"{node_id} takes {spec.arity_text()}", loc, expected=spec.arity_text(),
                             found=f"{len(children_xml)} children", source_line=_line(source, _lineno(element)))
        children = []
        names = [c.get("name") or self._written_id(c, source)[0] for c in children_xml]
        counts = Counter(names)
        for index, child_xml in enumerate(children_xml):
            label = names[index] if counts[names[index]] == 1 else f"{names[index]}[{index}]"
            children.append(self._node(child_xml, source, scope, f"{path}/{label}", stack))
        return Node(uid, node_id, name, category, ports, tuple(children), loc, path, scripts, None, scope, written_id,
                    external=spec is None)

    def _v3_subtree(self, element: etree._Element, source: _Source, spec: registry.NodeSpec | None) -> str | None:
        """The tree a v3 node names in place of a registered ID, if it does.

        BT.CPP 3.8 builds a node whose ID is no registered node but a tree's ID
        (``<Recharge/>``, ``<Action ID="Recharge"/>``) as a SubTree, and looks the tree
        up by the node's instance name. BT.CPP 4 refuses such a node.
        """
        if source.version != 3 or spec is not None:
            return None
        tag = str(element.tag)
        node_id = element.get("ID", "") if tag in _EXPLICIT_TAGS else tag
        if node_id not in self.doc.trees:
            return None
        return element.get("name") or node_id

    def _external_category(self, element: etree._Element, source: _Source, written_id: str,
                           explicit: Category | None, model: NodeModel | None,
                           children_xml: list[etree._Element]) -> Category:
        """The category of a node that is not built in: a leaf that something outside supplies."""
        loc = _loc(source, element)
        modelled = f" ({written_id} is modelled as a {model.category.value} at {model.location}: a model gives " \
                   "its ports, not how it ticks)" if model and not model.category.is_leaf else ""
        if children_xml:
            raise CarveError(
                f"unknown node type '{written_id}' with children{_why_unknown(written_id, source)}{modelled}", loc,
                expected=f"a control node or decorator that carve knows, or a project's own from a plugin: "
                         f"{_PLUGIN_HINT}",
                found=written_id, choices=registry.composite_ids(source.version),
                source_line=_line(source, _lineno(element)),
            )
        category = model.category if model else explicit or Category.ACTION
        if category in (Category.CONTROL, Category.DECORATOR):
            raise CarveError(f"{category.value} node '{written_id}' has no children", loc,
                             expected=f"at least 1 child (and a plugin for how it ticks: {_PLUGIN_HINT}); a leaf "
                                      f"is an Action or a Condition: {_LEAF_HINT}",
                             found="0", source_line=_line(source, _lineno(element)))
        if category is Category.SUBTREE and source.version == 3:
            raise CarveError(f"<{element.tag}> names the SubTree model {written_id}, but no tree of that ID is "
                             "defined", loc, expected=f'<BehaviorTree ID="{written_id}">', found=written_id,
                             choices=self.doc.trees, source_line=_line(source, _lineno(element)))
        if category is Category.SUBTREE:
            raise CarveError(f"<{element.tag}> names the SubTree model {written_id}, which BT.CPP 4 does not build",
                             loc, expected=f'<SubTree ID="{written_id}"/>', found=f"<{element.tag}>",
                             source_line=_line(source, _lineno(element)))
        return category

    def _written_id(self, element: etree._Element, source: _Source) -> tuple[str, Category | None]:
        tag = str(element.tag)
        explicit = _EXPLICIT_TAGS.get(tag)
        if explicit is None:
            return tag, None
        node_id = element.get("ID")
        if not node_id:
            raise CarveError(f"<{tag}> without an ID", _loc(source, element), expected=f'<{tag} ID="...">',
                             source_line=_line(source, _lineno(element)))
        if explicit is Category.SUBTREE:
            return tag, explicit  # the SubTree's ID names the tree, not a node type
        return node_id, explicit

    def _attributes(self, element: etree._Element, source: _Source, written_id: str, node_id: str,
                    spec: registry.NodeSpec | None, model: NodeModel | None,
                    category: Category) -> tuple[tuple[PortValue, ...], tuple[NodeScript, ...]]:
        ports: list[PortValue] = []
        scripts: list[NodeScript] = []
        script_port = _SCRIPT_PORTS.get(node_id) if spec is not None else None
        for attr, raw in element.attrib.items():
            attr = str(attr)
            text = str(raw)
            if attr in ("ID", "name"):
                continue
            if attr in _SCRIPT_ATTRIBUTES:
                scripts.append(NodeScript(attr, self._script(text, source, element, attr)))
            elif not _is_port_name(attr, source.version, category):
                self._ignore(attr, written_id, source, element)
            else:
                if category is not Category.SUBTREE:
                    self._check_declared(attr, node_id, spec, model, source, element)
                ports.append(_port_value(attr, text, source.version, attr == script_port))
        if spec is not None:
            given = {p.name for p in ports}
            for required in spec.required:
                if required not in given:
                    raise CarveError(f"{node_id} needs the port '{required}'", _loc(source, element),
                                     expected=f'{required}="..."', source_line=_line(source, _lineno(element)))
        if script_port is not None:
            value = next(p for p in ports if p.name == script_port)
            self._script(value.text, source, element, script_port)
        return tuple(ports), tuple(scripts)

    def _ignore(self, attr: str, written_id: str, source: _Source, element: etree._Element) -> None:
        """A v4 attribute that is neither a port nor a script: BT.CPP 4 keeps it aside, unused."""
        if attr in _METADATA_ATTRIBUTES:
            return
        close = closest(attr, _SCRIPT_ATTRIBUTES)
        hint = f" (did you mean '{close}'?)" if close else ""
        self.doc.warnings.append(LoadWarning(
            "ignored-attribute", f"'{attr}' on {written_id} is ignored{hint}: in BT.CPP 4 a port name starts with a "
            "letter, and a name starting with '_' is one of the scripted pre/post-conditions "
            f"({', '.join(PRE_CONDITIONS + POST_CONDITIONS)}) or nothing", _loc(source, element)))

    def _check_declared(self, attr: str, node_id: str, spec: registry.NodeSpec | None, model: NodeModel | None,
                        source: _Source, element: etree._Element) -> None:
        """A built-in or plugin node's ports are its spec's (an unknown one is an error), and
        so are a leaf's that a palette (``--nodes``) models, which is what its C++ registers;
        a leaf that only the tree's own <TreeNodesModel> models has what that entry says,
        while BT.CPP checks the node's C++ registration, which carve cannot see (an unknown
        one is a warning: Groot's entries are often stale)."""
        if spec is not None and not spec.open_ports:
            if spec.port(attr) is None:
                raise CarveError(f"'{attr}' is not a port of {node_id}", _loc(source, element),
                                 expected=f"one of the ports of {node_id}", found=attr,
                                 choices=[p.name for p in spec.ports] or ["(no ports)"],
                                 source_line=_line(source, _lineno(element)))
        elif model is not None and node_id in self.doc.strict and not any(p.name == attr for p in model.ports):
            raise CarveError(f"'{attr}' is not a port of {node_id}: its model in the palette given with --nodes "
                             f"({model.location}) does not declare it", _loc(source, element),
                             expected=f"one of the ports the model of {node_id} declares", found=attr,
                             choices=[p.name for p in model.ports] or ["(no ports)"],
                             source_line=_line(source, _lineno(element)))
        elif model is not None and not any(p.name == attr for p in model.ports):
            close = closest(attr, (p.name for p in model.ports))
            hint = f" (did you mean '{close}'?)" if close else ""
            self.doc.warnings.append(LoadWarning(
                "port-not-in-model", f"'{attr}' is not a port that the model of {node_id} declares ({model.location})"
                f"{hint}; BT.CPP checks it against the C++ registration of {node_id}, which carve cannot see",
                _loc(source, element)))

    def _script(self, text: str, source: _Source, element: etree._Element, attr: str) -> Program:
        location = SourceLocation(source.path, _lineno(element), 1)
        try:
            return parse_script(text, location)
        except ScriptError as exc:
            raise CarveError(f"in {attr}=\"{text}\" of <{element.tag}>: {exc.message}", exc.location,
                             expected=exc.expected, found=exc.found, source_line=exc.source_line) from None

    def _subtree(self, element: etree._Element, source: _Source, uid: int, name: str, ports: tuple[PortValue, ...],
                 scripts: tuple[NodeScript, ...], scope: int, path: str, stack: tuple[str, ...],
                 written_id: str, tree_id: str) -> Node:
        loc = _loc(source, element)
        if tree_id not in self.doc.trees:
            raise CarveError(f"SubTree refers to an unknown tree '{tree_id}'", loc, expected="the ID of a <BehaviorTree>",
                             found=tree_id, choices=self.doc.trees, source_line=_line(source, _lineno(element)))
        if tree_id in stack:
            raise CarveError("recursive SubTree", loc, found=" -> ".join(stack + (tree_id,)),
                             expected="a tree that does not contain itself", source_line=_line(source, _lineno(element)))
        if _elements(element):
            raise CarveError("a SubTree node has no children of its own", loc, expected="<SubTree ID=\"...\"/>",
                             source_line=_line(source, _lineno(element)))
        flags = _subtree_flags(source.version, written_id == "SubTreePlus")
        scope_info = _scope(tree_id, ports, flags, source, element, written_id == "SubTreePlus")
        model = self.doc.models.get(tree_id)
        if source.version == 4 and model is not None and model.category is Category.SUBTREE and not scope_info.autoremap:
            ports += _model_defaults(ports, model, source, element)
            scope_info = _scope(tree_id, ports, flags, source, element, False)
        definition = self.doc.trees[tree_id]
        inner_scope = scope if scope_info.shared else uid
        child = self._node(self._body(definition), definition.source, inner_scope, f"{path}/{tree_id}",
                           stack + (tree_id,))
        kept = tuple(p for p in ports if p.name not in flags)
        # BT.CPP 3 names a SubTree node after its tree, whatever its name attribute says.
        node_name = name if element.get("name") and source.version != 3 else tree_id
        return Node(uid, "SubTree", node_name, Category.SUBTREE, kept, (child,), loc,
                    path, scripts, scope_info, scope, written_id)


def _model_defaults(ports: tuple[PortValue, ...], model: NodeModel, source: _Source,
                    element: etree._Element) -> tuple[PortValue, ...]:
    """The ports of a v4 SubTree that its <TreeNodesModel> entry sets and the node does not.

    BT.CPP 4 (``XMLParser::createNodeFromXML``) reads a ``<SubTree ID=...>`` model: a
    port the SubTree node leaves out takes the model's default, as if it were written
    (``{key}`` remaps, other text is a literal), and one without a default is an error.
    With ``_autoremap`` it adds nothing.
    """
    given = {p.name for p in ports}
    added = []
    for port in model.ports:
        if port.name in given:
            continue
        if port.default is None:
            raise CarveError(f"the SubTree model {model.id} ({model.location}) declares the port '{port.name}' "
                             "without a default, and this SubTree does not set it", _loc(source, element),
                             expected=f'{port.name}="..." on the SubTree, or a default in its model',
                             source_line=_line(source, _lineno(element)))
        added.append(PortValue.parse(port.name, port.default))
    return tuple(added)


def _subtree_flags(version: int, plus: bool) -> frozenset[str]:
    """The attributes of a SubTree element that are switches rather than remappings.

    BT.CPP 3.8 reads ``__shared_blackboard`` only on a SubTree and ``__autoremap`` only
    on a SubTreePlus; on the other kind each is an ordinary remapping or literal. A v4
    file has ``_autoremap``; carve also takes the v3 spellings there, as old names.
    """
    if version == 3:
        return frozenset({"__autoremap"}) if plus else frozenset({"__shared_blackboard"})
    return frozenset({"_autoremap", "__autoremap", "__shared_blackboard"})


def _scope(tree_id: str, ports: tuple[PortValue, ...], flag_names: frozenset[str], source: _Source,
           element: etree._Element, plus: bool) -> SubTreeScope:
    flags = {p.name: _flag(p, source, element) for p in ports if p.name in flag_names}
    remap: list[tuple[str, str]] = []
    literals: list[tuple[str, str]] = []
    root_remap: list[tuple[str, str]] = []
    for port in ports:
        if port.name in flag_names:
            continue
        if source.version == 3 and not plus:
            # v3 <SubTree internal="external">: the text itself names the parent's entry
            # (Blackboard::addSubtreeRemapping stores it as written, braces and all).
            remap.append((port.name, port.text))
        elif source.version == 3:
            # v3 SubTreePlus: "{key}" remaps (TreeNode::stripBlackboardPointer, so "{=}"
            # names the entry "="); any other text is a literal; "@" means nothing.
            key = _v3_pointer(port.text)
            if key is None:
                literals.append((port.name, port.text))
            else:
                remap.append((port.name, key))
        elif port.kind is PortKind.ROOT_ENTRY:
            root_remap.append((port.name, port.key or port.name))
        elif port.kind in (PortKind.ENTRY, PortKind.SAME_NAME):
            remap.append((port.name, port.key or port.name))
        else:
            literals.append((port.name, port.text))
    return SubTreeScope(tree_id, tuple(remap), tuple(literals), tuple(root_remap),
                        autoremap=flags.get("_autoremap", False) or flags.get("__autoremap", False),
                        shared=flags.get("__shared_blackboard", False))


def _v3_pointer(text: str) -> str | None:
    """BT.CPP 3's TreeNode::isBlackboardPointer/stripBlackboardPointer: "{key}" -> "key"."""
    stripped = text.strip()
    if len(stripped) >= 3 and stripped[0] == "{" and stripped[-1] == "}":
        return stripped[1:-1].strip()
    return None


_TRUE = ("1", "true", "TRUE", "True")
_FALSE = ("0", "false", "FALSE", "False")


def _flag(port: PortValue, source: _Source, element: etree._Element) -> bool:
    """BT.CPP's convertFromString<bool>: these spellings only, anything else is an error."""
    text = port.text.strip()
    if text in _TRUE or text in _FALSE:
        return text in _TRUE
    raise CarveError(f"'{port.name}' of a SubTree is not a boolean", _loc(source, element),
                     expected="true or false (also 1/0, TRUE/FALSE, True/False)", found=port.text,
                     source_line=_line(source, _lineno(element)))
