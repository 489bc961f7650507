"""The runaway guard: an absurd camera or joint command stops the run safely, with its likely cause, and is
never applied; dt and max_iterations outside sane ranges are refused at load time."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.api import Status, load, run
from vsredund.cli import main
from vsredund.errors import ScenarioError

# The target seen from behind: the board turned 180 deg about x at the start, so that the image shows its
# corners mirrored. With the mean interaction matrix, 0.5 (L(s) + L(s*)) is then near-singular.
FROM_BEHIND = {"camera": {"start": [0.0, 0.0, 0.5, 180.0, 0.0, 0.0]}, "controller": {"depth": "mean"}}


def _applied_speeds(result):
    twist = result.trajectory.twist()
    return np.linalg.norm(twist[:, :3], axis=1), np.linalg.norm(twist[:, 3:], axis=1)


def test_target_seen_from_behind_is_stopped_before_any_absurd_command():
    scenario = load("paper-case2b").with_(**FROM_BEHIND)
    result = run(scenario)
    assert result.status is Status.STOPPED
    assert result.stop_reason.startswith("runaway command at iteration ")
    assert "m/s > 10 m/s" in result.stop_reason and "seen from behind" in result.stop_reason
    v, _ = _applied_speeds(result)
    assert v.max() < scenario.max_command_linear_speed
    assert any(e.startswith("stopped: runaway command") for e in result.metrics["events"])
    # the stop row applies nothing
    assert not result.trajectory.twist()[-1].any() and result.trajectory["saturation_scale"][-1] == 0.0


def test_without_the_guard_the_same_start_commands_kilometres_per_second():
    # the guard is what makes the difference: lifted, the run "converges" through a > 1 km/s command
    result = run(load("paper-case2b").with_(FROM_BEHIND, max_command_linear_speed=1e9, max_command_angular_speed=1e9))
    v, _ = _applied_speeds(result)
    assert v.max() > 1e3


def test_a_huge_gain_is_named_as_the_cause_at_iteration_0():
    result = run(load("paper-case2b").with_(controller={"gain": 1e6}))
    assert result.status is Status.STOPPED
    reason = result.stop_reason
    assert reason.startswith("runaway command at iteration 0: ‖v‖ = ")
    assert "gain too high" in reason and "lambda·dt = 4e+04" in reason
    assert len(result.trajectory) == 1


def test_a_goal_1_mm_from_the_camera_is_named_as_a_degenerate_goal_depth():
    result = run(load("paper-case2b").with_(camera={"goal": [0.0, 0.0, 0.001, 0.0, 0.0, 0.0]}))
    assert result.status is Status.STOPPED
    assert "degenerate goal depth: Z* = 0.001 m" in result.stop_reason


def test_the_angular_bound_is_in_deg_per_s():
    # paper-case3e commands at most 6.2 deg/s: a 1 deg/s bound stops it, a 7 deg/s one does not
    stopped = run(load("paper-case3e").with_(max_command_angular_speed=1.0))
    assert stopped.status is Status.STOPPED and "‖ω‖ = " in stopped.stop_reason
    assert "> 1 deg/s" in stopped.stop_reason
    assert run(load("paper-case3e").with_(max_command_angular_speed=7.0)).status is Status.CONVERGED


def test_the_joint_speed_bound_stops_an_arm():
    # panda-case3e-analytic commands at most 0.71 rad/s on a joint
    result = run(load("panda-case3e-analytic").with_(max_command_joint_speed=0.5))
    assert result.status is Status.STOPPED
    assert "rad/s > 0.5 rad/s" in result.stop_reason and "|q̇_" in result.stop_reason
    qdot = result.trajectory.block("qdot", 7)
    assert np.abs(qdot).max() <= 0.5


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("dt", 1e-9, "dt must satisfy 0.0001 <= dt <= 1, got 1e-09"),
        ("dt", 2.0, "dt must satisfy 0.0001 <= dt <= 1, got 2.0"),
        ("max_iterations", 10**7, "max_iterations must satisfy 0 < max_iterations <= 1e+06, got 10000000"),
        ("max_command_joint_speed", 3.0, "max_command_joint_speed only applies to arm plants"),
    ],
)
def test_insane_settings_are_refused_at_load_time(key, value, expected):
    with pytest.raises(ScenarioError, match=expected.replace("+", r"\+").replace("(", r"\(")):
        load("paper-case2b").with_({key: value})


def test_cli_refuses_a_tiny_dt_with_exit_2(tmp_path, capsys):
    text = (load("paper-case2b").path).read_text(encoding="utf-8").replace("dt = 0.04", "dt = 1e-9")
    path = tmp_path / "tiny-dt.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert f"{path}: dt must satisfy" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
