"""Joint-limit scenarios (issue 7): P_e vs the large operator P_lambda + beta + iterative avoidance on the UR5,
the late approach the operator cannot prevent, [joint_limits] validation and `vsredund compare`.

The numbers in the assertions are the measured ones documented in the scenario files' comments."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.config import parse_scenario
from vsredund.errors import ScenarioError
from vsredund.metrics import compute_metrics

MARGIN_BOUND_RAD = 0.15  # the bound stated in the bundled ur5-jointlimit-*.toml


def test_ur5_classic_projector_lets_the_wrist_overshoot_towards_its_limit(run_scenario):
    m = compute_metrics(run_scenario("ur5-jointlimit-classic"))
    assert m["converged"]
    assert m["min_joint_margin"] < MARGIN_BOUND_RAD  # measured 0.035 rad
    assert "band_iterations" not in m  # no [joint_limits] task: no band to count


def test_ur5_large_operator_with_iterative_task_keeps_the_wrist_clear_and_converges(run_scenario):
    m = compute_metrics(run_scenario("ur5-jointlimit-large"))
    assert m["converged"]
    assert m["min_joint_margin"] > MARGIN_BOUND_RAD  # measured 0.1998 rad, the goal's own margin (0.20)
    assert m["band_iterations"] > 0 and m["secondary_active_iterations"] > 0
    assert m["joint_limit_rho"] == pytest.approx(0.1)


def test_ur5_late_approach_after_the_switch_to_P_e_cannot_be_prevented(run_scenario):
    """Documented outcome: converges, but the goal itself is 0.05 rad from the limit and is reached under
    P_e = 0 (full-rank J_e): the avoidance is filtered out there."""
    traj = run_scenario("ur5-jointlimit-late")
    m = compute_metrics(traj)
    assert m["converged"]
    assert m["min_joint_margin"] < MARGIN_BOUND_RAD
    assert m["min_joint_margin"] == pytest.approx(0.05, abs=0.005)
    assert traj.column("projector_weight")[-1] == 0.0  # the approach ends under P_e


def _raw(**joint_limits):
    raw = {
        "name": "x",
        "plant": "ur5",
        "camera": {"start": [0, 0, 0.6, 0, 0, 0], "goal": [0, 0, 0.3, 0, 0, 0]},
        "joint_limits": joint_limits,
    }
    return raw


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"task": "potential"}, "[joint_limits] task = 'potential' is not one of 'iterative', 'gradient'"),
        ({"rho": 0.2}, "[joint_limits] task is required"),
        ({"task": "iterative", "rho": 0.5}, "[joint_limits] rho must satisfy 0 < rho < 0.5, got 0.5"),
        ({"task": "iterative", "rho1": 1.0}, "[joint_limits] rho1 must satisfy 0 < rho1 < 1"),
        ({"task": "iterative", "lambda_tune": 1.5}, "[joint_limits] lambda_tune must satisfy 0 < lambda_tune <= 1"),
        ({"task": "gradient", "gain": -1.0}, "[joint_limits] gain must be > 0"),
        ({"task": "iterative", "weight": 1.0}, "[joint_limits] weight: unknown key"),
    ],
)
def test_joint_limits_table_is_validated_with_clear_errors(table, message):
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(_raw(**table), "f.toml")
    assert str(exc.value).startswith("f.toml") and message in str(exc.value)


def test_joint_limits_only_for_arm_plants():
    raw = _raw(task="iterative")
    raw["plant"] = "free-camera"
    with pytest.raises(ScenarioError, match=r"f.toml: \[joint_limits\] only applies to arm plants"):
        parse_scenario(raw, "f.toml")


def test_joint_limits_parsed_and_built_next_to_the_twist():
    from vsredund.control.joint_limits import GradientJointLimitAvoidance, IterativeJointLimitAvoidance
    from vsredund.control.secondary import ConstantTwist
    from vsredund.scenario_parts import secondary_tasks

    raw = _raw(task="iterative", rho=0.2, lambda_tune=1.0)
    raw["secondary"] = {"velocity": [0.01, 0, 0, 0, 0, 0]}
    sc = parse_scenario(raw, "f.toml")
    assert sc.joint_limits is not None and sc.joint_limits.task == "iterative" and sc.joint_limits.rho == 0.2
    tasks = secondary_tasks(sc, (np.full(6, -1.0), np.full(6, 1.0)))
    assert isinstance(tasks[0], ConstantTwist) and isinstance(tasks[1], IterativeJointLimitAvoidance)
    assert tasks[1].rho == 0.2 and tasks[1].lambda_tune == 1.0
    with pytest.raises(ScenarioError, match="needs the arm's joint limits"):
        secondary_tasks(sc)
    grad = secondary_tasks(
        parse_scenario(_raw(task="gradient", gain=2.0), "f.toml"), (np.full(6, -1.0), np.full(6, 1.0))
    )
    assert isinstance(grad[0], GradientJointLimitAvoidance) and grad[0].gain_rad_s == 2.0


def test_compare_prints_the_side_by_side_table_and_writes_the_joint_plot(tmp_path, capsys):
    from vsredund.cli import main

    png = tmp_path / "joints.png"
    assert main(["compare", "ur5-jointlimit-classic", "ur5-jointlimit-large", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split() == ["metric", "ur5-jointlimit-classic", "ur5-jointlimit-large"]
    for label in ("converged", "iterations", "final ||e||", "min joint margin", "band iterations", "stop reason"):
        assert any(line.startswith(label) for line in lines), label
    band = next(line for line in lines if line.startswith("band iterations")).split()
    assert band[2:] == ["-", "537"]  # no [joint_limits] task in the classical run
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_compare_exit_codes_bad_input_and_free_camera(capsys):
    from vsredund.cli import main

    assert main(["compare", "no-such-scenario"]) == 2
    assert main(["compare", "paper-case2b"]) == 0
    out = capsys.readouterr().out
    assert next(line for line in out.splitlines() if line.startswith("min joint margin")).split()[-1] == "-"
