"""Tokens of the BT.CPP script language, scanned as BT.CPP 4.10's tokenizer does.

- Whitespace is space, tab, newline and carriage return; there are no comments.
- Strings are single-quoted with no escapes; an unterminated string is an error.
  ``"`` is not a quote character in BT.CPP (it is an invalid token).
- Numbers start with a digit (the sign is a separate ``-`` token): decimal integers,
  hexadecimal ``0x1F``, reals with a fraction and/or exponent (``3.14``, ``3e2``).
  ``65..`` is the integer 65 followed by ``..``; ``65.``, ``3e``, ``3foo`` and ``0x`` are
  malformed.
- Identifiers are ASCII: a letter, ``_`` or ``@`` first, then letters, digits, ``_``
  (``@`` only in front). ``true`` and ``false`` are boolean literals.
- Two-character operators are matched before one-character ones.

A bad character does not stop scanning: like BT.CPP, the parser reports it when it
reaches that token, so errors come in source order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

TokenKind = Literal["int", "real", "string", "bool", "name", "op", "error", "end"]

TWO_CHAR_OPS = frozenset({"..", "&&", "||", "==", "!=", "<=", ">=", ":=", "+=", "-=", "*=", "/="})
ONE_CHAR_OPS = frozenset("+-*/&|^~!<>=?:(),;")

_DIGITS = frozenset("0123456789")
_HEX = frozenset("0123456789abcdefABCDEF")
_ALPHA = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ")
_IDENT_START = _ALPHA | {"_", "@"}
_IDENT = _ALPHA | _DIGITS | {"_"}
_SPACE = frozenset(" \t\n\r")


@dataclass(frozen=True, slots=True)
class Token:
    """``text`` is the token as written (a string's content without quotes); for an
    ``error`` token it is the message."""

    kind: TokenKind
    text: str
    start: int
    end: int


def _skip_garbage(text: str, i: int) -> int:
    while i < len(text) and (text[i] in _IDENT or text[i] == "."):
        i += 1
    return i


def _number(text: str, start: int) -> Token:
    n, i = len(text), start
    if text.startswith(("0x", "0X"), start):
        i += 2
        bad = i >= n or text[i] not in _HEX
        while i < n and text[i] in _HEX:
            i += 1
        if i < n and (text[i] == "." or text[i] in _IDENT):
            bad, i = True, _skip_garbage(text, i)
        return _finish(text, start, i, "int", bad)
    real = bad = False
    while i < n and text[i] in _DIGITS:
        i += 1
    if i < n and text[i] == "." and not text.startswith("..", i):
        if i + 1 < n and text[i + 1] in _DIGITS:
            real, i = True, i + 1
            while i < n and text[i] in _DIGITS:
                i += 1
        else:
            bad, i = True, _skip_garbage(text, i + 1)
    if not bad and i < n and text[i] in "eE":
        real, i = True, i + 1
        if i < n and text[i] in "+-":
            i += 1
        bad = i >= n or text[i] not in _DIGITS
        while i < n and text[i] in _DIGITS:
            i += 1
    if not bad and i < n and text[i] in _IDENT_START:
        bad = True
        while i < n and text[i] in _IDENT:
            i += 1
    return _finish(text, start, i, "real" if real else "int", bad)


def _finish(text: str, start: int, end: int, kind: TokenKind, bad: bool) -> Token:
    if bad:
        return Token("error", f"malformed number '{text[start:end]}'", start, end)
    return Token(kind, text[start:end], start, end)


def tokenize(text: str) -> list[Token]:
    """All tokens of ``text``, ending with an ``end`` token at ``len(text)``."""
    tokens: list[Token] = []
    n, i = len(text), 0
    while i < n:
        c = text[i]
        if c in _SPACE:
            i += 1
        elif c == "'":
            close = text.find("'", i + 1)
            if close < 0:
                tokens.append(Token("error", "unterminated string (missing closing ')", i, n))
                i = n
            else:
                tokens.append(Token("string", text[i + 1:close], i, close + 1))
                i = close + 1
        elif c in _DIGITS:
            token = _number(text, i)
            tokens.append(token)
            i = token.end
        elif c in _IDENT_START:
            j = i + 1
            while j < n and text[j] in _IDENT:
                j += 1
            word = text[i:j]
            tokens.append(Token("bool" if word in ("true", "false") else "name", word, i, j))
            i = j
        elif text[i:i + 2] in TWO_CHAR_OPS:
            tokens.append(Token("op", text[i:i + 2], i, i + 2))
            i += 2
        elif c in ONE_CHAR_OPS:
            tokens.append(Token("op", c, i, i + 1))
            i += 1
        else:
            message = ("BT.CPP strings use single quotes, not '\"'" if c == '"'
                       else f"invalid character {c!r} in a script")
            tokens.append(Token("error", message, i, i + 1))
            i += 1
    tokens.append(Token("end", "", n, n))
    return tokens
