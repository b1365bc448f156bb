"""Contracts files: the world a tree acts in and what each skill promises, in YAML.

A contracts file declares typed variables, the environment's own updates and one
contract per leaf registration ID; :func:`load_contracts` reads it (with its includes)
into a :class:`~carve.model.contracts.ContractSet`, and :func:`bind` instantiates the
contracts for the leaves of one tree. The semantics of a contract are in the docstring
of :mod:`carve.model.contracts`; this module is only the notation and its checks.

Schema (every key optional unless marked *required*)::

    include: [common.yaml, carve:skills/contracts/seed.yaml]
    enums:                        # scripting enums (BT.CPP registers them in C++)
      Color: {RED: 1, BLUE: 2}    # the values of one C++ enum (registerScriptingEnums)
      SPEED_MAX: 3                # or one value (registerScriptingEnum("SPEED_MAX", 3))
    world:                        # variables the skills change and observe
      NAME:
        type: bool | enum | int   # required
        values: [a, b, c]         # enum: required, names usable in expressions
        min: 0                    # int: required, inclusive
        max: 3                    # int: required, inclusive
        initial: VALUE            # required: one value, or {any_of: [VALUE, ...]}
        optional: true            # dropped from a tree's model that never uses it
        description: text
    blackboard:                   # typed root-blackboard entries, same schema as world
      NAME: {...}
    initial:                      # new initial values for variables declared above or
      NAME: VALUE | {any_of: [..]}  # in an included file
    environment:                  # updates between root ticks, in this order
      - name: NAME                # required, unique
        when: EXPR                # guard; default: always enabled
        set: {VAR: EXPR, ...}     # required; world variables only
        always: true              # false: may or may not happen when enabled
        description: text
    contracts:
      LEAF_ID:                    # a registration ID, e.g. GoTo
        kind: action | condition  # required
        description: text
        requires: EXPR            # checked when the leaf starts
        # actions only:
        resources: [NAME | $port, ...]   # held while RUNNING
        running: false | {min_ticks: N, max_ticks: M}   # required for actions
        outcomes:                 # required for actions, at least one
          - status: SUCCESS | FAILURE     # required (a bare SUCCESS is short for this)
            when: EXPR
            effects: {VAR: EXPR, ...}     # applied in order
        on_halt: {VAR: EXPR, ...}
        # conditions only:
        returns: EXPR             # SUCCESS exactly when it holds; omitted: either

Expressions are carve's expression language (BT.CPP script syntax, no assignments):
they read world and blackboard variables by name and enum values by name. An effect's
value may be ``any_of(a, b, ...)`` (a nondeterministic choice), as its whole value.
``running: {..}`` defaults to ``min_ticks: 0`` and no ``max_ticks`` (unbounded);
``running: false`` is a synchronous skill.

``$port`` and ``${port}`` in expressions, effect targets and ``resources`` are replaced
by the leaf's port value (``${target}_found`` with ``target="bottle"`` reads
``bottle_found``); a port the leaf does not set takes the default of its
``<TreeNodesModel>``. A port bound to a root-blackboard entry (``target="{dest}"``)
substitutes the entry's name, and only where the reference is a whole name. A
``resources`` port may list several names separated by commas.

``optional: true`` marks a variable of a library (``carve:contracts/nav2.yaml``):
a tree whose bound contracts, properties and kept environment updates neither read
nor write it is checked without it, and without the updates that only set such
variables, so a library's variables cost nothing where its nodes are not used.

``enums:`` gives names a value in the tree's scripts and Switch cases, as BT.CPP's
``registerScriptingEnum`` does; a group's name (``Color``) is only documentation, as in
BT.CPP only the value names are registered. :func:`load_enums` reads them and
:func:`carve.model.enums.with_enums` adds them to a tree.

Includes are read first, in order; a path is relative to the including file, or, with
the prefix ``carve:``, relative to the installed ``carve`` package
(``carve:skills/contracts/seed.yaml``). A file included twice is read once. Variable
names, update names and contract IDs must be unique across all files.

Checked when loading: unknown keys, value types, domains of initial values and of
literal effect values, unknown variables and enum values in expressions (with the
closest name), expression types (conditions must be boolean), ``min_ticks >
max_ticks``, contracts for carve's built-in nodes. Contracts whose expressions use
``$port`` are checked again for each leaf by :func:`bind`, whose errors still point at
the YAML line and name the leaf. Contracts for IDs a tree does not use are fine.

Example::

    world:
      robot_at: {type: enum, values: [home, kitchen], initial: home}
    contracts:
      GoTo:
        kind: action
        resources: [base]
        running: {min_ticks: 1, max_ticks: 5}
        outcomes:
          - status: SUCCESS
            effects: {robot_at: $target}
          - FAILURE
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Iterator, Mapping, Sequence

import carve
from carve.errors import CarveError, SourceLocation
from carve.model.contracts import (BoundModel, Contract, ContractSet, ContractTemplate, LeafKind, Outcome,
                                   OutcomeTemplate)
from carve.model.enums import EnumValue, check_name
from carve.model.expr import (BUILTIN_FUNCTIONS, Assign, BoolLiteral, Call, Compare, Expr, FloatLiteral,
                              FunctionRegistry, FunctionSpec, IntLiteral, Name, Program, ScriptError, Source,
                              StringLiteral, Ternary, Unary, ValueType, common_type, infer_type, parse_expression,
                              parse_script)
from carve.model.expr.ast import children
from carve.model.ir import Category, Node, PortKind, PortValue, Tree
from carve.model.observables import OBSERVABLE_NAMES, RESERVED_VARIABLES, STATUS_VALUES
from carve.model.world import Assignment, Domain, EnvironmentUpdate, Kind, Value, Variable, World
from carve.model.yaml_source import (LocatedText, YList, YMap, YNode, YScalar, as_bool, as_int, as_list, as_map,
                                     as_scalar, as_text, check_keys, describe, description_of, error_at, load_yaml,
                                     location_of)
from carve.runtime.blackboard import ScopeResolver
from carve.runtime.registry import runner_factory

#: ``any_of(a, b, ...)``: a nondeterministic choice, allowed as an effect's whole value.
ANY_OF = FunctionSpec("any_of", 1, None, common_type)
EFFECT_FUNCTIONS: FunctionRegistry = BUILTIN_FUNCTIONS.with_functions(ANY_OF)
PACKAGE_PREFIX = "carve:"
#: Names a variable or enum value may not take: literals, property names, statuses.
RESERVED_NAMES = frozenset({"true", "false"}) | RESERVED_VARIABLES | frozenset(STATUS_VALUES)

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_PORT_REF = re.compile(r"\$(?:\{(?P<braced>[A-Za-z_][A-Za-z0-9_]*)\}|(?P<bare>[A-Za-z_][A-Za-z0-9_]*))")
_EXPR_START = SourceLocation("<expression>", 1, 1)
_STATUSES = ("SUCCESS", "FAILURE")
_TOP_KEYS = ("include", "enums", "world", "blackboard", "initial", "environment", "contracts", "description")
_VARIABLE_KEYS = ("type", "values", "min", "max", "initial", "optional", "description")
_UPDATE_KEYS = ("name", "when", "set", "always", "description")
_ACTION_KEYS = ("kind", "description", "requires", "resources", "running", "outcomes", "on_halt")
_CONDITION_KEYS = ("kind", "description", "requires", "returns")
_OUTCOME_KEYS = ("status", "when", "effects")
_RUNNING_KEYS = ("min_ticks", "max_ticks")


# --- expression texts and their checks -------------------------------------------------


@dataclass(frozen=True, slots=True)
class ExprText:
    """An expression as written in YAML and as parsed (after ``$port`` substitution).

    ``segments`` are the substituted ranges ``(new_start, new_end, old_start, old_end)``,
    so an error found in the parsed text is reported at the written column.
    """

    written: str
    location: SourceLocation
    text: str
    segments: tuple[tuple[int, int, int, int], ...] = ()
    context: str = ""  # appended to every message, e.g. which leaf the contract was bound to
    unbound: bool = False  # substituted with placeholders: names containing them are wildcards

    @staticmethod
    def plain(text: str, location: SourceLocation) -> ExprText:
        return ExprText(text, location, text)

    @property
    def source_line(self) -> str:
        """The file's line the expression starts on, when it is known."""
        return self.written.source_line if isinstance(self.written, LocatedText) else ""

    def written_offset(self, offset: int) -> int:
        shift = 0
        for new_start, new_end, old_start, old_end in self.segments:
            if offset < new_start:
                break
            if offset < new_end:
                return old_start
            shift = old_end - new_end
        return offset + shift

    def error(self, message: str, offset: int, *, expected: str | None = None, found: str | None = None,
              choices: Iterable[str] | None = None) -> CarveError:
        written = self.written_offset(offset)
        error = Source(self.written, self.location).error(message + self.context, written, found=found,
                                                          choices=choices)
        line = self.source_line if self.source_line and "\n" not in self.written[:written] else error.source_line
        if expected is None and line == error.source_line:
            return error
        return ScriptError(error.message, error.location, expected=expected, found=found, choices=choices,
                           source_line=line)

    def relocate(self, error: ScriptError) -> CarveError:
        """A script error located in the parsed text, moved to the written text."""
        location = error.location or _EXPR_START
        lines = self.text.split("\n")
        offset = sum(len(line) + 1 for line in lines[:max(location.line - 1, 0)]) + max(location.column - 1, 0)
        return self.error(error.message, offset, found=error.found, choices=error.choices)

    def parse(self, functions: FunctionRegistry) -> Expr:
        try:
            return parse_expression(self.text, _EXPR_START, True, functions=functions)
        except ScriptError as error:
            raise self.relocate(error) from None

    def wildcards(self, expr: Expr) -> frozenset[str]:
        """The names of ``expr`` not known before binding: those containing a placeholder."""
        if not self.unbound:
            return frozenset()
        return frozenset(name.key for name in _names(expr)
                         if any(name.span[0] < end and start < name.span[1] for start, end, _, _ in self.segments))


def _walk(expr: Expr) -> Iterator[Expr]:
    yield expr
    for child in children(expr):
        yield from _walk(child)


def _names(expr: Expr) -> Iterator[Name]:
    return (node for node in _walk(expr) if isinstance(node, Name))


def value_type(domain: Domain) -> ValueType:
    """The static type of a variable: enums are integers, as BT.CPP stores them."""
    return ValueType.BOOL if domain.kind is Kind.BOOL else ValueType.INT


def _int_literal(expr: Expr) -> int | None:
    if isinstance(expr, IntLiteral):
        return expr.value
    if isinstance(expr, Unary) and expr.op == "-" and isinstance(expr.operand, IntLiteral):
        return -expr.operand.value
    return None


_LITERALS = (BoolLiteral, IntLiteral, FloatLiteral, StringLiteral)


@dataclass(frozen=True)
class ExpressionScope:
    """The names an expression may use and their types, with carve's extra checks.

    ``infer_type`` checks BT.CPP's typing; on top of it an enum variable may be compared
    with and assigned only the names of its own enum, an int variable only literals in
    its range. ``labelled`` are further enum-like names and calls (``root``,
    ``status(n)`` in properties) with the names they range over.
    """

    domains: Mapping[str, Domain]
    enums: frozenset[str]
    functions: FunctionRegistry = EFFECT_FUNCTIONS
    extra_types: Mapping[str, ValueType] = field(default_factory=dict)
    labelled: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    @staticmethod
    def of(world: World, functions: FunctionRegistry = EFFECT_FUNCTIONS, *, extra_enums: Iterable[str] = (),
           extra_types: Mapping[str, ValueType] | None = None,
           labelled: Mapping[str, tuple[str, ...]] | None = None) -> ExpressionScope:
        """The scope of ``world``'s variables and enum values, and the extras given."""
        domains = {variable.name: variable.domain for variable in world.variables}
        enums = frozenset(name for variable in world.variables for name in variable.domain.names) | set(extra_enums)
        return ExpressionScope(domains, enums, functions, dict(extra_types or {}), dict(labelled or {}))

    def condition(self, text: ExprText, what: str) -> Expr:
        """A boolean expression (a guard, a precondition, a formula)."""
        expr = text.parse(self.functions)
        wild = text.wildcards(expr)
        for node in _walk(expr):
            if isinstance(node, Call) and node.func == ANY_OF.name:
                raise text.error("any_of(...) chooses a value: it may only be the whole value of an effect",
                                 node.span[0])
        found = self._check(text, expr, wild)
        if found not in (ValueType.BOOL, ValueType.ANY):
            raise text.error(f"{what} must be a condition (true or false), found an expression of type "
                             f"{self._type_name(expr, found)}", expr.span[0])
        return expr

    def value(self, text: ExprText, target: str | None) -> Expr:
        """The value of an effect assigned to ``target`` (None: a target not yet known)."""
        expr = text.parse(self.functions)
        wild = text.wildcards(expr)
        choices = expr.args if isinstance(expr, Call) and expr.func == ANY_OF.name else (expr,)
        for choice in choices:
            for node in _walk(choice):
                if isinstance(node, Call) and node.func == ANY_OF.name:
                    raise text.error("any_of(...) may only be the whole value of an effect", node.span[0])
        self._check(text, expr, wild)
        domain = self.domains.get(target) if target is not None else None
        if domain is not None and target is not None:
            for choice in choices:
                self._assignable(text, choice, target, domain, wild)
        return expr

    # --- internals ---------------------------------------------------------------------

    def _types(self, wildcards: frozenset[str]) -> dict[str, ValueType]:
        types = {name: value_type(domain) for name, domain in self.domains.items()}
        types.update(self.extra_types)
        types.update(dict.fromkeys(wildcards, ValueType.ANY))
        return types

    def _check(self, text: ExprText, expr: Expr, wildcards: frozenset[str]) -> ValueType:
        types = self._types(wildcards)
        for name in _names(expr):
            if name.key not in types and name.key not in self.enums:
                raise text.error(f"unknown variable '{name.key}'", name.span[0], found=name.key,
                                 choices=[*self._types(frozenset()), *self.enums])
        for node in _walk(expr):
            if isinstance(node, Compare):
                for left, right in zip(node.operands, node.operands[1:]):
                    self._comparable(text, left, right)
                    self._comparable(text, right, left)
        return self._infer(text, expr, types)

    def _infer(self, text: ExprText, expr: Expr, types: Mapping[str, ValueType]) -> ValueType:
        try:
            return infer_type(expr, types, self.functions, enums=self.enums, source=Source(text.text, _EXPR_START))
        except ScriptError as error:
            raise text.relocate(error) from None

    def _label(self, expr: Expr) -> tuple[str, tuple[str, ...]] | None:
        """The enum names an expression ranges over (for an enum variable, ``root``...)."""
        if isinstance(expr, Name):
            domain = self.domains.get(expr.key)
            if domain is not None and domain.kind is Kind.ENUM:
                return f"'{expr.key}'", domain.names
            if expr.key in self.labelled:
                return f"'{expr.key}'", self.labelled[expr.key]
        if isinstance(expr, Call) and expr.func in self.labelled:
            return f"{expr.func}(...)", self.labelled[expr.func]
        return None

    def _is_constant(self, expr: Expr) -> bool:
        return isinstance(expr, Name) and expr.key in self.enums and expr.key not in self.domains

    def _comparable(self, text: ExprText, subject: Expr, other: Expr) -> None:
        label = self._label(subject)
        if label is None:
            return
        what, names = label
        if isinstance(other, Name) and self._is_constant(other):
            if other.key not in names:
                raise text.error(f"'{other.key}' is not a value of {what}", other.span[0], found=other.key,
                                 choices=names)
        elif isinstance(other, _LITERALS) or _int_literal(other) is not None:
            raise text.error(f"{what} is compared with a literal; compare it with one of its names", other.span[0],
                             choices=names)
        else:
            theirs = self._label(other)
            if theirs is not None and not set(names) & set(theirs[1]):
                raise text.error(f"{what} and {theirs[0]} have no value in common, so they are never equal",
                                 subject.span[0])

    def _assignable(self, text: ExprText, expr: Expr, target: str, domain: Domain, wild: frozenset[str]) -> None:
        if isinstance(expr, Name) and expr.key in wild:
            return
        if isinstance(expr, Ternary):
            self._assignable(text, expr.then, target, domain, wild)
            self._assignable(text, expr.otherwise, target, domain, wild)
            return
        types = self._types(wild)
        found = self._infer(text, expr, types)
        if domain.kind is Kind.BOOL:
            if found not in (ValueType.BOOL, ValueType.ANY):
                raise text.error(f"'{target}' is a bool, but this value is {self._type_name(expr, found)}",
                                 expr.span[0], expected="true, false or a condition")
        elif domain.kind is Kind.INT:
            literal = _int_literal(expr)
            if found in (ValueType.BOOL, ValueType.STRING) or isinstance(expr, FloatLiteral) or (
                    isinstance(expr, Name) and (self._is_constant(expr) or self._label(expr) is not None)):
                raise text.error(f"'{target}' is an {domain}, but this value is {self._type_name(expr, found)}",
                                 expr.span[0], expected=f"an integer from {domain.min} to {domain.max}")
            if literal is not None and not domain.contains(literal):
                raise text.error(f"{literal} is outside the domain of '{target}'", expr.span[0],
                                 expected=f"an integer from {domain.min} to {domain.max}", found=str(literal))
        else:
            self._enum_value(text, expr, target, domain)

    def _enum_value(self, text: ExprText, expr: Expr, target: str, domain: Domain) -> None:
        if isinstance(expr, Name):
            source = self.domains.get(expr.key)
            if self._is_constant(expr):
                if expr.key not in domain.names:
                    raise text.error(f"'{expr.key}' is not a value of '{target}'", expr.span[0], found=expr.key,
                                     choices=domain.names)
                return
            if source is not None and source.kind is Kind.ENUM:
                if not set(source.names) <= set(domain.names):
                    extra = ", ".join(n for n in source.names if n not in domain.names)
                    raise text.error(f"'{expr.key}' may hold {extra}, which '{target}' cannot", expr.span[0],
                                     choices=domain.names)
                return
        raise text.error(f"'{target}' is an enum: its value must be one of its names", expr.span[0],
                         choices=domain.names)

    def _type_name(self, expr: Expr, found: ValueType) -> str:
        if isinstance(expr, Name) and expr.key in self.domains:
            return f"the {self.domains[expr.key]} variable '{expr.key}'"
        if isinstance(expr, Name) and expr.key in self.enums:
            return f"the enum value '{expr.key}'"
        return found.value


# --- reading the YAML --------------------------------------------------------------------


def resolve_path(text: str, including_file: str | None, node: YNode | None = None) -> Path:
    """The file ``text`` names: ``carve:...`` in the package, else relative to the includer."""
    if text.startswith(PACKAGE_PREFIX):
        path = Path(carve.__file__).parent / text[len(PACKAGE_PREFIX):]
    else:
        base = Path(including_file).parent if including_file else Path()
        path = Path(os.path.normpath(base / text))
    if not path.is_file():
        message = f"the file '{text}' does not exist (looked for {path})"
        siblings = sorted(p.name for p in path.parent.glob("*.yaml")) if path.parent.is_dir() else []
        if node is not None:
            raise error_at(node, message, found=Path(text).name, choices=siblings or None)
        raise CarveError(message)
    return path


def load_contracts(*paths: str | os.PathLike[str]) -> ContractSet:
    """Read contracts files (as if one file included them all, in order)."""
    if not paths:  # a properties file may use no contracts: every leaf is then assumed
        return ContractSet(World(()), (), ())
    reader = _read_all(paths)
    return ContractSet(World(tuple(reader.variables.values()), tuple(reader.updates)), tuple(reader.templates),
                       tuple(reader.files), frozenset(reader.optional))


def load_enums(*paths: str | os.PathLike[str]) -> tuple[EnumValue, ...]:
    """The scripting enums that contracts files (and their includes) declare, in order."""
    return tuple(_read_all(paths).enums.values()) if paths else ()


def _read_all(paths: Iterable[str | os.PathLike[str]]) -> _Reader:
    reader = _Reader()
    for path in paths:
        reader.read(Path(path), None)
    return reader


@dataclass
class _Reader:
    """Accumulates the files read so far; every check sees what came before."""

    variables: dict[str, Variable] = field(default_factory=dict)
    updates: list[EnvironmentUpdate] = field(default_factory=list)
    optional: set[str] = field(default_factory=set)
    templates: list[ContractTemplate] = field(default_factory=list)
    enums: dict[str, EnumValue] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)
    done: set[Path] = field(default_factory=set)
    stack: list[Path] = field(default_factory=list)

    def read(self, path: Path, include: YNode | None) -> None:
        resolved = path.resolve()
        if resolved in self.stack:
            chain = " -> ".join(str(p) for p in [*self.stack, resolved])
            message = f"the includes form a cycle: {chain}"
            raise error_at(include, message) if include is not None else CarveError(message)
        if resolved in self.done:
            return
        self.done.add(resolved)
        self.stack.append(resolved)
        file = str(path)
        top = as_map(load_yaml(path), "a contracts file")
        check_keys(top, "a contracts file", _TOP_KEYS)
        for item in _items(top, "include", single=True):
            self.read(resolve_path(as_text(item, "an include"), file, item), item)
        self.files.append(file)
        for key, value in _mapping(top, "enums"):
            self._enum_entry(key, value)
        for section, on_blackboard in (("world", False), ("blackboard", True)):
            for key, spec in _mapping(top, section):
                self._declare(key, spec, on_blackboard)
        for key, value in _mapping(top, "initial"):
            self._initial(key, value)
        for item in _items(top, "environment"):
            self._update(item)
        for key, spec in _mapping(top, "contracts"):
            self._contract(key, spec)
        self.stack.pop()

    # --- variables -----------------------------------------------------------------------

    def _declare(self, key: YScalar, spec: YNode, on_blackboard: bool) -> None:
        name = key.text
        _check_new_name(key, name, "a variable", self.variables, self._enum_names())
        what = f"the variable '{name}'"
        spec_map = as_map(spec, what)
        check_keys(spec_map, what, _VARIABLE_KEYS, ("type", "initial"))
        domain = self._domain(spec_map, what)
        for value in domain.names:
            if value in self.variables:
                raise error_at(spec_map.get("values") or spec_map,
                               f"the enum value '{value}' of '{name}' is also the name of a variable")
            if value in self.enums:
                raise error_at(spec_map.get("values") or spec_map, f"the enum value '{value}' of '{name}' is also "
                               f"a scripting enum value (declared at {self.enums[value].location})")
        initial = _values(spec_map.get("initial") or spec_map, domain, f"the initial value of '{name}'")
        optional = spec_map.get("optional")
        if optional is not None and as_bool(optional, "'optional'"):
            self.optional.add(name)
        self.variables[name] = Variable(name, domain, initial, key.location, on_blackboard, description_of(spec_map))

    def _domain(self, spec: YMap, what: str) -> Domain:
        type_node = spec.get("type")
        assert type_node is not None
        kind_text = as_text(type_node, "'type'")
        kinds = {kind.value: kind for kind in Kind}
        if kind_text not in kinds:
            raise error_at(type_node, f"unknown type '{kind_text}' of {what}", found=kind_text, choices=kinds)
        kind = kinds[kind_text]
        allowed: tuple[str, ...] = {Kind.BOOL: (), Kind.ENUM: ("values",), Kind.INT: ("min", "max")}[kind]
        for other in ("values", "min", "max"):
            node = spec.get(other)
            if node is not None and other not in allowed:
                raise error_at(spec.key(other) or node, f"'{other}' does not apply to {_article(kind.value)} variable",
                               expected=", ".join(allowed) or "no domain keys for bool")
        for needed in allowed:
            if spec.get(needed) is None:
                raise error_at(spec, f"{what} is {_article(kind.value)} and needs '{needed}'",
                               expected=f"{needed}: ...")
        if kind is Kind.BOOL:
            return Domain(Kind.BOOL)
        if kind is Kind.INT:
            low_node, high_node = spec.get("min"), spec.get("max")
            assert low_node is not None and high_node is not None
            low, high = as_int(low_node, "'min'"), as_int(high_node, "'max'")
            if low > high:
                raise error_at(high_node, f"the domain of {what} is empty", expected=f"max >= min ({low})",
                               found=str(high))
            return Domain(Kind.INT, min=low, max=high)
        values_node = spec.get("values")
        assert values_node is not None
        names: list[str] = []
        for item in as_list(values_node, "'values'"):
            value = as_text(item, "an enum value")
            if not _IDENTIFIER.match(value) or value in RESERVED_NAMES:
                raise error_at(item, f"the enum value '{value}' cannot be written in an expression",
                               expected="a name of letters, digits and '_' that is not " + ", ".join(
                                   sorted(RESERVED_NAMES)), found=value)
            if value in names:
                raise error_at(item, f"the enum value '{value}' is listed twice")
            names.append(value)
        if not names:
            raise error_at(values_node, f"{what} is an enum without values", expected="at least one name")
        return Domain(Kind.ENUM, names=tuple(names))

    def _initial(self, key: YScalar, value: YNode) -> None:
        variable = self.variables.get(key.text)
        if variable is None:
            raise error_at(key, f"'initial' names '{key.text}', which is not a declared variable", found=key.text,
                           choices=self.variables)
        initial = _values(value, variable.domain, f"the initial value of '{key.text}'")
        self.variables[key.text] = Variable(variable.name, variable.domain, initial, variable.location,
                                            variable.blackboard, variable.description)

    def _enum_names(self) -> set[str]:
        names = {name for variable in self.variables.values() for name in variable.domain.names}
        return names | set(self.enums)

    # --- scripting enums -----------------------------------------------------------------

    def _enum_entry(self, key: YScalar, value: YNode) -> None:
        """``NAME: VALUE``, or a group ``Enum: {NAME: VALUE, ...}``."""
        if isinstance(value, YMap):
            for name, number in value:
                self._enum(name, number)
        else:
            self._enum(key, value)

    def _enum(self, key: YScalar, value: YNode) -> None:
        name = key.text
        check_name(name, key.location, key.source_line)
        if name in RESERVED_NAMES or name in OBSERVABLE_NAMES:
            raise error_at(key, f"'{name}' cannot be the name of a scripting enum value: carve reserves it",
                           found=name)
        if name in self.enums:
            raise error_at(key, f"the enum value '{name}' is declared twice (first at {self.enums[name].location})")
        if name in self.variables or name in self._enum_names():
            raise error_at(key, f"'{name}' is already the name of a variable or of one of its values", found=name)
        self.enums[name] = EnumValue(name, as_int(value, f"the value of the enum '{name}'"), key.location)

    def scope(self) -> ExpressionScope:
        return ExpressionScope.of(World(tuple(self.variables.values())))

    # --- environment ---------------------------------------------------------------------

    def _update(self, node: YNode) -> None:
        spec = as_map(node, "an environment update")
        check_keys(spec, "an environment update", _UPDATE_KEYS, ("name", "set"))
        name_node = spec.get("name")
        assert name_node is not None
        name = as_text(name_node, "the name of an update")
        for other in self.updates:
            if other.name == name:
                raise error_at(name_node, f"the environment update '{name}' is declared twice "
                                          f"(first at {other.location})")
        scope = self.scope()
        when_node = spec.get("when")
        when = scope.condition(_expr_text(when_node, "'when'"), "'when'") if when_node is not None else None
        world_names = [v.name for v in self.variables.values() if not v.blackboard]
        assignments = []
        for target, value in as_map(spec.get("set") or spec, "'set'"):
            if target.text not in world_names:
                raise error_at(target, f"the environment can only set world variables; '{target.text}' is not one",
                               found=target.text, choices=world_names)
            assignments.append(Assignment(target.text, scope.value(_expr_text(value, "a value"), target.text),
                                          target.location))
        if not assignments:
            raise error_at(spec, f"the update '{name}' sets nothing", expected="set: {variable: value}")
        always_node = spec.get("always")
        self.updates.append(EnvironmentUpdate(
            name, when, tuple(assignments), as_bool(always_node, "'always'") if always_node is not None else True,
            name_node.location, description_of(spec)))

    # --- contracts -----------------------------------------------------------------------

    def _contract(self, key: YScalar, node: YNode) -> None:
        leaf_id = key.text
        what = f"the contract of '{leaf_id}'"
        if runner_factory(leaf_id) is not None:
            raise error_at(key, f"'{leaf_id}' is a built-in node: BT.CPP defines its behaviour, not a contract",
                           found=leaf_id)
        for other in self.templates:
            if other.leaf_id == leaf_id:
                raise error_at(key, f"'{leaf_id}' has two contracts (the first at {other.location})")
        spec = as_map(node, what)
        kind_node = spec.get("kind")
        if kind_node is None:
            raise error_at(spec, f"{what} needs the key 'kind'", expected="kind: action or kind: condition")
        kind_text = as_text(kind_node, "'kind'")
        kinds = {kind.value: kind for kind in LeafKind}
        if kind_text not in kinds:
            raise error_at(kind_node, f"unknown kind '{kind_text}'", found=kind_text, choices=kinds)
        kind = kinds[kind_text]
        allowed = _ACTION_KEYS if kind is LeafKind.ACTION else _CONDITION_KEYS
        for entry, _ in spec:
            if entry.text not in allowed and entry.text in (*_ACTION_KEYS, *_CONDITION_KEYS):
                raise error_at(entry, f"'{entry.text}' does not apply to the contract of {_article(kind.value)}", found=entry.text,
                               choices=allowed)
        check_keys(spec, what, allowed, ("running", "outcomes") if kind is LeafKind.ACTION else ())
        can_run, min_ticks, max_ticks = _running(spec.get("running"))
        template = ContractTemplate(
            leaf_id, kind, self._resources(spec.get("resources")), can_run, min_ticks, max_ticks,
            self._text(spec.get("requires"), "'requires'"),
            tuple(self._outcome(item) for item in _items(spec, "outcomes")),
            self._effects(spec.get("on_halt"), "'on_halt'"),
            self._text(spec.get("returns"), "'returns'"), key.location, description_of(spec))
        if kind is LeafKind.ACTION and not template.outcomes:
            raise error_at(spec.get("outcomes") or spec, f"{what} lists no outcome",
                           expected="at least one of - status: SUCCESS / - status: FAILURE")
        self.templates.append(template)
        check_template(template, self.scope())

    def _resources(self, node: YNode | None) -> tuple[str, ...]:
        if node is None:
            return ()
        names = []
        for item in as_list(node, "'resources'", single=True):
            text = as_scalar(item, "a resource").located()
            if not (_IDENTIFIER.match(text) or _PORT_REF.fullmatch(text)):
                raise error_at(item, f"'{text}' is not a resource name", expected="a name, or $port / ${port}",
                               found=str(text))
            names.append(text)
        return tuple(names)

    def _text(self, node: YNode | None, what: str) -> str | None:
        return _expr_text_raw(node, what) if node is not None else None

    def _outcome(self, node: YNode) -> OutcomeTemplate:
        if isinstance(node, YScalar):
            return OutcomeTemplate(_status(node), None, (), node.location)
        spec = as_map(node, "an outcome")
        check_keys(spec, "an outcome", _OUTCOME_KEYS, ("status",))
        status_node = spec.get("status")
        assert status_node is not None
        return OutcomeTemplate(_status(status_node), self._text(spec.get("when"), "'when'"),
                               self._effects(spec.get("effects"), "'effects'"), spec.location)

    def _effects(self, node: YNode | None, what: str) -> tuple[tuple[str, str, SourceLocation], ...]:
        if node is None:
            return ()
        effects = []
        for target, value in as_map(node, what):
            effects.append((target.located(), _expr_text_raw(value, "a value"), target.location))
        return tuple(effects)


def _article(noun: str) -> str:
    return ("an " if noun[0].lower() in "aeiou" else "a ") + noun


def _mapping(top: YMap, key: str) -> YMap:
    node = top.get(key)
    return as_map(node, f"'{key}'") if node is not None else YMap((), top.location, top.source_line)


def _items(spec: YMap, key: str, *, single: bool = False) -> YList:
    node = spec.get(key)
    return as_list(node, f"'{key}'", single=single) if node is not None else YList((), spec.location, "")


def _check_new_name(key: YScalar, name: str, what: str, variables: Mapping[str, Variable],
                    enum_names: set[str]) -> None:
    if not _IDENTIFIER.match(name) or name in RESERVED_NAMES or name in OBSERVABLE_NAMES:
        reserved = ", ".join(sorted(RESERVED_NAMES | OBSERVABLE_NAMES))
        raise error_at(key, f"'{name}' cannot be the name of {what}",
                       expected=f"letters, digits and '_', not one of {reserved}", found=name)
    if name in variables:
        raise error_at(key, f"the variable '{name}' is declared twice (first at {variables[name].location})")
    if name in enum_names:
        raise error_at(key, f"'{name}' is already an enum value, so it cannot name a variable")


def _values(node: YNode, domain: Domain, what: str) -> tuple[Value, ...]:
    if isinstance(node, YMap):
        check_keys(node, what, ("any_of",), ("any_of",))
        any_of = node.get("any_of")
        assert any_of is not None
        items = as_list(any_of, "'any_of'").items
        if not items:
            raise error_at(any_of, f"{what} chooses from no values", expected="at least one value")
        values = [_value(item, domain, what) for item in items]
        return tuple(dict.fromkeys(values))
    return (_value(node, domain, what),)


def _value(node: YNode, domain: Domain, what: str) -> Value:
    scalar = as_scalar(node, what)
    value: object = scalar.value
    if domain.kind is Kind.ENUM:
        value = scalar.text
    if not domain.contains(value):
        raise error_at(node, f"{what} is outside the domain {domain}", expected=f"a value of {domain}",
                       found=describe(node), choices=domain.names or None)
    assert isinstance(value, (bool, int, str))
    return value


def _running(node: YNode | None) -> tuple[bool, int, int | None]:
    if node is None:
        return False, 0, 0
    if isinstance(node, YScalar):
        return (True, 0, None) if as_bool(node, "'running'") else (False, 0, 0)
    spec = as_map(node, "'running'")
    check_keys(spec, "'running'", _RUNNING_KEYS)
    low_node, high_node = spec.get("min_ticks"), spec.get("max_ticks")
    low = as_int(low_node, "'min_ticks'", minimum=0) if low_node is not None else 0
    high = as_int(high_node, "'max_ticks'", minimum=1) if high_node is not None else None
    if high is not None and low > high:
        raise error_at(low_node or spec, "min_ticks is larger than max_ticks", expected=f"min_ticks <= {high}",
                       found=str(low))
    return True, low, high


def _status(node: YNode) -> str:
    text = as_text(node, "a status")
    if text not in _STATUSES:
        raise error_at(node, f"an outcome's status must be SUCCESS or FAILURE, not '{text}'", found=text,
                       choices=_STATUSES)
    return text


def _expr_text_raw(node: YNode, what: str) -> LocatedText:
    if not isinstance(node, YScalar) or node.is_null:
        hint = " (inside [...] or {...}, quote an expression that contains ',')" if isinstance(node, YScalar) else ""
        raise error_at(node, f"{what} must be an expression",
                       expected="an expression such as robot_at == kitchen" + hint, found=describe(node))
    return node.located()


def _expr_text(node: YNode, what: str) -> ExprText:
    text = _expr_text_raw(node, what)
    return ExprText.plain(text, text.location)


# --- $port substitution ----------------------------------------------------------------------

Replace = Callable[[str, int, int], str]


def substitute(text: str, location: SourceLocation, replace: Replace, context: str = "", *,
               unbound: bool = False) -> ExprText:
    """``text`` with every ``$port``/``${port}`` replaced by ``replace(port, start, end)``."""
    pieces: list[str] = []
    segments: list[tuple[int, int, int, int]] = []
    done = size = 0
    for match in _PORT_REF.finditer(text):
        start, end = match.span()
        stray = text.find("$", done, start)
        if stray >= 0:
            raise ExprText.plain(text, location).error("'$' must start a port reference: $port or ${port}", stray)
        pieces.append(text[done:start])
        size += start - done
        replacement = replace(match.group("braced") or match.group("bare"), start, end)
        pieces.append(replacement)
        segments.append((size, size + len(replacement), start, end))
        size += len(replacement)
        done = end
    stray = text.find("$", done)
    if stray >= 0:
        raise ExprText.plain(text, location).error("'$' must start a port reference: $port or ${port}", stray)
    pieces.append(text[done:])
    return ExprText(text, location, "".join(pieces), tuple(segments), context, unbound)


def _placeholder(_port: str, start: int, end: int) -> str:
    return "_" * (end - start)


def check_template(template: ContractTemplate, scope: ExpressionScope) -> None:
    """Check a template as far as possible before ports are known (substituted names are
    wildcards)."""
    def text_of(text: str) -> ExprText:
        return substitute(text, location_of(text, template.location), _placeholder, unbound=True)

    if template.requires is not None:
        scope.condition(text_of(template.requires), "'requires'")
    if template.returns is not None:
        scope.condition(text_of(template.returns), "'returns'")
    for outcome in template.outcomes:
        if outcome.when is not None:
            scope.condition(text_of(outcome.when), "'when'")
        _check_effects(outcome.effects, scope, text_of)
    _check_effects(template.halt_effects, scope, text_of)


def _check_effects(effects: Sequence[tuple[str, str, SourceLocation]], scope: ExpressionScope,
                   text_of: Callable[[str], ExprText]) -> None:
    for target, value, where in effects:
        target_text = text_of(target)
        templated = target_text.text != target
        if not templated:
            _target(target_text, scope)
        scope.value(text_of(value), None if templated else target)


def _target(text: ExprText, scope: ExpressionScope) -> str:
    name = text.text.strip()
    if name not in scope.domains:
        raise text.error(f"an effect assigns '{name}', which is not a variable", 0, found=name,
                         choices=scope.domains)
    return name


# --- binding to a tree ---------------------------------------------------------------------------


def bind(tree: Tree, contracts: ContractSet) -> BoundModel:
    """Instantiate the contract of every external leaf of ``tree``.

    External leaves are those without a built-in runner. The world gains the root
    blackboard entries the tree uses: declared under ``blackboard:`` or inferred
    from the tree (:func:`tree_blackboard`).
    """
    resolver = ScopeResolver(tree)
    world = World(contracts.world.variables + tree_blackboard(tree, contracts.world, resolver),
                  contracts.world.updates)
    scope = ExpressionScope.of(world)
    bound: list[tuple[int, Contract]] = []
    assumed: list[int] = []
    for leaf in tree.leaves:
        if runner_factory(leaf.id) is not None:
            continue
        template = contracts.template(leaf.id)
        if template is None:
            assumed.append(leaf.uid)
        else:
            bound.append((leaf.uid, _Binder(tree, leaf, template, scope, resolver).contract()))
    return BoundModel(world, tuple(bound), tuple(assumed))


class _Binder:
    """One template instantiated for one leaf."""

    def __init__(self, tree: Tree, leaf: Node, template: ContractTemplate, scope: ExpressionScope,
                 resolver: ScopeResolver) -> None:
        self.leaf = leaf
        self.template = template
        self.scope = scope
        self.resolver = resolver
        self.context = f" (in the contract of '{template.leaf_id}' bound to leaf '{leaf.name}' at {leaf.location})"
        model = tree.model(leaf.id)
        self.declared = model is not None  # the tree says whether the leaf is an action or a condition
        self.ports = {port.name: PortValue.parse(port.name, port.default)
                      for port in (model.ports if model else ()) if port.default is not None}
        self.ports.update({port.name: port for port in leaf.ports})

    def contract(self) -> Contract:
        t = self.template
        category = LeafKind.CONDITION if self.leaf.category is Category.CONDITION else LeafKind.ACTION
        if self.declared and category is not t.kind:
            raise CarveError(f"the contract of '{t.leaf_id}' is for {_article(t.kind.value)}, but the tree declares "
                             f"'{self.leaf.name}' ({self.leaf.location}) as {_article(self.leaf.category.value)}",
                             t.location,
                             expected=f"kind: {category.value}", found=f"kind: {t.kind.value}")
        return Contract(
            t.leaf_id, t.kind, self.resources(), t.can_run, t.min_ticks, t.max_ticks,
            self.condition(t.requires, "'requires'"),
            tuple(Outcome(o.status, self.condition(o.when, "'when'"), self.effects(o.effects), o.location)
                  for o in t.outcomes),
            self.effects(t.halt_effects), self.condition(t.returns, "'returns'"), t.location, t.description)

    def text(self, written: str) -> ExprText:
        location = location_of(written, self.template.location)

        def replace(port: str, start: int, end: int) -> str:
            value = self.port(port, written, location, start)
            if value.kind is PortKind.LITERAL:
                return value.text.strip()
            assert value.key is not None
            key = self.resolver.resolve(self.leaf.scope, "@" + value.key if value.kind is PortKind.ROOT_ENTRY
                                        else value.key)
            whole = (start == 0 or not _is_name_char(written[start - 1])) and (
                end == len(written) or not _is_name_char(written[end]))
            if ":" in key or not whole:
                why = ("a SubTree's own entry" if ":" in key else "part of a longer name, where only a literal fits")
                raise ExprText.plain(written, location).error(
                    f"port '{port}' of '{self.leaf.name}' is the blackboard entry {value.text}, and here it would be "
                    f"{why}{self.context}", start)
            return key

        return substitute(written, location, replace, self.context)

    def port(self, port: str, written: str, location: SourceLocation, offset: int) -> PortValue:
        value = self.ports.get(port)
        if value is None:
            raise ExprText.plain(written, location).error(
                f"the contract uses the port '{port}', which leaf '{self.leaf.name}' does not set{self.context}",
                offset, found=port, choices=self.ports or ["(the leaf sets no ports)"])
        return value

    def condition(self, written: str | None, what: str) -> Expr | None:
        if written is None:
            return None
        return self.scope.condition(self.text(written), what)

    def effects(self, effects: Sequence[tuple[str, str, SourceLocation]]) -> tuple[Assignment, ...]:
        assignments = []
        for target, value, where in effects:
            name = _target(self.text(target), self.scope)
            assignments.append(Assignment(name, self.scope.value(self.text(value), name), where))
        return tuple(assignments)

    def resources(self) -> tuple[str, ...]:
        names: list[str] = []
        for written in self.template.resources:
            match = _PORT_REF.fullmatch(written)
            if match is None:
                names.append(written)
                continue
            location = location_of(written, self.template.location)
            port = match.group("braced") or match.group("bare")
            value = self.port(port, written, location, 0)
            if value.kind is not PortKind.LITERAL:
                raise ExprText.plain(written, location).error(
                    f"port '{port}' of '{self.leaf.name}' is the blackboard entry {value.text}: resources must be "
                    f"fixed names{self.context}", 0)
            for part in value.text.split(","):
                if part.strip():
                    names.append(part.strip())
        return tuple(dict.fromkeys(names))


def _is_name_char(char: str) -> bool:
    return char.isalnum() or char == "_"


# --- blackboard entries the tree uses ----------------------------------------------------------

_INFERRED = "inferred from the tree"


@dataclass
class _Use:
    nodes: list[Node] = field(default_factory=list)
    literals: list[Value] = field(default_factory=list)
    inferable: bool = True


def tree_blackboard(tree: Tree, world: World, resolver: ScopeResolver | None = None) -> tuple[Variable, ...]:
    """Typed variables for the root-blackboard entries ``tree`` uses but ``world`` lacks.

    A type is inferred when every write of the entry in the tree is a literal of one
    kind: ``x := 0`` and ``SetBlackboard value="3"`` give an int bounded by the literals
    written, ``true``/``false`` a bool, names (``'kitchen'``, ``kitchen``) an enum of
    them. An entry written by an output port, by arithmetic or a copy, or only read,
    must be declared under ``blackboard:``. Inferred entries may start with any value of
    their domain (BT.CPP would fail on a read before the first write).
    """
    variables, missing = _typed_entries(tree, world, resolver or ScopeResolver(tree))
    if missing:
        listed = ", ".join(f"'{key}' ({', '.join(str(n.location) for n in use.nodes)})" for key, use in missing)
        raise CarveError(f"carve cannot infer the type of the blackboard entries {listed}",
                         missing[0][1].nodes[0].location, found=", ".join(key for key, _ in missing),
                         expected="each declared under 'blackboard:' in a contracts file, e.g. "
                                  "NAME: {type: int, min: 0, max: 3, initial: 0}")
    return variables


def untyped_entries(tree: Tree, world: World) -> tuple[str, ...]:
    """The root-blackboard entries ``tree`` uses whose type ``world`` does not declare and
    :func:`tree_blackboard` cannot infer (those a contracts file must declare)."""
    return tuple(key for key, _ in _typed_entries(tree, world, ScopeResolver(tree))[1])


def _typed_entries(tree: Tree, world: World,
                   resolver: ScopeResolver) -> tuple[tuple[Variable, ...], list[tuple[str, _Use]]]:
    declared = {variable.name: variable for variable in world.variables}
    enum_names = {name for variable in world.variables for name in variable.domain.names} | {n for n, _ in tree.enums}
    uses: dict[str, _Use] = {}
    for node in tree.nodes:
        for key, literal in _node_uses(tree, node, resolver, enum_names):
            use = uses.setdefault(key, _Use())
            if node not in use.nodes:
                use.nodes.append(node)
            if literal is _UNKNOWN:
                use.inferable = False
            elif literal is not None:
                assert isinstance(literal, (bool, int, str))
                use.literals.append(literal)
    variables: list[Variable] = []
    missing: list[tuple[str, _Use]] = []
    for key, use in uses.items():
        if key in RESERVED_NAMES:
            raise CarveError(f"the tree uses the blackboard entry '{key}', a name carve reserves for properties",
                             use.nodes[0].location, expected="another name than " + ", ".join(sorted(RESERVED_NAMES)),
                             found=key)
        variable = declared.get(key)
        if variable is not None:
            if not variable.blackboard:
                raise CarveError(f"the tree uses the blackboard entry '{key}', which has the name of a world "
                                 f"variable (declared at {variable.location})", use.nodes[0].location,
                                 expected="distinct names for blackboard entries and world variables", found=key)
            continue
        domain = _infer_domain(use.literals, set(declared) | set(uses)) if use.inferable else None
        if domain is None:
            missing.append((key, use))
            continue
        variables.append(Variable(key, domain, domain.values(), use.nodes[0].location, True, _INFERRED))
    return tuple(variables), missing


_UNKNOWN = object()  # a write whose value carve cannot bound


def _node_uses(tree: Tree, node: Node, resolver: ScopeResolver,
               enum_names: set[str]) -> Iterator[tuple[str, object]]:
    """(root key, literal written or None for a read or _UNKNOWN) for each use by ``node``."""
    def root(key: str) -> str | None:
        resolved = resolver.resolve(node.scope, key)
        return None if ":" in resolved else resolved

    if node.category is Category.SUBTREE:
        return
    external = runner_factory(node.id) is None
    model = tree.model(node.id)
    for port in node.ports:
        if node.id == "SetBlackboard" and port.name == "output_key":
            key = root(port.key if port.key is not None else port.text.strip())
            value = node.port("value")
            if key is not None:
                literal = _text_literal(value.text, enum_names) if value and value.kind is PortKind.LITERAL else None
                yield key, _UNKNOWN if literal is None else literal
            continue
        if port.kind in (PortKind.ENTRY, PortKind.ROOT_ENTRY) and port.key is not None:
            key = root("@" + port.key if port.kind is PortKind.ROOT_ENTRY else port.key)
            if key is None:
                continue
            declared = next((p for p in (model.ports if model else ()) if p.name == port.name), None)
            writes = external and declared is not None and declared.direction in ("output", "inout")
            yield key, _UNKNOWN if writes else None
    programs = [script.program for script in node.scripts]
    for port_name in ("code", "if"):
        script = node.port(port_name)
        if script is not None and node.id in ("Script", "ScriptCondition", "Precondition"):
            programs.append(parse_script(script.text, node.location))
    for program in programs:
        yield from _script_uses(program, root, enum_names)


def _script_uses(program: Program, root: Callable[[str], str | None],
                 enum_names: set[str]) -> Iterator[tuple[str, object]]:
    for key in program.reads - enum_names:
        resolved = root(key)
        if resolved is not None:
            yield resolved, None
    for statement in program.statements:
        for node in _walk(statement):
            if isinstance(node, Assign):
                resolved = root(node.target.key)
                if resolved is None:
                    continue
                literal = _expr_literal(node.value, enum_names) if node.op in (":=", "=") else None
                yield resolved, _UNKNOWN if literal is None else literal


def _expr_literal(expr: Expr, enum_names: set[str]) -> Value | None:
    if isinstance(expr, BoolLiteral):
        return expr.value
    number = _int_literal(expr)
    if number is not None:
        return number
    if isinstance(expr, StringLiteral) and _IDENTIFIER.match(expr.value):
        return expr.value
    if isinstance(expr, Name) and expr.key in enum_names:
        return expr.key
    return None


def _text_literal(text: str, enum_names: set[str]) -> Value | None:
    stripped = text.strip()
    if stripped in ("true", "false"):
        return stripped == "true"
    if re.fullmatch(r"-?[0-9]+", stripped):
        return int(stripped)
    return stripped if _IDENTIFIER.match(stripped) else None


def _infer_domain(literals: Sequence[Value], variable_names: set[str]) -> Domain | None:
    if not literals:
        return None
    if all(isinstance(v, bool) for v in literals):
        return Domain(Kind.BOOL)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in literals):
        numbers = [int(v) for v in literals]
        return Domain(Kind.INT, min=min(numbers), max=max(numbers))
    if all(isinstance(v, str) for v in literals):
        names = tuple(dict.fromkeys(str(v) for v in literals))
        if any(name in RESERVED_NAMES or name in variable_names for name in names):
            return None
        return Domain(Kind.ENUM, names=names)
    return None
