"""A main task of any shape: a 6-dimensional task that is not image points (position-based, ViSP's cdMc
convention: tests/config/vsredund_test_plugins.py:PoseTask) through `run`, `--plot`, `--rerun`, `check` and
`sweep`; and plug-ins that return the wrong shape or raise, stopped with their name.

The pose task is full rank (6×6) on the free camera, so P_e = 0 leaves nothing to a secondary task while
P_λ (eq 24) lets it act while ‖e‖ > e1: the large projection operator's point, on a task other than points.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vsredund
from vsredund.control import Context
from vsredund.record.files import read_trajectory_csv
from vsredund.spatial import exp_se3, pose_from_vector

PLUGINS = Path(__file__).resolve().parents[1] / "config"  # vsredund_test_plugins.py

SCENARIO = """
name = "pose-free"
description = "a 6-dimensional pose task on the free camera, case 2b's start, goal and g"
plant = "free-camera"
max_iterations = 1500

[camera]
start = [-0.1, 0.1, 1.0, 0, 0, 0]
goal = [0.0, 0.0, 0.5, 0, 0, 0]

[controller]
feature_task = "vsredund_test_plugins:pose_task"
projector = "{projector}"
e0 = 0.1
e1 = 0.3

[secondary]
velocity = [0.1, 0, 0, 0, 0, 0]
"""


@pytest.fixture
def plugins(monkeypatch):
    monkeypatch.syspath_prepend(str(PLUGINS))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(PLUGINS), os.environ.get("PYTHONPATH", "")]))
    import vsredund_test_plugins

    return vsredund_test_plugins


def _scenario(tmp_path: Path, projector: str = "switched", name: str = "pose-free.toml") -> Path:
    path = tmp_path / name
    path.write_text(SCENARIO.format(projector=projector))
    return path


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "vsredund", *args], cwd=cwd, capture_output=True, text=True, env=os.environ.copy()
    )


def test_the_pose_tasks_jacobian_is_the_derivative_of_its_features(plugins):
    """L v = ṡ for the camera twist v, by central differences of s along the motion T ← exp(v h)⁻¹ T."""
    rng = np.random.default_rng(3)
    task = plugins.PoseTask(pose_from_vector(np.array([0.02, -0.01, 0.5, 5.0, -3.0, 8.0])))
    h = 1e-6
    for _ in range(20):
        T = pose_from_vector(np.concatenate([rng.uniform(-0.2, 0.2, 2), [rng.uniform(0.4, 1.2)], rng.normal(0, 20, 3)]))
        v = rng.normal(size=6)
        s_plus = task.compute_features(Context.of(T_cam_target=exp_se3(v, -h) @ T))
        s_minus = task.compute_features(Context.of(T_cam_target=exp_se3(v, h) @ T))
        L = task.compute_jacobian(Context.of(T_cam_target=T))
        # central differences: error O(h²·|s'''|) ≈ 1e-12, round-off ≈ 1e-16/h = 1e-10
        np.testing.assert_allclose(L @ v, (s_plus - s_minus) / (2 * h), rtol=0, atol=1e-8)


def test_a_full_rank_six_dimensional_task_runs_and_only_the_large_operator_realises_g(tmp_path, plugins):
    large = vsredund.run(_scenario(tmp_path))
    classic = vsredund.run(_scenario(tmp_path, "classic", "classic.toml"))
    for result in (large, classic):
        traj = result.trajectory
        assert result.metrics["converged"]
        assert traj.feature_names == plugins.PoseTask.names and not traj.image_points
        assert [c for c in traj.columns if c.startswith(("s_", "e_"))] == [
            *(f"e_{i}" for i in range(1, 7)),
            *(f"s_{i}" for i in range(1, 7)),
        ]
        # the recorded s are the task's features (pose of the camera in the desired frame): 0 at the goal
        assert np.abs(traj.block("s", 6)[-1]).max() < 1e-4
        np.testing.assert_array_equal(traj.block("e", 6), traj.block("s", 6))  # s* = 0
    # P_e = 0 for the 6×6 full-rank J: no secondary motion at all; P_λ realises g while ‖e‖ > e1
    assert np.abs(classic.trajectory["pg_norm_ratio"]).max() < 1e-12
    assert classic.metrics["secondary_share"] < 1e-12
    assert large.metrics["secondary_share"] > 0.01 and large.metrics["secondary_active_iterations"] > 0


def test_the_six_dimensional_task_through_the_cli_plot_rerun_check_and_sweep(tmp_path, plugins):
    from rerun.chunk import RrdReader

    scenario = _scenario(tmp_path)
    proc = _cli("run", str(scenario), "--out", "out", "--plot", "--rerun", "run.rrd", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "figure.png").stat().st_size > 10_000
    columns, _ = read_trajectory_csv(tmp_path / "out" / "trajectory.csv")
    assert "s_6" in columns and "s_7" not in columns
    info = json.loads((tmp_path / "out" / "metrics.json").read_text())["trajectory_info"]
    assert info["feature_names"] == list(plugins.PoseTask.names) and info["image_points"] is False
    reopened = vsredund.load_result(tmp_path / "out")
    assert reopened.trajectory.feature_names == plugins.PoseTask.names
    paths = {chunk.entity_path for chunk in RrdReader(tmp_path / "run.rrd").stream()}
    assert "/plots/features" in paths and "/plots/error" in paths
    assert "/world/camera/image/current" not in paths  # no image points to draw

    proc = _cli("check", str(scenario), "--golden", "golden", "--update", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = _cli("check", str(scenario), "--golden", "golden", cwd=tmp_path)
    assert proc.returncode == 0 and "1 passed" in proc.stdout, proc.stdout + proc.stderr

    (tmp_path / "spec.toml").write_text(
        f'base = "{scenario}"\nseed = 1\nruns = 2\n\n[grid]\n"controller.projector" = ["classic", "switched"]\n'
        '\n[random]\n"camera.start" = { around = "base", translation_m = 0.02, rotation_deg = 3 }\n'
    )
    proc = _cli("sweep", "spec.toml", "--out", "sweep", "--workers", "1", "--engine", "numpy", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = _cli("sweep-report", "sweep", cwd=tmp_path)
    assert proc.returncode == 0 and "projector=switched" in proc.stdout, proc.stdout + proc.stderr


class WrongShape:
    """Declares 8 image-point features but returns a 6-vector e: the loop must name it and the shapes."""

    names = tuple(f"{a}{i}" for i in range(1, 5) for a in "xy")
    image_points = True
    s_star = np.zeros(8)

    def compute_features(self, ctx):
        return np.zeros(8)

    def compute_error(self, ctx):
        return np.zeros(6)

    def compute_jacobian(self, ctx):
        return np.zeros((8, 6))


class Raising:
    """A secondary task with a bug."""

    def joint_velocity(self, ctx):
        raise ZeroDivisionError("the user's bug")


def test_a_task_of_the_wrong_shape_stops_the_run_naming_it_and_the_shapes():
    result = vsredund.run("paper-case2b", feature_task=WrongShape())
    assert result.trajectory.stop_reason == (
        "feature task WrongShape returned s, e of shapes (8,), (6,) and L of shape (8, 6), expected (8,), (8,) "
        "and (8, 6) (its s* has 8 features) at iteration 0"
    )
    assert not result.metrics["converged"] and len(result.trajectory) == 0


def test_a_raising_part_stops_the_run_with_its_reason_and_outputs_and_the_traceback_on_stderr(tmp_path, capfd):
    result = vsredund.run("paper-case2b", secondary_tasks=[Raising()], out=tmp_path / "out")
    result.write(tmp_path / "out")
    reason = "secondary task Raising raised ZeroDivisionError: the user's bug at iteration 0"
    assert result.trajectory.stop_reason == reason
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["stop_reason"] == reason and f"stopped: {reason}" in metrics["events"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["metrics.json", "trajectory.csv"]  # no .tmp
    err = capfd.readouterr().err
    assert "Traceback (most recent call last)" in err and "ZeroDivisionError: the user's bug" in err


def test_a_raising_plug_in_named_in_a_file_exits_1_through_the_cli(tmp_path, plugins):
    (tmp_path / "raising_parts.py").write_text(
        "def make(scenario):\n    return Raising()\n\n\nclass Raising:\n"
        "    def joint_velocity(self, ctx):\n        raise ZeroDivisionError('the user s bug')\n"
    )
    text = (Path(vsredund.config.resolve_scenario("paper-case2b"))).read_text()
    (tmp_path / "case.toml").write_text(text.replace("[secondary]", '[secondary]\ntasks = ["raising_parts:make"]'))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-m", "vsredund", "run", "case.toml", "--out", "out"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
    )
    assert proc.returncode == 1
    assert "secondary task Raising raised ZeroDivisionError: the user s bug at iteration 0" in proc.stdout + proc.stderr
    assert "Traceback (most recent call last)" in proc.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["metrics.json", "trajectory.csv"]
