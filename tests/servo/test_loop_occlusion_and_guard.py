"""The loop with an occluder in view (what reaches the controller, the trajectory's margin column), the
finiteness and speed guard on each component of the twist, and the secondary measures of a row, against fake
plants and controllers whose every number is set by hand.

Written against the survivors of the mutation re-run after the speed-ups (tests/MUTATION.md, "Re-run after
the speed-ups"); each comment names the mutations a check kills."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsredund.control import ControlStep, DenseProjector
from vsredund.control.context import ImageMargins, Proximity
from vsredund.plant import Applied, JointInfo, Measurement, PlantInfo, PlantReport
from vsredund.servo import ServoLoop
from vsredund.trajectory import OCCLUSION_MARGIN

N = 6


class Plant:
    """x ← x + J_cam·q̇·dt·scale, s = x; an arm when `J_cam` is given; `occlusions[k]` measured at iteration k."""

    def __init__(self, x0, *, J_cam=None, scale=1.0, occlusions=()):
        self.x, self.J_cam, self.scale, self.occlusions = np.array(x0, float), J_cam, scale, list(occlusions)
        self.k, self.applied, self.measured = 0, 0, []

    def info(self):
        joints = None
        if self.J_cam is not None:
            names = tuple(f"j{i + 1}" for i in range(N))
            joints = JointInfo(names, np.full(N, -np.pi), np.full(N, np.pi), np.full(N, 10.0))
        return PlantInfo(
            n_dof=N,
            corners_target_m=np.zeros((3, 3)),
            T_world_target=np.eye(4),
            joints=joints,
            occluder=bool(self.occlusions),
        )

    def measure(self):
        arm = self.J_cam is not None
        occlusion = self.occlusions[self.k] if self.k < len(self.occlusions) else None
        self.k += 1
        m = Measurement(
            s=self.x.copy(),
            Z=np.ones(3),
            T_cam_target=np.eye(4),
            q=0.1 + self.x if arm else None,
            J_cam=self.J_cam,
            proximity=Proximity(np.array([0.3]), np.ones((1, N)), np.zeros(1)) if arm else None,
            occlusion=occlusion,
        )
        self.measured.append(m)
        return m

    def apply(self, qdot, dt_s):
        self.applied += 1
        twist = self.scale * (qdot if self.J_cam is None else self.J_cam @ qdot)
        self.x = self.x + twist * dt_s
        return Applied(twist_cam=twist, qdot=self.scale * qdot, scale=self.scale)

    def halt(self):
        pass

    def report(self):
        return PlantReport()


class Task:
    """e = s (s* = 0), L = diag(1, …, 6): J = L·J_cam differs from e, J_cam and L, so a swapped argument shows."""

    s_star = np.zeros(N)
    L = np.diag(np.arange(1.0, N + 1))

    def compute_error(self, ctx):
        return ctx.measurement.s - self.s_star

    def compute_jacobian(self, ctx):
        return self.L


class Spy:
    """Records every argument; q̇ = q̇_main + q̇_sec with q̇_main = −0.5·e + `extra`, q̇_sec and g fixed."""

    def __init__(self, extra=(0.0,) * N, *, secondary=(0.0,) * N, g=None):
        self.extra, self.secondary = np.array(extra, float), np.array(secondary, float)
        self.g = None if g is None else np.array(g, float)
        self.tasks = () if g is None else ("a task",)
        self.calls = []

    def compute(self, e, J, ctx):
        self.calls.append((e, J, ctx))
        main = -0.5 * e + self.extra
        norm = float(np.linalg.norm(e))
        return ControlStep(main + self.secondary, main, self.secondary, self.g, DenseProjector(np.eye(N)), norm,
                           0.0, 0.0, 0.0, 0.5, False)  # fmt: skip


def _loop(plant, controller, **kwargs):
    kwargs = {"dt_s": 1.0, "max_iterations": 50, "tolerance": 1e-3, **kwargs}
    return ServoLoop(plant, controller, Task(), **kwargs)


E0 = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]


# --- an occluder in view ---------------------------------------------------------------------------------------


def test_with_an_occluder_in_view_the_controller_gets_every_measurement_and_the_margin_is_recorded():
    # Iteration 0 sees the occluder (margins 3, 1.5, 2 px), iteration 1 does not (occlusion None).
    margins = ImageMargins(np.array([3.0, 1.5, 2.0]), np.zeros((3, N)), np.zeros(3))
    J_cam = 2.0 * np.eye(N)
    plant = Plant(E0, J_cam=J_cam, occlusions=[margins, None])
    spy = Spy()
    traj = _loop(plant, spy, max_iterations=2).run()
    # The controller gets the iteration's whole measurement in its context (and k, dt): the occlusion margins
    # while in view, None after. J = L·J_cam = 2L by hand.
    (e0, J0, ctx0), (_, _, ctx1) = spy.calls
    np.testing.assert_array_equal(e0, E0)
    np.testing.assert_array_equal(J0, 2.0 * Task.L)
    np.testing.assert_array_equal(ctx0.q, 0.1 + np.array(E0))
    assert ctx0.measurement is plant.measured[0] and ctx1.measurement is plant.measured[1]
    assert ctx0.J_cam is J_cam and ctx0.proximity is plant.measured[0].proximity and ctx0.occlusion is margins
    assert ctx1.occlusion is None  # no occluder in view
    assert (ctx0.k, ctx1.k, ctx0.dt_s) == (0, 1, 1.0) and ctx0.kinematics is None
    # The margin column: the smallest margin, 1.5 px, then NaN while not in view. Kills `column_names` 16 (the
    # column unnamed), `TrajectoryRecorder.__init__` 5, 8 (built without the occluder), 90, 91 (its column not
    # looked up), `record` 35–40 (the margin None / always NaN / never NaN / the test inverted), `ServoLoop.run`
    # 29, 34 (the recorder not told of the occluder).
    assert traj.columns[-1] == OCCLUSION_MARGIN
    margin = traj[OCCLUSION_MARGIN]
    assert margin[0] == 1.5 and math.isnan(margin[1]) and margin.shape == (2,)


# --- the guard reads every component of the twist -----------------------------------------------------------


def _reason(command, **bounds):
    plant = Plant(E0)
    traj = _loop(plant, Spy(np.add(command, [0.5, 0, 0, 0, 0, 0])), **bounds).run()  # + 0.5: cancels −0.5·e
    return traj.stop_reason, plant.applied


def test_a_linear_speed_along_y_alone_is_bounded():
    # ‖v‖ = 11 m/s along y only. Kills `step` 58 (v² = vx² − vy² + vz²: −121 passes the bound).
    reason, applied = _reason([0, 11.0, 0, 0, 0, 0], max_command_linear_speed_mps=10.0)
    assert reason is not None and reason.startswith("runaway command at iteration 0: ‖v‖ = 11 m/s > 10 m/s")
    assert applied == 0


def test_an_angular_speed_along_y_or_z_alone_is_bounded():
    # ‖ω‖ = 2 rad/s = 114.6 deg/s > 1 rad/s = 57.30 deg/s along y, then along z. Kills `step` 63 (ω² = ωx² − ωy² +
    # ωz²) and 62 (ω² = ωx² + ωy² − ωz²).
    for command in ([0, 0, 0, 0, 2.0, 0], [0, 0, 0, 0, 0, 2.0]):
        reason, applied = _reason(command, max_command_angular_speed_rad_s=1.0)
        assert reason is not None and reason.startswith("runaway command at iteration 0: ‖ω‖ = 115 deg/s > 57.3 deg/s")
        assert applied == 0


@pytest.mark.filterwarnings("error::RuntimeWarning")  # the message's ‖v‖ must not overflow either
def test_a_finite_command_whose_square_overflows_is_a_runaway_not_a_non_finite_one():
    # v_x = 1e200 m/s is finite, v_x² overflows to inf: the command is finite, so it is the speed bound that
    # stops it. Kills `step` 67 (`and` → `or`: any non-finite square taken for a non-finite command). The
    # message names the speed itself (hypot), not "inf m/s".
    reason, applied = _reason([1e200, 0, 0, 0, 0, 0], max_command_linear_speed_mps=10.0)
    assert reason is not None and reason.startswith("runaway command at iteration 0: ‖v‖ = 1e+200 m/s > 10 m/s")
    assert applied == 0


def test_a_nan_in_the_linear_part_alone_is_a_non_finite_command():
    # v_x = NaN, ω = 0 (finite): still a non-finite command, never applied. Kills `step` 69 (the command taken
    # as finite when either square is finite: NaN > bound is False, so nothing else would stop it).
    reason, applied = _reason([np.nan, 0, 0, 0, 0, 0])
    assert reason == "non-finite command at iteration 0" and applied == 0


# --- the secondary measures and twists of a row ----------------------------------------------------------------


def test_without_g_or_with_g_zero_every_secondary_measure_is_zero():
    # No secondary task (g None), then a task asking nothing (g = 0): ratio, fraction and ‖g‖ are all 0, not 0/0
    # nor 1. Kills `_secondary_measures` 3, 4, 11, 12 (the fraction or ‖g‖ of those cases 1.0).
    for g in (None, np.zeros(N)):
        traj = _loop(Plant(E0), Spy(g=g), max_iterations=1).run()
        for column in ("pg_norm_ratio", "pg_along_g", "g_norm"):
            assert traj[column][0] == 0.0, (g, column)


def test_a_saturated_free_camera_row_scales_the_secondary_twist():
    # g = (0, 0.2, 0, …), P g = (0, 0.1, 0.1, 0, …) (a stand-in projector's output); the plant scales by 0.5.
    # Secondary twist = 0.5·P g = (0, 0.05, 0.05, 0, …). Kills `_twists` 5 (`scale / q̇_sec`: 0.5/0 = inf).
    # By hand: ‖P g‖/‖g‖ = (0.1·√2)/0.2 = √2/2, (P g)·g/‖g‖² = 0.02/0.04 = 0.5, ‖g‖ = 0.2.
    secondary = [0, 0.1, 0.1, 0, 0, 0]
    traj = _loop(Plant(E0, scale=0.5), Spy(secondary=secondary, g=[0, 0.2, 0, 0, 0, 0]), max_iterations=1).run()
    np.testing.assert_allclose(traj.twist("sec_")[0], [0, 0.05, 0.05, 0, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(traj["pg_norm_ratio"][0], math.sqrt(2.0) / 2.0, rtol=1e-15)
    np.testing.assert_allclose(traj["pg_along_g"][0], 0.5, rtol=1e-15)
    np.testing.assert_allclose(traj["g_norm"][0], 0.2, rtol=1e-15)


def test_the_runaway_message_names_a_speed_along_z_alone():
    # ‖(0, 0, 20)‖ = 20 m/s: every component enters the norm of the message. Kills `_runaway_reason` 8
    # (hypot of v_x, v_y only, which would print 0 m/s).
    reason, applied = _reason([0, 0, 20.0, 0, 0, 0], max_command_linear_speed_mps=10.0)
    assert reason is not None and reason.startswith("runaway command at iteration 0: ‖v‖ = 20 m/s > 10 m/s")
    assert applied == 0
