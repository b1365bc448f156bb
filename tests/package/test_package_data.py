"""What an installed carve reads at run time ships inside the package, under a
distribution name of its own."""

from __future__ import annotations

import fnmatch
import tomllib
from pathlib import Path

import pytest

import carve
from carve.cli import main
from carve.sim.scene import DEFAULT_SCENE

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = Path(carve.__file__).parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _shipped(relative: str) -> bool:
    patterns = PYPROJECT["tool"]["setuptools"]["package-data"]["carve"]
    return any(fnmatch.fnmatch(relative, pattern) or fnmatch.fnmatch(relative, pattern.removeprefix("**/"))
               for pattern in patterns)


def test_every_file_in_the_package_that_is_not_python_is_package_data() -> None:
    data = [path.relative_to(PACKAGE).as_posix() for path in PACKAGE.rglob("*")
            if path.is_file() and path.suffix not in (".py", ".pyc")]
    assert "sim/kitchen.xml" in data and "skills/bt_request.thrift" in data
    assert [name for name in data if not _shipped(name)] == []


def test_the_default_scene_is_in_the_package_and_the_same_as_the_repository_s_example() -> None:
    # sim/kitchen.xml is the user-facing copy; the package's is what carve run loads
    assert DEFAULT_SCENE.is_relative_to(PACKAGE)
    assert DEFAULT_SCENE.read_bytes() == (ROOT / "sim/kitchen.xml").read_bytes(), \
        "sim/kitchen.xml and carve/sim/kitchen.xml differ: change both"


def test_the_distribution_is_not_pypi_s_unrelated_carve() -> None:
    assert PYPROJECT["project"]["name"] == carve.DISTRIBUTION != "carve"
    assert PYPROJECT["project"]["scripts"] == {"carve": "carve.cli:main"}
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "carve.__version__"}


def test_version_prints_carve_s_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith(f"carve {carve.__version__}")
