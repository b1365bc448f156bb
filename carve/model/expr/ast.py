"""Immutable syntax trees of scripts and expressions.

Every node carries ``span``, the offsets of its text in the source; spans are left out
of equality so that trees compare by meaning. Parentheses leave no node of their own
(as in BT.CPP), they only widen the span of what they enclose.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Union

from carve.errors import SourceLocation
from carve.model.expr.errors import SCRIPT_START, Source, Span

UnaryOp = Literal["-", "~", "!"]
BinaryOp = Literal["+", "-", "*", "/", "..", "&", "|", "^"]
LogicalOp = Literal["&&", "||"]
CompareOp = Literal["==", "!=", "<", ">", "<=", ">="]
AssignOp = Literal[":=", "=", "+=", "-=", "*=", "/="]

NO_SPAN: Span = (0, 0)


def _span() -> Span:
    return field(default=NO_SPAN, compare=False)


@dataclass(frozen=True, slots=True)
class BoolLiteral:
    value: bool
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class IntLiteral:
    value: int
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class FloatLiteral:
    value: float
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class StringLiteral:
    value: str
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Name:
    """An identifier: an enum name or a blackboard key (``@key`` = root blackboard)."""

    key: str
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Unary:
    op: UnaryOp
    operand: Expr
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Binary:
    """Arithmetic, concatenation (``..``) and bitwise operators."""

    op: BinaryOp
    left: Expr
    right: Expr
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Logical:
    op: LogicalOp
    left: Expr
    right: Expr
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Compare:
    """A comparison chain: ``a < b <= c`` means ``a < b`` and ``b <= c``."""

    ops: tuple[CompareOp, ...]
    operands: tuple[Expr, ...]
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Ternary:
    condition: Expr
    then: Expr
    otherwise: Expr
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Assign:
    op: AssignOp
    target: Name
    value: Expr
    span: Span = _span()


@dataclass(frozen=True, slots=True)
class Call:
    """A carve extension. With ``symbolic`` the arguments are bare names passed as text
    (e.g. tree node names), not blackboard reads."""

    func: str
    args: tuple[Expr, ...]
    symbolic: bool = False
    span: Span = _span()


Expr = Union[BoolLiteral, IntLiteral, FloatLiteral, StringLiteral, Name, Unary, Binary, Logical, Compare,
             Ternary, Assign, Call]


def children(node: Expr) -> tuple[Expr, ...]:
    """The direct sub-expressions of ``node``, in evaluation order."""
    match node:
        case Unary(operand=operand):
            return (operand,)
        case Binary(left=left, right=right) | Logical(left=left, right=right):
            return (left, right)
        case Compare(operands=operands):
            return operands
        case Ternary(condition=c, then=t, otherwise=o):
            return (c, t, o)
        case Assign(target=target, value=value):
            return (target, value)
        case Call(args=args, symbolic=False):
            return args
        case _:
            return ()


def _collect(node: Expr, reads: set[str], writes: set[str]) -> None:
    if isinstance(node, Assign):
        writes.add(node.target.key)
        if node.op not in (":=", "="):
            reads.add(node.target.key)
        _collect(node.value, reads, writes)
        return
    if isinstance(node, Name):
        reads.add(node.key)
    for child in children(node):
        _collect(child, reads, writes)


@dataclass(frozen=True, slots=True)
class Program:
    """A parsed script: statements run in order; the value is the last one's.

    ``reads`` holds every key used as a value (enum names included, since which names
    are enums is known only to the environment); ``writes`` every assigned key.
    """

    text: str
    statements: tuple[Expr, ...]
    location: SourceLocation = SCRIPT_START
    reads: frozenset[str] = field(init=False, compare=False)
    writes: frozenset[str] = field(init=False, compare=False)

    def __post_init__(self) -> None:
        reads: set[str] = set()
        writes: set[str] = set()
        for statement in self.statements:
            _collect(statement, reads, writes)
        object.__setattr__(self, "reads", frozenset(reads))
        object.__setattr__(self, "writes", frozenset(writes))

    @property
    def source(self) -> Source:
        return Source(self.text, self.location)
