"""vsredund as a package: its data files are package data found through importlib.resources, the golden
files come from the checkout only, every imported distribution is declared, `python -m vsredund` and
`vsredund --version` work. (Installing the wheel into a fresh venv is tests/test_install.py.)"""

from __future__ import annotations

import ast
import importlib.metadata
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import vsredund
from vsredund import check as chk
from vsredund import resources
from vsredund.check import golden
from vsredund.cli import main
from vsredund.config import resolve_scenario, scenario_paths, scenarios_dir
from vsredund.errors import ModelError
from vsredund.robot.description import load_description

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "src" / "vsredund" / "data"


def test_bundled_scenarios_and_models_are_the_package_data():
    assert scenarios_dir() == DATA / "scenarios"
    assert set(scenario_paths()) == {p.stem for p in (DATA / "scenarios").glob("*.toml")}
    assert resolve_scenario("paper-case2b") == DATA / "scenarios" / "paper-case2b.toml"
    assert resources.models_dir() == DATA / "models"
    assert resources.available_robots() == ["panda", "ur5", "xarm7"]
    assert load_description("ur5").scene_path == DATA / "models" / "ur5" / "scene.xml"
    assert load_description("xarm7").scene_path == DATA / "models" / "scene.xml"  # no scene.xml: the shared one


def test_unknown_robot_names_the_bundled_ones():
    with pytest.raises(ModelError, match=r"unknown robot 'kuka'; available: panda, ur5, xarm7"):
        load_description("kuka")


def test_golden_files_come_from_the_checkout():
    assert resources.source_checkout() == ROOT
    assert chk.golden_dir() == ROOT / "tests" / "golden"


def test_an_installed_package_is_not_a_checkout(tmp_path, monkeypatch):
    # what walking up from site-packages used to reach: a folder two levels up that looks like a project
    lib = tmp_path / "lib" / "python3.11"
    (lib / "site-packages" / "vsredund").mkdir(parents=True)
    (lib / "tests" / "golden").mkdir(parents=True)
    (lib / "pyproject.toml").write_text("", encoding="utf-8")
    monkeypatch.setattr(resources, "package_dir", lambda: lib / "site-packages" / "vsredund")
    assert resources.source_checkout() is None
    with pytest.raises(chk.GoldenError, match="--golden DIR"):
        chk.golden_dir()


def test_check_without_a_checkout_asks_for_golden(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(golden, "source_checkout", lambda: None)
    assert main(["check", "paper-case2b"]) == 2
    assert "pass --golden DIR" in capsys.readouterr().err
    assert main(["check", "paper-case2b", "--golden", str(ROOT / "tests" / "golden")]) == 0


def _third_party_imports() -> set[str]:
    """Top-level modules imported anywhere in src/ (inside functions too) that are neither stdlib nor ours."""
    found: set[str] = set()
    for path in (ROOT / "src" / "vsredund").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return {m for m in found if m not in sys.stdlib_module_names and m != "vsredund"}


# cmeel wheels install their modules under cmeel.prefix/, where packages_distributions() does not look
_CMEEL_DISTRIBUTIONS = {"pinocchio": "pin"}


def _normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_imported_distribution_is_declared():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    # an optional import (guarded, with a message naming the package) may be declared in an extra instead
    requirements = [
        *project["dependencies"],
        *(r for extra in project["optional-dependencies"].values() for r in extra),
    ]
    declared = {_normalise(re.split(r"[<>=!~;\[ ]", r, maxsplit=1)[0]) for r in requirements}
    providers = importlib.metadata.packages_distributions()
    imported = _third_party_imports()
    assert {"numpy", "mujoco", "pinocchio", "cv2", "pyarrow"} <= imported  # the scan sees function-level imports
    undeclared = {}
    for module in sorted(imported):
        dists = {_normalise(d) for d in providers.get(module, [_CMEEL_DISTRIBUTIONS.get(module, module)])}
        if not dists & declared:
            undeclared[module] = sorted(dists)
    assert not undeclared, f"imported in src/ but not in pyproject's dependencies: {undeclared}"


def test_version_option(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out.strip()
    assert re.fullmatch(r"vsredund \d+\.\d+\.\d+", out)
    assert out == f"vsredund {vsredund.__version__}"


def test_python_dash_m_vsredund_is_the_cli():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    result = subprocess.run(
        [sys.executable, "-m", "vsredund", "list"], capture_output=True, text=True, check=False, env=env
    )
    assert result.returncode == 0, result.stderr
    assert "paper-case2b" in result.stdout and "ur5-case2b" in result.stdout
