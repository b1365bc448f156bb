"""carve installed from its wheel, in a fresh virtual environment, runs the README's main
job from a directory that is not the checkout: every file it reads is package data."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest

import carve

pytestmark = [pytest.mark.slow, pytest.mark.wheel]

ROOT = Path(__file__).resolve().parents[2]
#: What the build reads: a copy of them is built, so nothing is written into the checkout.
BUILT_FROM = ("pyproject.toml", "README.md", "carve")
#: The seed mission, as a user who has only the wheel keeps it: tree, world, skills, properties.
MISSION = ("trees/fetch_bottle.xml", "trees/fetch_bottle.ini", "trees/fetch_bottle.skills.yaml",
           "properties/fetch_bottle.yaml", "properties/fetch_bottle.contracts.yaml")
TIMEOUT_S = 300


@dataclass(frozen=True)
class Installed:
    wheel: Path
    bin: Path  # the fresh environment's scripts
    work: Path  # a directory with the mission's files and nothing else

    def run(self, *args: str) -> subprocess.CompletedProcess[str]:
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
        env["PATH"] = f"{self.bin}{os.pathsep}{env.get('PATH', '')}"
        return subprocess.run([str(self.bin / args[0]), *args[1:]], cwd=self.work, env=env, capture_output=True,
                              text=True, timeout=TIMEOUT_S)


def _build_wheel(base: Path) -> Path:
    source = base / "source"
    source.mkdir()
    for name in BUILT_FROM:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy(ROOT / name, source / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "--quiet", "-w", str(base / "dist")],
                   check=True, capture_output=True, timeout=TIMEOUT_S)
    return next((base / "dist").glob("carve_bt-*.whl"))


def _fresh_environment(base: Path, wheel: Path) -> Path:
    """A new venv with the wheel installed; its dependencies (MuJoCo, Z3...) are this
    environment's, seen through a .pth line after the venv's own site-packages, whose
    carve therefore comes first (and this environment's .pth files, the editable
    install's among them, are not run)."""
    target = base / "venv"
    venv.create(target, with_pip=False)
    python = target / ("Scripts" if os.name == "nt" else "bin") / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    paths = dict.fromkeys((sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]))
    (site / "carve_test_dependencies.pth").write_text("".join(f"{path}\n" for path in paths))
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--quiet",
                    str(wheel)], check=True, capture_output=True, timeout=TIMEOUT_S)
    return python.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    base = tmp_path_factory.mktemp("wheel")
    wheel = _build_wheel(base)
    scripts = _fresh_environment(base, wheel)
    work = base / "elsewhere"
    for name in MISSION:
        (work / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, work / name)
    return Installed(wheel, scripts, work)


def test_the_wheel_carries_the_data_files_carve_reads_at_run_time(installed: Installed) -> None:
    names = set(zipfile.ZipFile(installed.wheel).namelist())
    assert {"carve/sim/kitchen.xml", "carve/skills/contracts/seed.yaml", "carve/skills/bt_request.thrift",
            "carve/skills/seed/robot.thrift", "carve/skills/seed/skills.yaml", "carve/py.typed"} <= names
    assert not any(name.startswith(("sim/", "trees/", "properties/", "tests/")) for name in names)


def test_the_installed_carve_is_the_wheel_s_not_the_checkout_s(installed: Installed) -> None:
    found = installed.run("python", "-c", "import carve; print(carve.__file__)")
    assert found.returncode == 0, found.stderr
    location = Path(found.stdout.strip())
    assert location.is_relative_to(installed.bin.parent) and not location.is_relative_to(ROOT)


def test_version_comes_from_the_installed_metadata(installed: Installed) -> None:
    shown = installed.run("carve", "--version")
    assert (shown.returncode, shown.stdout.strip()) == (0, f"carve {carve.__version__}")


def test_a_wheel_installed_elsewhere_verifies_the_mission(installed: Installed) -> None:
    verified = installed.run("carve", "verify", "trees/fetch_bottle.xml", "properties/fetch_bottle.yaml")
    assert verified.returncode == 0, verified.stdout + verified.stderr
    assert "PROVED     gripper_and_flag_agree" in verified.stdout
    assert "REACHABLE  mission_can_succeed at tick 3" in verified.stdout


def test_a_wheel_installed_elsewhere_runs_the_mission_on_the_kinematic_robot(installed: Installed) -> None:
    ran = installed.run("carve", "run", "trees/fetch_bottle.xml", "--robot", "kinematic", "--quiet")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "SUCCESS after 10 ticks" in ran.stdout and "0 violated" in ran.stdout


@pytest.mark.mujoco
def test_a_wheel_installed_elsewhere_runs_the_mission_on_the_mujoco_robot(installed: Installed) -> None:
    ran = installed.run("carve", "run", "trees/fetch_bottle.xml", "--quiet")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "SUCCESS after 24 ticks" in ran.stdout and "0 violated" in ran.stdout


def test_a_wheel_installed_elsewhere_runs_the_mission_with_remote_skills(installed: Installed) -> None:
    # the skill servers are processes of their own, speaking the Thrift IDL the package ships
    ran = installed.run("carve", "run", "trees/fetch_bottle.xml", "--robot", "kinematic", "--skills", "remote",
                        "--quiet")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "SUCCESS after 10 ticks" in ran.stdout
