"""Properties files: what must hold of one tree running against its contracts, in YAML.

Schema (keys optional unless marked *required*)::

    contracts: [fetch_bottle.contracts.yaml]   # required: contracts files (see
                                               # contracts_yaml), relative to this file
                                               # or carve:...
    nodes:                                     # aliases for node observables, for nodes
      right: FetchBottle/fetch/grasp_right     # whose instance name is shared or awkward
    properties:                                # required
      - name: NAME                             # required, unique
        description: text
        # exactly one of:
        invariant: FORMULA                     # holds in every reachable state
        never: FORMULA                         # holds in no reachable state
        reachable: FORMULA                     # holds in some reachable state
        eventually: FORMULA                    # holds at some point of every fair path
        response: {whenever: P, eventually: Q, within: N}   # within optional
        precedence: {no: P, before: Q}         # P never holds until Q has held
        termination: true | {within: N}        # the root returns SUCCESS or FAILURE
        resource_exclusion: true               # carve's checks, added to every file
        preconditions: true                    # unless listed (to rename or describe them)
        fairness:                              # eventually / response / termination only
          - eventually_succeeds: LEAF          # ticked infinitely often -> succeeds so too
          - infinitely_often: FORMULA

Formulas are boolean expressions over world variables, blackboard entries, ``root``,
``tick``, the status names and the node observables of :mod:`carve.model.observables`
(see :mod:`carve.model.properties` for their meaning), typed with carve's types when the
file is loaded (:mod:`carve.model.formula_types`: a formula is a bool, ``==`` compares
values of one type, an enum only with its own values). A node is named by its
instance name, uid or path, or by an alias under ``nodes:``; in a formula only names
fit (a path or uid needs an alias). Loaded formulas name every observed node by uid.
"""

from __future__ import annotations

import os
import re
from dataclasses import replace
from pathlib import Path

from carve.errors import CarveError
from carve.model.contracts import BoundModel
from carve.model.contracts_yaml import ExpressionScope, ExprText, bind, load_contracts, resolve_path
from carve.model.expr import Binary, Call, Compare, Expr, Logical, Name, Ternary, Unary, ValueType
from carve.model.formula_types import check_formula
from carve.model.ir import Tree
from carve.model.optional_world import drop_unused
from carve.model.observables import OBSERVABLE_NAMES, PROPERTY_FUNCTIONS, ROOT, STATUS_VALUES, TICK, resolve_node
from carve.model.properties import Fairness, Property, PropertyKind, PropertySet
from carve.model.yaml_source import (YMap, YNode, YScalar, as_bool, as_int, as_list, as_map, as_text, check_keys,
                                     describe, description_of, error_at, load_yaml)

#: The properties carve adds to every file that does not list one of their kind.
DEFAULT_PROPERTIES = (
    ("resource_exclusion", PropertyKind.RESOURCE_EXCLUSION, "no resource is held by two RUNNING leaves at once"),
    ("contract_preconditions", PropertyKind.PRECONDITIONS, "no leaf starts while its contract's 'requires' is false"),
)
_FORMULA_KINDS = {kind.value: kind for kind in (PropertyKind.INVARIANT, PropertyKind.NEVER, PropertyKind.REACHABLE,
                                                PropertyKind.EVENTUALLY)}
_KINDS = {kind.value: kind for kind in PropertyKind}
_LIVENESS = (PropertyKind.EVENTUALLY, PropertyKind.RESPONSE, PropertyKind.TERMINATION)
_PROPERTY_KEYS = ("name", "description", "fairness", *_KINDS)
_FAIRNESS_KINDS = ("eventually_succeeds", "infinitely_often")
_ALIAS = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def contract_paths(path: str | os.PathLike[str]) -> tuple[Path, ...]:
    """The contracts files a properties file names, resolved."""
    top = as_map(load_yaml(path), "a properties file")
    return tuple(resolve_path(as_text(item, "a contracts file"), str(path), item) for item in _contracts(top))


def load_for_tree(path: str | os.PathLike[str], tree: Tree) -> tuple[BoundModel, PropertySet]:
    """Load a properties file, its contracts bound to ``tree`` (without the optional
    variables nothing uses: :mod:`carve.model.optional_world`)."""
    contracts = load_contracts(*contract_paths(path))
    bound = bind(tree, contracts)
    properties = load_properties(path, tree, bound)
    return drop_unused(bound, properties, contracts.optional), properties


def load_properties(path: str | os.PathLike[str], tree: Tree, bound: BoundModel) -> PropertySet:
    """Read a properties file for ``tree`` with its contracts ``bound``."""
    file = str(path)
    top = as_map(load_yaml(path), "a properties file")
    check_keys(top, "a properties file", ("contracts", "nodes", "properties", "description"),
               ("contracts", "properties"))
    contracts = tuple(as_text(item, "a contracts file") for item in _contracts(top))
    for item in _contracts(top):
        resolve_path(as_text(item, "a contracts file"), file, item)
    reader = _Reader(tree, bound, _aliases(top.get("nodes"), tree))
    properties: list[Property] = []
    properties_node = top.get("properties")
    assert properties_node is not None
    for item in as_list(properties_node, "'properties'"):
        prop = reader.property(item)
        for other in properties:
            if other.name == prop.name:
                raise error_at(item, f"two properties are named '{prop.name}' (the first at {other.location})")
        properties.append(prop)
    for name, kind, description in DEFAULT_PROPERTIES:
        if any(p.kind is kind for p in properties):
            continue
        for p in properties:
            if p.name == name:
                raise CarveError(f"the name '{name}' is reserved for carve's {kind.value} property", p.location,
                                 expected=f"another name, or '{kind.value}: true' to list carve's property")
        properties.append(Property(name, kind, description, None, None, None, None, (),
                                   properties_node.location))
    return PropertySet(contracts, tuple(properties), file)


def _contracts(top: YMap) -> tuple[YNode, ...]:
    node = top.get("contracts")
    if node is None:
        raise error_at(top, "a properties file needs the key 'contracts'", expected="contracts: [my.contracts.yaml]")
    return as_list(node, "'contracts'", single=True).items


def _aliases(node: YNode | None, tree: Tree) -> dict[str, int]:
    aliases: dict[str, int] = {}
    if node is None:
        return aliases
    names = {n.name for n in tree.nodes}
    for key, value in as_map(node, "'nodes'"):
        if not _ALIAS.match(key.text) or key.text in names:
            why = "is the name of a node" if key.text in names else "is not a name"
            raise error_at(key, f"the alias '{key.text}' {why}", expected="a new name of letters, digits and '_'")
        aliases[key.text] = _node(tree, value)
    return aliases


def _node(tree: Tree, node: YNode) -> int:
    text = as_text(node, "a node")
    try:
        return resolve_node(tree, text)
    except CarveError as error:
        raise error_at(node, error.message, expected=error.expected, found=error.found,
                       choices=error.choices) from None


class _Reader:
    def __init__(self, tree: Tree, bound: BoundModel, aliases: dict[str, int]) -> None:
        self.tree = tree
        self.aliases = aliases
        self.world = bound.world
        statuses = tuple(STATUS_VALUES)
        self.scope = ExpressionScope.of(bound.world, PROPERTY_FUNCTIONS, extra_enums=statuses,
                                        extra_types={ROOT: ValueType.INT, TICK: ValueType.INT},
                                        labelled={ROOT: statuses, "status": statuses})

    def property(self, node: YNode) -> Property:
        spec = as_map(node, "a property")
        check_keys(spec, "a property", _PROPERTY_KEYS, ("name",))
        name_node = spec.get("name")
        assert name_node is not None
        name = as_text(name_node, "a property's name")
        kinds = [(key, value) for key, value in spec if key.text in _KINDS]
        if not kinds:
            raise error_at(spec, f"the property '{name}' says nothing to check", expected="one of the keys "
                           + ", ".join(_KINDS), found="keys " + ", ".join(spec.keys()))
        if len(kinds) > 1:
            raise error_at(kinds[1][0], f"the property '{name}' has two kinds, '{kinds[0][0].text}' and "
                           f"'{kinds[1][0].text}'", expected="one kind per property (write two properties)")
        key, body = kinds[0]
        kind = _KINDS[key.text]
        formula = trigger = response = None
        within: int | None = None
        if key.text in _FORMULA_KINDS:
            formula = self.formula(body, f"the {key.text} formula")
        elif kind is PropertyKind.RESPONSE:
            parts = as_map(body, "'response'")
            check_keys(parts, "'response'", ("whenever", "eventually", "within"), ("whenever", "eventually"))
            trigger = self.formula(_get(parts, "whenever"), "'whenever'")
            response = self.formula(_get(parts, "eventually"), "'eventually'")
            within = _within(parts, 0)
        elif kind is PropertyKind.PRECEDENCE:
            parts = as_map(body, "'precedence'")
            check_keys(parts, "'precedence'", ("no", "before"), ("no", "before"))
            trigger = self.formula(_get(parts, "no"), "'no'")
            response = self.formula(_get(parts, "before"), "'before'")
        elif kind is PropertyKind.TERMINATION:
            if isinstance(body, YMap):
                check_keys(body, "'termination'", ("within",))
                within = _within(body, 1)
            elif not as_bool(body, "'termination'"):
                raise error_at(body, "'termination: false' checks nothing", expected="true or {within: N}")
        elif not as_bool(body, f"'{key.text}'"):
            raise error_at(body, f"'{key.text}: false' checks nothing; carve adds its own {key.text} property "
                           "only to files that do not list one", expected="true")
        fairness = self.fairness(spec.get("fairness"), kind)
        return Property(name, kind, description_of(spec), formula, trigger, response, within, fairness,
                        spec.location)

    def formula(self, node: YNode, what: str) -> Expr:
        if not isinstance(node, YScalar) or node.is_null:
            raise error_at(node, f"{what} must be a formula", expected="a condition such as bottle_held || help_asked",
                           found=describe(node))
        written = node.located()
        text = ExprText.plain(written, written.location)
        expr = self.scope.condition(text, what)
        check_formula(expr, text, self.world, what)
        return self.resolve(expr, text)

    def resolve(self, expr: Expr, text: ExprText) -> Expr:
        """``expr`` with each observable's node argument replaced by its uid."""
        match expr:
            case Call(func=func, args=(Name(key=key, span=span),)) if func in OBSERVABLE_NAMES:
                uid = self.aliases.get(key)
                if uid is None:
                    try:
                        uid = resolve_node(self.tree, key)
                    except CarveError as error:
                        raise text.error(error.message, span[0], expected=error.expected, found=error.found,
                                         choices=[*(error.choices or ()), *self.aliases]) from None
                return replace(expr, args=(Name(str(uid), span),))
            case Call(args=args):
                return replace(expr, args=tuple(self.resolve(a, text) for a in args))
            case Unary(operand=operand):
                return replace(expr, operand=self.resolve(operand, text))
            case Binary(left=left, right=right) | Logical(left=left, right=right):
                return replace(expr, left=self.resolve(left, text), right=self.resolve(right, text))
            case Compare(operands=operands):
                return replace(expr, operands=tuple(self.resolve(o, text) for o in operands))
            case Ternary(condition=c, then=t, otherwise=o):
                return replace(expr, condition=self.resolve(c, text), then=self.resolve(t, text),
                               otherwise=self.resolve(o, text))
        return expr

    def fairness(self, node: YNode | None, kind: PropertyKind) -> tuple[Fairness, ...]:
        if node is None:
            return ()
        if kind not in _LIVENESS:
            raise error_at(node, f"fairness applies only to liveness properties, not to {kind.value}",
                           expected="fairness under eventually, response or termination")
        result = []
        for item in as_list(node, "'fairness'"):
            spec = as_map(item, "a fairness assumption")
            check_keys(spec, "a fairness assumption", _FAIRNESS_KINDS)
            if len(spec.entries) != 1:
                raise error_at(spec, "a fairness assumption has exactly one key",
                               expected="eventually_succeeds: LEAF or infinitely_often: FORMULA",
                               found="keys " + ", ".join(spec.keys()) if spec.entries else "no keys")
            key, value = spec.entries[0]
            if key.text == "infinitely_often":
                result.append(Fairness(key.text, None, self.formula(value, "'infinitely_often'"), spec.location))
                continue
            uid = self.aliases.get(as_text(value, "a leaf"))
            uid = uid if uid is not None else _node(self.tree, value)
            leaf = self.tree.node(uid)
            if leaf.children or not leaf.category.is_leaf:
                raise error_at(value, f"'{leaf.name}' is a {leaf.category.value} node, not a leaf",
                               expected="a leaf", found=leaf.name, choices=[n.name for n in self.tree.leaves])
            result.append(Fairness(key.text, str(uid), None, spec.location))
        return tuple(result)


def _get(parts: YMap, key: str) -> YNode:
    node = parts.get(key)
    assert node is not None  # check_keys required it
    return node


def _within(parts: YMap, minimum: int) -> int | None:
    node = parts.get("within")
    return as_int(node, "'within'", minimum=minimum) if node is not None else None

