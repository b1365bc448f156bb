"""carve's one expression language: BT.CPP 4.10's script language plus function calls.

BT.CPP scripts appear in ``Script code``, ``ScriptCondition``, ``Precondition if`` and
the ``_skipIf _successIf _failureIf _while _onSuccess _onFailure _post _onHalted``
attributes. The same syntax, with calls (``min max abs`` and registered functions)
and without assignments, serves contract guards and property formulas.

Facts established from BT.CPP's sources (``script_tokenizer.cpp``,
``script_parser.cpp``, ``operators.hpp``, ``safe_any.hpp``, ``convert_impl.hpp``):

- Precedence, loosest first: assignment; ``?:``; ``||``; ``&&``; comparisons
  (chained); ``| ^``; ``&``; ``+ - ..``; ``* /``; prefix ``- ~ !``. ``&&`` binds
  tighter than ``||`` (they shared one level before 4.9). See :mod:`.parser`.
- ``:=`` creates a missing entry; ``=`` and ``+= -= *= /=`` fail on a missing entry.
  An entry keeps its type: ``x += 1`` on an int entry stays int, ``x += 0.5`` fails.
- Arithmetic always yields a double; an integer exists only as a literal or an entry.
  ``&&``/``||`` evaluate both sides. Comparisons of text with numbers convert the text.
  See :mod:`.operators` and :mod:`.values`.
- A name is looked up in the enum table before the blackboard; enum values are doubles.

Entry points: :func:`parse_script`, :func:`parse_expression`, :func:`compile_program`,
:func:`compile_expression`, :func:`compile_condition`, :func:`evaluate`,
:func:`infer_type`, :func:`to_source`.
"""

from carve.model.expr.ast import (Assign, Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical,
                                  Name, Program, StringLiteral, Ternary, Unary)
from carve.model.expr.compile import Compiled, compile_condition, compile_expression, compile_program
from carve.model.expr.environment import Environment, MappingEnvironment
from carve.model.expr.errors import ScriptError, Source
from carve.model.expr.evaluate import evaluate
from carve.model.expr.functions import BUILTIN_FUNCTIONS, FunctionRegistry, FunctionSpec, TypeMismatch, common_type
from carve.model.expr.parser import parse_expression, parse_script
from carve.model.expr.printer import to_source
from carve.model.expr.types import infer_type
from carve.model.expr.values import Value, ValueType, convert_assigned, to_bool

__all__ = [
    "Assign", "Binary", "BoolLiteral", "Call", "Compare", "Expr", "FloatLiteral", "IntLiteral", "Logical", "Name",
    "Program", "StringLiteral", "Ternary", "Unary",
    "Compiled", "compile_condition", "compile_expression", "compile_program",
    "Environment", "MappingEnvironment",
    "ScriptError", "Source",
    "evaluate",
    "BUILTIN_FUNCTIONS", "FunctionRegistry", "FunctionSpec", "TypeMismatch", "common_type",
    "parse_expression", "parse_script",
    "to_source",
    "infer_type",
    "Value", "ValueType", "convert_assigned", "to_bool",
]
