"""Scenario validation (clear errors, exit code 2, nothing written) and the CLI's run/list outputs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vsredund.cli import main
from vsredund.config import load_scenario, scenario_paths
from vsredund.record.files import read_trajectory_csv

GOOD = """
name = "tmp"
plant = "free-camera"
dt = 0.04
max_iterations = 600
tolerance = 1e-4
[target]
side = 0.2
[camera]
start = [-0.1, 0.1, 1.0, 0, 0, 0]
goal  = [0.0, 0.0, 0.5, 0, 0, 0]
[controller]
law = "classic"
projector = "switched"
gain = 0.5
gain_schedule = "constant"
e0 = 0.1
e1 = 0.3
depth = "current"
[secondary]
velocity = [0.1, 0, 0, 0, 0, 0]
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("e1 = 0.3", "e1 = 0.05", ["[controller]", "e0 must be < e1"]),
        ("dt = 0.04", "dt = -0.04", ["dt", "must satisfy 0.0001 <= dt <= 1"]),
        ("gain = 0.5", "gain = 0", ["gain", "must be > 0"]),
        ("gain = 0.5", 'gain = "fast"', ["gain", "finite number"]),
        ('depth = "current"', 'depth = "exact"', ["[controller] depth", "'current'"]),
        ("side = 0.2", "side = 0.2\ncolour = 1", ["[target] colour", "unknown key"]),
        ("[secondary]", "[secondery]", ["unknown table [secondery]"]),
        ("start = [-0.1, 0.1, 1.0, 0, 0, 0]", "start = [1, 2]", ["[camera] start", "6 finite numbers"]),
        ('plant = "free-camera"', 'plant = "kuka"', ["plant", "bundled robot (panda, ur5, xarm7)"]),
        ("max_iterations = 600", "max_iterations = 1.5", ["max_iterations", "integer"]),
        ('name = "tmp"', 'name = ""', ["name must not be empty"]),
    ],
)
def test_bad_scenario_is_rejected_with_file_key_and_expectation(tmp_path, capsys, old, new, words):
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new))
    out_dir = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out_dir)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err
    for word in words:
        assert word in err
    assert not out_dir.exists()  # nothing half-written


def test_invalid_toml_and_missing_file(tmp_path, capsys):
    assert main(["run", str(_write(tmp_path, "name = ["))]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    assert main(["run", "no-such-scenario"]) == 2
    assert "unknown scenario" in capsys.readouterr().err


def test_run_writes_metrics_and_trajectory(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(_write(tmp_path, GOOD)), "--out", str(out), "--plot"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for key in (
        "converged",
        "iterations",
        "final_error_norm",
        "secondary_active_iterations",
        "secondary_share",
        "max_speed",
        "events",
    ):
        assert key in metrics
    header, data = read_trajectory_csv(out / "trajectory.csv")
    required = ["iteration", "time", "error_norm", "switch_weight", "vx", "vy", "vz", "wx", "wy", "wz"]
    required += [f"main_{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")]
    required += [f"sec_{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")] + [f"e_{i}" for i in range(1, 9)]
    assert set(required) <= set(header)
    assert data.shape[0] == metrics["iterations"]
    col = {name: i for i, name in enumerate(header)}
    np.testing.assert_allclose(data[:, col["time"]], data[:, col["iteration"]] * 0.04)
    total = data[:, col["vx"] : col["vx"] + 6]
    parts = data[:, col["main_vx"] : col["main_vx"] + 6] + data[:, col["sec_vx"] : col["sec_vx"] + 6]
    np.testing.assert_allclose(total, parts, atol=1e-12)
    assert metrics["final_error_norm"] == pytest.approx(data[-1, col["error_norm"]], rel=1e-15)
    assert (out / "figure.png").stat().st_size > 10_000


def test_saturation_scales_the_whole_twist(tmp_path):
    from vsredund.build import build_loop

    path = _write(
        tmp_path, GOOD.replace("tolerance = 1e-4", "tolerance = 1e-4\nmax_linear_speed = 0.1\nmax_angular_speed = 5.0")
    )
    traj = build_loop(load_scenario(path)).run()
    v = traj.twist()[:-1]
    assert np.linalg.norm(v[:, :3], axis=1).max() <= 0.1 + 1e-12
    assert np.linalg.norm(v[:, 3:], axis=1).max() <= np.radians(5.0) + 1e-12
    assert traj.column("saturation_scale")[0] < 1.0 and traj.converged


def test_every_bundled_scenario_loads_and_list_shows_it(capsys):
    paths = scenario_paths()
    assert len(paths) >= 11
    for name, path in paths.items():
        assert load_scenario(path).name == name
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in paths:
        assert name in out


def test_free_camera_run_imports_no_heavy_adapter(tmp_path):
    code = (
        "import sys; from vsredund.cli import main; rc = main(['run', 'paper-case2b']); "
        "heavy = [m for m in ('mujoco', 'pinocchio', 'rerun', 'cv2', 'matplotlib') if m in sys.modules]; "
        "print('HEAVY', heavy); sys.exit(rc)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert "HEAVY []" in result.stdout


def test_missing_package_data_is_a_clear_error(tmp_path, monkeypatch, capsys):
    from vsredund import resources

    monkeypatch.setattr(resources, "package_dir", lambda: tmp_path)  # a vsredund without its data/ folder
    assert main(["list"]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path / "data" / "scenarios") in err and "reinstall" in err


KNOWN_TABLES = (
    "(known tables: [target], [camera], [controller], [robot], [vision], [secondary], [joint_limits], "
    "[obstacle_avoidance], [occluder], [occlusion_avoidance], [[obstacles]])"
)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("[secondary]", "[secondery]", f"unknown table [secondery], did you mean [secondary]? {KNOWN_TABLES}"),
        ("[secondary]", "[[obstacle]]", "unknown array of tables [[obstacle]], did you mean [[obstacles]]"),
        ("[secondary]", "[zzz]", f"unknown table [zzz] {KNOWN_TABLES}"),  # nothing close: no guess
        ("side = 0.2", "sid = 0.2", "[target] sid: unknown key, did you mean 'side'? (known keys: side, pose)"),
        ("tolerance = 1e-4", "tolerence = 1e-4", "tolerence: unknown key, did you mean 'tolerance'? (known keys: "),
        ("[secondary]", '[[obstacles]]\nshape = "sphere"\nsise = [0.1]\n[secondary]', "did you mean 'size'?"),
    ],
)
def test_an_unknown_key_or_table_gets_a_did_you_mean(tmp_path, capsys, old, new, message):
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new))
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vsredund: error: {path}: ") and err.count("\n") == 1
    assert message in err
