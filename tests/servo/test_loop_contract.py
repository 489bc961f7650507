"""The loop's stop rules against a fake plant, with expectations derived by hand (issue #14 item 1).

The fake: six features s = x (the plant's state), a feature task with e = s − s* and L = I, and a plant
that integrates x ← x + q̇·dt. With the classic law q̇ = −λ e, λ = 0.5 and dt = 1 s, ‖e_k‖ = 0.5^k ‖e_0‖.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsredund.config import ControllerConfig, Projector
from vsredund.control import ControlStep, DenseProjector, RedundancyController
from vsredund.errors import ServoStop
from vsredund.plant import Applied, Measurement, PlantInfo, PlantReport
from vsredund.servo import ServoLoop, Stopped

N = 6


class FakePlant:
    def __init__(self, x0, *, refuse_apply_at=None, lose_target_at=None):
        self.x = np.array(x0, dtype=float)
        self.applied: list[np.ndarray] = []
        self.measured: list[np.ndarray] = []
        self.halts = 0
        self.refuse_apply_at, self.lose_target_at = refuse_apply_at, lose_target_at

    def info(self):
        return PlantInfo(n_dof=N, corners_target_m=np.zeros((3, 3)), T_world_target=np.eye(4))

    def measure(self):
        if self.lose_target_at is not None and len(self.measured) == self.lose_target_at:
            raise ServoStop("target lost (fake)")
        self.measured.append(self.x.copy())
        return Measurement(s=self.x.copy(), Z=np.ones(3), T_cam_target=np.eye(4))

    def apply(self, qdot, dt_s):
        if self.refuse_apply_at is not None and len(self.measured) - 1 == self.refuse_apply_at:
            raise ServoStop("joint limit (fake)")
        self.applied.append(np.array(qdot))
        self.x = self.x + qdot * dt_s
        return Applied(twist_cam=qdot, qdot=qdot, scale=1.0)

    def halt(self):
        self.halts += 1

    def report(self):
        return PlantReport()


class IdentityTask:
    s_star = np.zeros(N)

    def compute_error(self, ctx):
        return ctx.measurement.s - self.s_star

    def compute_jacobian(self, ctx):
        return np.eye(N)


class ScriptedController:
    """q̇ = factor·e, or NaN from iteration `nan_at` on: for divergence and non-finite stops."""

    tasks = ()

    def __init__(self, factor, nan_at=None):
        self.factor, self.nan_at, self.k = factor, nan_at, 0

    def compute(self, e, J, ctx):
        qdot = self.factor * e if self.nan_at is None or self.k < self.nan_at else np.full(N, np.nan)
        self.k += 1
        zero = np.zeros(N)
        P = DenseProjector(np.eye(N))
        return ControlStep(qdot, qdot, zero, None, P, float(np.linalg.norm(e)), 0.0, 0.0, 0.0, 1.0, False)


def _loop(plant, controller=None, max_iterations=100, tolerance=1e-3):
    controller = controller or RedundancyController(ControllerConfig(projector=Projector.CLASSIC, gain=0.5))
    return ServoLoop(plant, controller, IdentityTask(), dt_s=1.0, max_iterations=max_iterations, tolerance=tolerance)


E0 = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # ‖e_0‖ = 1


def test_a_converged_run_applies_rows_minus_one_commands_and_ends_at_the_last_measured_state():
    plant = FakePlant(E0)
    traj = _loop(plant).run()
    # ‖e_k‖ = 0.5^k < 1e-3 first at k = ceil(log(1e-3) / log(0.5)) = 10: rows k = 0..10
    k_conv = math.ceil(math.log(1e-3) / math.log(0.5))
    assert traj.converged and traj.stop_reason is None
    assert len(traj) == k_conv + 1 and len(plant.applied) == k_conv
    np.testing.assert_array_equal(plant.x, plant.measured[-1])  # the converged command was not applied
    np.testing.assert_allclose(traj["error_norm"], 0.5 ** np.arange(k_conv + 1), rtol=1e-12)
    assert plant.halts == 0
    # the last row logs the command that was not sent: q̇ = −λ e_10 = −0.5 · 0.5^10 along x, scale 1
    assert traj["saturation_scale"][-1] == 1.0 and traj["vx"][-1] == pytest.approx(-0.5 * 0.5**k_conv, rel=1e-12)


def test_divergence_stops_before_applying_the_diverging_command():
    plant = FakePlant(E0)
    traj = _loop(plant, ScriptedController(factor=1.0)).run()  # x doubles each period
    # stop once ‖e_k‖ = 2^k > 50·max(‖e_0‖, 1e-3) = 50: k = 6
    assert traj.stop_reason == "diverged at iteration 6 (‖e‖ = 64)"
    assert len(traj) == 7 and len(plant.applied) == 6 and plant.halts == 1
    assert traj["saturation_scale"][-1] == 0.0 and np.all(traj.twist()[-1] == 0.0)
    assert not traj.converged and traj.events[-1] == "stopped: diverged at iteration 6 (‖e‖ = 64)"


def test_a_non_finite_command_is_never_applied():
    plant = FakePlant(E0)
    traj = _loop(plant, ScriptedController(factor=-0.5, nan_at=3)).run()
    assert traj.stop_reason == "non-finite command at iteration 3"
    assert len(traj) == 4 and len(plant.applied) == 3 and plant.halts == 1
    assert all(np.all(np.isfinite(q)) for q in plant.applied)


def test_a_plant_that_refuses_a_command_stops_the_run_and_is_halted():
    plant = FakePlant(E0, refuse_apply_at=2)
    traj = _loop(plant).run()
    assert traj.stop_reason == "joint limit (fake) at iteration 2"
    assert len(traj) == 3 and len(plant.applied) == 2 and plant.halts == 1
    assert traj["saturation_scale"][-1] == 0.0


def test_a_lost_measurement_ends_the_run_without_a_row():
    plant = FakePlant(E0, lose_target_at=4)
    traj = _loop(plant).run()
    assert traj.stop_reason == "target lost (fake) at iteration 4"
    assert len(traj) == 4 and len(plant.applied) == 4 and plant.halts == 1


def test_the_budget_runs_out_without_a_stop_reason():
    plant = FakePlant(E0)
    traj = _loop(plant, max_iterations=5).run()
    assert not traj.converged and traj.stop_reason is None and plant.halts == 0
    assert len(traj) == 5 and len(plant.applied) == 5


@pytest.mark.parametrize("factor", [0.9, 1.0])
def test_the_divergence_bound_scales_with_the_first_error(factor):
    """‖e_0‖ = 1e-4 < 1e-3: the bound is 50·1e-3 = 0.05, reached when 1e-4·(1 + factor)^k > 0.05."""
    plant = FakePlant(1e-4 * E0)
    traj = _loop(plant, ScriptedController(factor=factor), tolerance=1e-9).run()
    k = math.ceil(math.log(0.05 / 1e-4) / math.log(1.0 + factor))
    assert traj.stop_reason is not None and traj.stop_reason.startswith(f"diverged at iteration {k} ")


class JacobianTurningNaN(IdentityTask):
    """L = I, then NaN from iteration `nan_at` on (a broken plant or feature task)."""

    def __init__(self, nan_at):
        self.nan_at, self.k = nan_at, 0

    def compute_jacobian(self, ctx):
        self.k += 1
        return np.eye(N) if self.k <= self.nan_at else np.full((N, N), np.nan)


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # LAPACK's, on the NaN J
@pytest.mark.parametrize("projector", [Projector.CLASSIC, Projector.SWITCHED])
def test_a_nan_jacobian_stops_the_run_whatever_the_weights(projector):
    """The loop's controller skips its input checks (they happen once, when the loop is built): a NaN J then
    reaches LAPACK's SVD, which raises where a weight needs J⁺. That must be a safe stop with its reason, no
    row and nothing applied, like a non-finite command (the weight-1 case, where no SVD runs)."""
    plant = FakePlant(E0)
    controller = RedundancyController(ControllerConfig(projector=projector, gain=0.5), check_inputs=False)
    loop = ServoLoop(plant, controller, JacobianTurningNaN(nan_at=3), dt_s=1.0, max_iterations=100, tolerance=1e-3)
    traj = loop.run()
    assert traj.stop_reason == "non-finite task Jacobian at iteration 3 (SVD did not converge)"
    assert len(traj) == 3 and len(plant.applied) == 3 and plant.halts == 1
    assert not traj.converged
    # step(k) itself names its iteration (Kills: Stopped(None, …))
    broken = ServoLoop(
        FakePlant(E0), controller, JacobianTurningNaN(nan_at=0), dt_s=1.0, max_iterations=9, tolerance=1e-3
    )
    assert broken.step(5) == Stopped(5, "non-finite task Jacobian at iteration 5 (SVD did not converge)")
