"""Properties over random syntax trees: printing round-trips, compiling agrees with walking."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from carve.model.expr import (Assign, Binary, BoolLiteral, Call, Compare, Expr, FloatLiteral, IntLiteral, Logical,
                              MappingEnvironment, Name, ScriptError, StringLiteral, Ternary, Unary, Value,
                              compile_expression, evaluate, parse_script, to_source)

KEYS = ("a", "b", "c", "missing")
ENUMS = {"RED": 1, "BLUE": 3}

names = st.from_regex(r"[A-Za-z_@][A-Za-z0-9_]{0,6}", fullmatch=True).filter(lambda n: n not in ("true", "false"))
texts = st.text(st.characters(blacklist_characters="'", blacklist_categories=("Cs",)), max_size=4)
literals = st.one_of(
    st.builds(BoolLiteral, st.booleans()),
    st.builds(IntLiteral, st.integers(0, 9) | st.integers(0, 2 ** 63 - 1)),
    st.builds(FloatLiteral, (st.floats(0, 10) | st.floats(0, 1e300)).map(abs)),
    st.builds(StringLiteral, texts),
)


def trees(leaves: st.SearchStrategy[Expr]) -> st.SearchStrategy[Expr]:
    def extend(inner: st.SearchStrategy[Expr]) -> st.SearchStrategy[Expr]:
        return st.one_of(
            st.builds(Unary, st.sampled_from(["-", "~", "!"]), inner),
            st.builds(Binary, st.sampled_from(["+", "-", "*", "/", "..", "&", "|", "^"]), inner, inner),
            st.builds(Logical, st.sampled_from(["&&", "||"]), inner, inner),
            st.integers(1, 3).flatmap(lambda n: st.builds(
                Compare, st.tuples(*[st.sampled_from(["==", "!=", "<", ">", "<=", ">="])] * n),
                st.tuples(*[inner] * (n + 1)))),
            st.builds(Ternary, inner, inner, inner),
            st.builds(Assign, st.sampled_from([":=", "=", "+=", "-=", "*=", "/="]),
                      st.builds(Name, st.sampled_from(KEYS)), inner),
            st.builds(Call, st.just("abs"), st.tuples(inner)),
            st.builds(Call, st.sampled_from(["min", "max"]), st.lists(inner, min_size=2, max_size=3).map(tuple)),
        )
    return st.recursive(leaves, extend, max_leaves=12)


any_trees = trees(st.one_of(literals, st.builds(Name, names)))
board_trees = trees(st.one_of(literals, st.builds(Name, st.sampled_from(KEYS + tuple(ENUMS)))))
values = st.one_of(st.booleans(), st.integers(-5, 5), st.floats(-3, 3), st.sampled_from(["", "x", "3", "true"]))
boards = st.dictionaries(st.sampled_from(KEYS[:-1]), values)


@settings(max_examples=400)
@given(any_trees)
def test_printed_trees_parse_back_to_the_same_tree(tree: Expr) -> None:
    assert parse_script(to_source(tree), allow_calls=True).statements == (tree,)


def _outcome(run: object, board: dict[str, Value]) -> tuple[object, dict[str, Value]]:
    env = MappingEnvironment(dict(board), enums=ENUMS)
    try:
        value: object = run(env)  # type: ignore[operator]
    except ScriptError as error:
        value = ("error", error.message)
    if isinstance(value, float) and math.isnan(value):
        value = "nan"
    return (type(value), value), dict(env.values)


@settings(max_examples=400)
@given(board_trees, boards)
def test_compiled_and_walked_evaluation_agree(tree: Expr, board: dict[str, Value]) -> None:
    walked = _outcome(lambda env: evaluate(tree, env), board)
    assert _outcome(compile_expression(tree), board) == walked
    assert _outcome(compile_expression(tree, enums=ENUMS), board) == walked
