"""Every example of docs/api.md runs, and prints what the page says it prints.

The page's ```python blocks are doctest sessions: they run in order in one namespace, in
a temporary directory holding a copy of the repository's trees/ and properties/. Every
line outside the blocks is blanked, so a failure names the line of docs/api.md.
"""

from __future__ import annotations

import doctest
import re
import shutil
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[2]
PAGE = REPOSITORY / "docs" / "api.md"
_FENCE = re.compile(r"^```(\w*)\s*$")


def python_blocks(text: str) -> str:
    """``text`` with everything but the contents of its ```python blocks blanked, line for line."""
    kept, inside = [], False
    for line in text.splitlines():
        fence = _FENCE.match(line)
        if fence is not None:
            inside = not inside and fence.group(1) == "python"
            kept.append("")
        else:
            kept.append(line if inside else "")
    return "\n".join(kept) + "\n"


def test_the_page_has_python_examples() -> None:
    examples = doctest.DocTestParser().get_examples(python_blocks(PAGE.read_text()))
    assert len(examples) > 40


def test_every_example_of_the_api_page_prints_what_the_page_shows(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    for directory in ("trees", "properties"):
        shutil.copytree(REPOSITORY / directory, tmp_path / directory)
    monkeypatch.chdir(tmp_path)
    test = doctest.DocTestParser().get_doctest(python_blocks(PAGE.read_text()), {}, "docs/api.md", str(PAGE), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    report: list[str] = []
    runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)
    assert runner.tries == len(test.examples) > 40
