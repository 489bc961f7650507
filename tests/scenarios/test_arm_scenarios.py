"""The arm scenarios at joint-velocity level: convergence, limits, projector facts, safety stops."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vsredund.cli import main
from vsredund.config import load_scenario, scenario_paths, scenarios_dir
from vsredund.errors import ServoStop
from vsredund.metrics import compute_metrics

pytestmark = pytest.mark.slow  # every arm scenario end to end, rendered ones included

ARM_KINEMATIC = ["panda-case2b", "panda-case3e", "ur5-case2b", "ur5-case3e", "ur5-classic", "panda-classic"]
SCENARIOS = scenarios_dir()  # the bundled ones (package data)


@pytest.mark.parametrize("name", [*ARM_KINEMATIC, "panda-case3e-dynamic"])
def test_arm_scenarios_converge_inside_the_limits(run_scenario, name):
    traj = run_scenario(name)
    m = compute_metrics(traj)
    assert m["converged"], m["events"]
    assert m["final_error_norm"] < load_scenario(SCENARIOS / f"{name}.toml").tolerance
    # the metric is the smallest distance to either limit over every logged q (derived here from the rows)
    joints = traj.joints
    q = traj.block("q", len(joints.names))
    margin = np.minimum(q - joints.q_min_rad, joints.q_max_rad - q).min()
    assert m["min_joint_margin"] == pytest.approx(margin, abs=1e-12)
    assert m["stop_reason"] is None
    assert not any("MuJoCo" in e for e in m["events"])


def test_ur5_classic_projector_realises_no_secondary_motion_but_the_large_one_does(run_scenario):
    classic, large = run_scenario("ur5-classic"), run_scenario("ur5-case2b")
    assert np.max(np.abs(classic.twist("sec_"))) < 1e-9  # J_e 8×6 full rank: P_e = 0 exactly
    assert compute_metrics(classic)["secondary_share"] < 1e-9
    early = large.column("error_norm") > 0.3
    assert large.column("pg_norm_ratio")[early].mean() > 0.5
    assert large.twist("sec_")[0, 0] > 0.03  # most of the 6 cm/s along x at the start


def test_panda_classic_self_motion_serves_g_without_moving_the_camera(run_scenario):
    traj = run_scenario("panda-classic")
    # P_e has rank 1 on the Panda: part of g passes, and it is pure self-motion (the camera does not feel it)
    ratio = traj.column("pg_norm_ratio")
    assert 0.05 < ratio.mean() < 1.0
    assert np.max(np.abs(traj.twist("sec_"))) < 1e-9


def test_kinematic_and_dynamic_modes_agree(run_scenario):
    kin, dyn = run_scenario("panda-case3e-analytic"), run_scenario("panda-case3e-dynamic")  # both analytic
    k = 100
    assert abs(kin.column("error_norm")[k] - dyn.column("error_norm")[k]) < 0.02 * kin.column("error_norm")[k] + 1e-3
    assert abs(len(kin) - len(dyn)) < 30


def _arm_plant(name="ur5-case2b"):
    from vsredund.build import build_loop

    return build_loop(load_scenario(SCENARIOS / f"{name}.toml")).plant


def test_joint_velocity_limits_scale_the_whole_command():
    plant = _arm_plant()
    plant.measure()
    qdot = np.linspace(1.0, 6.0, plant.n_dof) * 10.0  # far above the URDF limits
    applied = plant.apply(qdot, 1e-4)
    assert applied.scale < 1.0
    assert np.max(np.abs(applied.qdot) / plant.qdot_max) == pytest.approx(1.0)
    np.testing.assert_allclose(applied.qdot / np.linalg.norm(applied.qdot), qdot / np.linalg.norm(qdot))
    assert plant.velocity_saturated_iterations == 1


def test_a_command_crossing_a_position_limit_is_never_applied():
    plant = _arm_plant()
    plant.measure()
    q_before = plant.q.copy()
    qdot = np.zeros(plant.n_dof)
    qdot[0] = 0.5
    plant.q[0] = plant.q_max[0] - 0.01
    with pytest.raises(ServoStop, match="upper limit"):
        plant.apply(qdot, 0.04)
    assert plant.q[0] == plant.q_max[0] - 0.01 and np.all(plant.q[1:] == q_before[1:])


def test_joint_limit_stop_is_safe_recorded_and_exit_code_1(tmp_path):
    text = (SCENARIOS / "panda-classic.toml").read_text()
    from vsredund.robot.kinematics import ArmKinematics

    kin = ArmKinematics("panda")
    q = kin.q_home.copy()
    q[0] = kin.q_max[0] - 0.05  # joint 1 near its upper limit, g pushes it further
    text = text.replace('mode = "kinematic"', f'mode = "kinematic"\nstart_joints = {list(map(float, q))}')
    text = text.replace("joint_velocity = [0.3, 0, 0, 0, 0, 0, 0]", "joint_velocity = [3.0, 0, 0, 0, 0, 0, 0]")
    text = text.replace('features = "rendered"', 'features = "analytic"')  # from home the target is not in view
    path = tmp_path / "limit.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 1
    metrics = json.loads((out / "metrics.json").read_text())
    assert not metrics["converged"]
    assert "joint limit" in metrics["stop_reason"] and "panda_joint1" in metrics["stop_reason"]
    # it started 0.05 rad from the limit and was pushed towards it before the refused step (the plant never
    # lets it cross, so ">= 0" alone could not fail)
    assert metrics["iterations"] > 1 and metrics["min_joint_margin"] < 0.05
    assert (out / "trajectory.csv").exists()


def test_unreachable_start_is_a_clear_error(tmp_path, capsys):
    text = (
        (SCENARIOS / "ur5-case2b.toml")
        .read_text()
        .replace("start = [-0.06, 0.06, 0.6, 0, 0, 0]", "start = [-0.06, 0.06, 3.0, 0, 0, 0]")
    )
    path = tmp_path / "far.toml"
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "cannot be reached" in err


def test_render_command_writes_both_views(tmp_path):
    assert main(["render", "ur5-case2b", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["ur5_outside.png", "ur5_wrist.png"]


@pytest.mark.parametrize("name", sorted(scenario_paths()))
def test_registry_every_scenario_runs_headless_without_nan_or_warning(run_scenario, name):
    traj = run_scenario(name)
    assert len(traj) > 0
    # occlusion_margin_px (scenarios with an occluder) is NaN, "no value", while the disc is out of view
    measured = [i for i, name in enumerate(traj.columns) if name != "occlusion_margin_px"]
    assert np.all(np.isfinite(traj.data[:, measured]))
    assert not any("MuJoCo warnings" in e for e in traj.events)


def test_safe_stop_commands_zero_velocity_in_dynamic_mode(tmp_path):
    """A run stopped for safety leaves the joint-velocity servos commanded to zero (the arm brakes)."""
    from vsredund.build import build_loop
    from vsredund.robot.kinematics import ArmKinematics

    kin = ArmKinematics("panda")
    q = kin.q_home.copy()
    q[0] = kin.q_max[0] - 0.05
    text = (SCENARIOS / "panda-classic.toml").read_text()
    text = text.replace('mode = "kinematic"', f'mode = "dynamic"\nstart_joints = {list(map(float, q))}')
    text = text.replace("joint_velocity = [0.3, 0, 0, 0, 0, 0, 0]", "joint_velocity = [3.0, 0, 0, 0, 0, 0, 0]")
    text += '\n[vision]\nfeatures = "analytic"\n' if "[vision]" not in text else ""
    text = text.replace('features = "rendered"', 'features = "analytic"')
    path = tmp_path / "limit-dynamic.toml"
    path.write_text(text)
    loop = build_loop(load_scenario(path))
    traj = loop.run()
    assert traj.stop_reason is not None and "joint limit" in traj.stop_reason
    assert len(traj) >= 2  # a command was applied before the stop, so the servos had a non-zero command
    np.testing.assert_array_equal(loop.plant.sim.data.ctrl, 0.0)
