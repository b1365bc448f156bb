"""IfThenElse, WhileDoElse, Switch, TryCatch."""

from tests.runtime.trees import trace


def test_if_then_else_resumes_the_chosen_branch_without_rechecking_the_condition() -> None:
    body = '<IfThenElse><C name="cond"/><A name="then"/><A name="else"/></IfThenElse>'
    assert trace(body, "cond: S\nthen: R, S", 2) == [
        "1 RUNNING cond:S then:R",
        "2 SUCCESS then:S",
    ]


def test_if_then_else_with_two_children_fails_when_the_condition_fails() -> None:
    body = '<IfThenElse><C name="cond"/><A name="then"/></IfThenElse>'
    assert trace(body, "cond: F", 1) == ["1 FAILURE cond:F"]


def test_while_do_else_halts_the_do_branch_when_the_condition_turns_false() -> None:
    body = '<WhileDoElse><C name="cond"/><A name="do"/><A name="else"/></WhileDoElse>'
    assert trace(body, "cond: S, F\ndo: R\nelse: S", 2) == [
        "1 RUNNING cond:S do:R",
        "2 SUCCESS cond:F do:H else:S",
    ]


def test_switch_halts_the_running_case_when_the_variable_changes() -> None:
    body = ('<Switch2 variable="{mode}" case_1="go" case_2="stop">'
            '<A name="go"/><A name="stop"/><A name="other"/></Switch2>')
    script = "@set 1 mode = str:go\n@set 2 mode = str:stop\ngo: R\nstop: S"
    assert trace(body, script, 2) == ["1 RUNNING go:R", "2 SUCCESS go:H stop:S"]


def test_switch_compares_numbers_when_the_text_differs() -> None:
    body = '<Switch2 variable="{n}" case_1="1" case_2="2.0"><A name="one"/><A name="two"/><A name="other"/></Switch2>'
    assert trace(body, "@set 1 n = int:2", 1) == ["1 SUCCESS two:S"]


def test_switch_falls_to_the_default_child_when_no_case_matches() -> None:
    body = '<Switch2 variable="{n}" case_1="a" case_2="b"><A name="a"/><A name="b"/><A name="other"/></Switch2>'
    assert trace(body, "@set 1 n = str:z", 1) == ["1 SUCCESS other:S"]


def test_try_catch_ticks_the_catch_child_and_fails_whatever_it_returns() -> None:
    body = '<TryCatch><A name="t1"/><A name="t2"/><A name="catch"/></TryCatch>'
    assert trace(body, "t2: F\ncatch: R, S\ndefault: S", 2) == [
        "1 RUNNING t1:S t2:F catch:R",
        "2 FAILURE catch:S",
    ]


def test_try_catch_succeeds_when_the_try_children_succeed() -> None:
    body = '<TryCatch><A name="t1"/><A name="catch"/></TryCatch>'
    assert trace(body, "default: S", 1) == ["1 SUCCESS t1:S"]
