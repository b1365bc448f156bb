"""A Pratt parser with the binding powers of BT.CPP 4.10's ``ScriptParser``.

Precedence, loosest first (all binary operators are left-associative):

====  ==========================  =========================================
 bp   operators                   notes
====  ==========================  =========================================
  2   ``:= = += -= *= /=``         right side is a full expression; the left
                                  side must be a name (BT.CPP: error at run)
  4   ``?:``                       then-branch is a full expression; the
                                  else-branch binds at 4, so ``?:`` nests right
  6   ``||``
  8   ``&&``                       binds tighter than ``||``
 10   ``== != < > <= >=``          one chain: ``a < b < c``
 12   ``| ^``
 14   ``&``
 16   ``+ - ..``                   ``..`` shares the level of ``+``
 18   ``* /``
 20   prefix ``- ~ !``             operand is an atom or another prefix
====  ==========================  =========================================

Parentheses nest at most 256 deep. A script is a list of expressions; ``;`` between
them is optional and may repeat (``a:=1;;b:=2;``, even ``a:=1 b:=2``), but a script
may not start with ``;`` nor be empty.

carve is stricter than BT.CPP in three ways, each rejecting scripts that can only fail
or misbehave in BT.CPP: an assignment to a non-name is a parse error (BT.CPP fails
when it runs), an integer literal beyond 64 bits is an error (BT.CPP silently reads
0), and ``name(`` is an error unless calls are allowed (BT.CPP 4.9 reads ``f(x)`` as
the two statements ``f`` and ``(x)``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Iterable, cast

from carve.errors import SourceLocation
from carve.model.expr.ast import (AssignOp, Assign, Binary, BinaryOp, BoolLiteral, Call, Compare, CompareOp, Expr,
                                  FloatLiteral, IntLiteral, Logical, LogicalOp, Name, Program, StringLiteral, Ternary,
                                  Unary, UnaryOp)
from carve.model.expr.errors import SCRIPT_START, ScriptError, Source
from carve.model.expr.functions import BUILTIN_FUNCTIONS, FunctionRegistry
from carve.model.expr.lexer import Token, tokenize

ASSIGN_OPS = frozenset({":=", "=", "+=", "-=", "*=", "/="})
COMPARE_OPS = frozenset({"==", "!=", "<", ">", "<=", ">="})
BINDING_POWER = {
    **dict.fromkeys(ASSIGN_OPS, 2), "?": 4, "||": 6, "&&": 8, **dict.fromkeys(COMPARE_OPS, 10),
    "|": 12, "^": 12, "&": 14, "+": 16, "-": 16, "..": 16, "*": 18, "/": 18,
}
PREFIX_BP = 20
TERNARY_BP = 4
COMPARE_BP = 10
MAX_NESTING = 256
_INT64_MAX = 2 ** 63 - 1


class _Parser:
    def __init__(self, source: Source, *, allow_calls: bool, allow_assign: bool, functions: FunctionRegistry,
                 end_name: str) -> None:
        self.source = source
        self.tokens = tokenize(source.text)
        self.pos = 0
        self.depth = 0
        self.allow_calls = allow_calls
        self.allow_assign = allow_assign
        self.functions = functions
        self.end_name = end_name

    # --- tokens --------------------------------------------------------------------

    def peek(self) -> Token:
        return self.tokens[self.pos]

    def advance(self) -> Token:
        token = self.tokens[self.pos]
        if token.kind != "end":
            self.pos += 1
        return token

    def at(self, op: str) -> bool:
        token = self.tokens[self.pos]
        return token.kind == "op" and token.text == op

    def describe(self, token: Token) -> str:
        if token.kind == "end":
            return self.end_name
        if token.kind == "string":
            return f"the text '{token.text}'"
        return f"'{token.text}'"

    def fail(self, message: str, offset: int, *, found: str | None = None,
             choices: Iterable[str] | None = None) -> ScriptError:
        return self.source.error(message, offset, found=found, choices=choices)

    def unexpected(self, expected: str, token: Token) -> ScriptError:
        if token.kind == "error":
            return self.fail(token.text, token.start)
        return self.fail(f"expected {expected}, found {self.describe(token)}", token.start)

    def expect(self, op: str, expected: str) -> Token:
        if not self.at(op):
            raise self.unexpected(expected, self.peek())
        return self.advance()

    # --- grammar -------------------------------------------------------------------

    def script(self) -> tuple[Expr, ...]:
        statements: list[Expr] = []
        while self.peek().kind != "end":
            statements.append(self.expression(0))
            while self.at(";"):
                self.advance()
        if not statements:
            raise self.fail("empty script (BT.CPP rejects a script without statements)", 0)
        return tuple(statements)

    def single(self) -> Expr:
        expr = self.expression(0)
        if self.peek().kind != "end":
            raise self.unexpected("the end of the expression", self.peek())
        return expr

    def expression(self, min_bp: int) -> Expr:
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self.fail(f"expression nested too deeply (BT.CPP's limit is {MAX_NESTING})", self.peek().start)
        left = self.prefix()
        while True:
            token = self.peek()
            bp = BINDING_POWER.get(token.text, -1) if token.kind == "op" else -1
            if bp < min_bp:
                break
            if token.text in ASSIGN_OPS:
                left = self.assignment(left)
                break
            if token.text == "?":
                left = self.ternary(left)
                break
            if token.text in COMPARE_OPS:
                left = self.chain(left)
                continue
            self.advance()
            right = self.expression(bp + 1)
            span = (left.span[0], right.span[1])
            if token.text in ("&&", "||"):
                left = Logical(cast(LogicalOp, token.text), left, right, span)
            else:
                left = Binary(cast(BinaryOp, token.text), left, right, span)
        self.depth -= 1
        return left

    def prefix(self) -> Expr:
        token = self.advance()
        kind, text, start, end = token.kind, token.text, token.start, token.end
        if kind == "op" and text in ("-", "~", "!"):
            operand = self.expression(PREFIX_BP)
            return Unary(cast(UnaryOp, text), operand, (start, operand.span[1]))
        if kind == "op" and text == "(":
            inner = self.expression(0)
            close = self.expect(")", "')'")
            return replace(inner, span=(start, close.end))
        if kind == "bool":
            return BoolLiteral(text == "true", (start, end))
        if kind == "int":
            value = int(text[2:], 16) if text[:2] in ("0x", "0X") else int(text)
            if value > _INT64_MAX:
                raise self.fail(f"the integer {text} does not fit in 64 bits", start)
            return IntLiteral(value, (start, end))
        if kind == "real":
            value_f = float(text)
            if value_f == float("inf"):
                raise self.fail(f"the number {text} is too large for a double", start)
            return FloatLiteral(value_f, (start, end))
        if kind == "string":
            return StringLiteral(text, (start, end))
        if kind == "name":
            if self.at("("):
                return self.call(token)
            return Name(text, (start, end))
        raise self.unexpected("an expression", token)

    def call(self, name: Token) -> Call:
        if not self.allow_calls:
            raise self.fail("function calls are not part of BT.CPP scripts", name.start)
        spec = self.functions.get(name.text)
        if spec is None:
            raise self.fail(f"unknown function '{name.text}'", name.start, found=name.text,
                            choices=tuple(self.functions))
        self.advance()
        args: list[Expr] = []
        if not self.at(")"):
            args.append(self.expression(0))
            while self.at(","):
                self.advance()
                args.append(self.expression(0))
        close = self.expect(")", f"',' or ')' in the arguments of '{name.text}'")
        if not spec.accepts(len(args)):
            raise self.fail(f"function '{name.text}' takes {spec.arity()}, found {len(args)}", name.start)
        if spec.symbolic:
            for arg in args:
                if not isinstance(arg, Name):
                    raise self.fail(f"the arguments of '{name.text}' must be names", arg.span[0])
        return Call(name.text, tuple(args), spec.symbolic, (name.start, close.end))

    def assignment(self, target: Expr) -> Assign:
        token = self.advance()
        if not self.allow_assign:
            raise self.fail(f"assignment '{token.text}' is not allowed in an expression", token.start)
        if not isinstance(target, Name):
            raise self.fail(f"the left side of '{token.text}' must be a blackboard entry name", target.span[0])
        value = self.expression(0)
        return Assign(cast(AssignOp, token.text), target, value, (target.span[0], value.span[1]))

    def ternary(self, condition: Expr) -> Ternary:
        self.advance()
        then = self.expression(0)
        self.expect(":", "':' of the '?:' operator")
        otherwise = self.expression(TERNARY_BP)
        return Ternary(condition, then, otherwise, (condition.span[0], otherwise.span[1]))

    def chain(self, first: Expr) -> Compare:
        ops: list[CompareOp] = []
        operands = [first]
        while self.peek().kind == "op" and self.peek().text in COMPARE_OPS:
            ops.append(cast(CompareOp, self.advance().text))
            operands.append(self.expression(COMPARE_BP + 1))
        return Compare(tuple(ops), tuple(operands), (first.span[0], operands[-1].span[1]))


def parse_script(text: str, location: SourceLocation = SCRIPT_START, *, allow_calls: bool = False,
                 functions: FunctionRegistry = BUILTIN_FUNCTIONS) -> Program:
    """Parse a BT.CPP script (``Script code``, ``ScriptCondition``, ``_skipIf``...).

    ``location`` is where ``text`` starts; errors point into the text from there.
    """
    parser = _Parser(Source(text, location), allow_calls=allow_calls, allow_assign=True, functions=functions,
                     end_name="end of script")
    return Program(text, parser.script(), location)


def parse_expression(text: str, location: SourceLocation = SCRIPT_START, allow_calls: bool = True, *,
                     functions: FunctionRegistry = BUILTIN_FUNCTIONS) -> Expr:
    """Parse one expression without assignments (a guard or a property formula)."""
    parser = _Parser(Source(text, location), allow_calls=allow_calls, allow_assign=False, functions=functions,
                     end_name="end of expression")
    return parser.single()
