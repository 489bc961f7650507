"""vsredund installed anywhere: a wheel built from this checkout, installed NON-editable and with no extras
into a fresh venv, runs from an unrelated working directory, with its scenarios, sweep specs and robot models
as package data and the golden files named on the command line. That one install runs everything a user does
on one machine: the README's Python examples (pandas included), the compiled engine (numba) and a bundled
sweep with its report; only a Dask cluster needs an extra.

Slow (20-150 s on 2 shared cores, nearly all of it pip writing ~2 GB of dependencies) and needs the registry or
pip's cache for the dependencies; deselect with ``-m "not slow"``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "golden"
README_EXAMPLES = ROOT / "tests" / "docs" / "readme_examples.py"  # standard library only: runs in the venv


def _run(argv: list[str | Path], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    t0 = time.perf_counter()
    result = subprocess.run([str(a) for a in argv], cwd=cwd, env=env, capture_output=True, text=True, check=False)
    # shown by pytest on failure (or with -rP): which step, its exit code and how long it took
    print(f"$ {' '.join(str(a) for a in argv)} -> {result.returncode} in {time.perf_counter() - t0:.1f} s")
    return result


def _ok(argv: list[str | Path], cwd: Path, env: dict[str, str]) -> str:
    result = _run(argv, cwd, env)
    assert result.returncode == 0, f"{argv} exited {result.returncode}:\n{result.stdout}\n{result.stderr}"
    return result.stdout


def _build_wheel(tmp_path: Path, env: dict[str, str]) -> Path:
    """Build from a copy of the sources, so that setuptools' build/ and egg-info stay out of the checkout."""
    source = tmp_path / "source"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    shutil.copytree(ROOT / "src", source / "src", ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    dist = tmp_path / "dist"
    _ok([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", dist, source], tmp_path, env)
    (wheel,) = dist.glob("vsredund-*.whl")
    return wheel


@pytest.mark.slow
@pytest.mark.render
def test_wheel_installed_in_a_fresh_venv_runs_from_anywhere(tmp_path):
    # The installed package must not see this checkout: no PYTHONPATH, a working directory outside it.
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["MUJOCO_GL"] = "egl"
    wheel = _build_wheel(tmp_path, env)
    names = set(zipfile.ZipFile(wheel).namelist())
    bundled = {p.relative_to(ROOT / "src").as_posix() for p in (ROOT / "src" / "vsredund" / "data").rglob("*.*")}
    assert bundled and bundled <= names, f"missing from the wheel: {sorted(bundled - names)}"

    venv = tmp_path / "venv"
    try:
        # no pip inside the venv (ensurepip is slow): this interpreter's pip installs into it
        _ok([sys.executable, "-m", "venv", "--without-pip", venv], tmp_path, env)
        python, vsredund = venv / "bin" / "python", venv / "bin" / "vsredund"
        pip = [sys.executable, "-m", "pip", "--python", python, "install", "--quiet", "--no-compile"]
        _ok([*pip, wheel], tmp_path, env)

        work = tmp_path / "work"
        work.mkdir()
        where = _ok([python, "-c", "import vsredund; print(vsredund.__file__)"], work, env)
        assert Path(where.strip()).is_relative_to(venv), where
        version = wheel.name.split("-")[1]
        assert _ok([vsredund, "--version"], work, env).strip() == f"vsredund {version}"

        listing = _ok([vsredund, "list"], work, env)
        assert "paper-case2b" in listing and "panda-case3e-analytic" in listing and "ur5-case2b" in listing

        _ok([vsredund, "run", "paper-case2b", "--out", work / "free"], work, env)
        _ok([vsredund, "run", "panda-case3e-analytic", "--out", work / "panda"], work, env)
        for out in ("free", "panda"):
            assert json.loads((work / out / "metrics.json").read_text(encoding="utf-8"))["converged"]
        _ok([vsredund, "render", "ur5-case2b", "--out", work / "render"], work, env)
        assert list((work / "render").glob("*.png"))

        no_golden = _run([vsredund, "check", "paper-case2b"], work, env)
        assert no_golden.returncode == 2 and "--golden" in no_golden.stderr, no_golden.stderr
        _ok([vsredund, "check", "--golden", GOLDEN, "paper-case2b"], work, env)
        _ok([python, "-m", "vsredund", "--version"], work, env)

        # the README's Python API section, from an empty folder with the venv's python
        examples = work / "readme"
        examples.mkdir()
        shutil.copy(README_EXAMPLES, examples / README_EXAMPLES.name)
        ran = _ok([python, README_EXAMPLES.name, ROOT / "README.md"], examples, env)
        assert "ran the " in ran, ran

        # a bundled sweep by name on the default, compiled engine: numba is there, no fallback to numpy
        assert "case2-start-ball" in listing
        sweep = _run(
            [vsredund, "sweep", "case2-start-ball", "--runs", "10", "--out", "sweep", "--workers", "1"], work, env
        )
        assert sweep.returncode == 0, sweep.stderr
        assert "numba" not in sweep.stderr and "numpy reference" not in sweep.stderr, sweep.stderr
        assert sweep.stderr.startswith("vsredund sweep: 30 rows, 30 distinct runs, 0 already done"), sweep.stderr
        assert "\r" not in sweep.stderr  # piped: no progress bar
        report = _ok([vsredund, "sweep-report", "sweep"], work, env)
        assert report.startswith("sweep of paper-case2b: 30 runs, 3 cell(s) x 10 draw(s), seed 2010, engine compiled")
        for label in ("gain_schedule=constant", "projector=switched, gain_schedule=beta"):
            assert label in report, report

        # the former extras install all the same: pip warns that the wheel no longer provides them
        former = _run([*pip, "--dry-run", f"{wheel}[compiled,pandas,sweep]"], tmp_path, env)
        assert former.returncode == 0 and "does not provide the extra 'sweep'" in former.stderr, former.stderr
    finally:
        shutil.rmtree(venv, ignore_errors=True)  # ~2 GB: not kept among pytest's last three tmp dirs
