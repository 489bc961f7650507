"""Input checks and edge inputs of control/: each bad value is refused with a message naming it, each
edge value that is valid is accepted (found by mutation: these boundaries had no test)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from vsredund.control import Context, ControllerConfig, GainSchedule, Law, Projector, RedundancyController, pinv
from vsredund.control.context import ImageMargins
from vsredund.control.linalg import as_matrix, as_vector
from vsredund.control.projectors import norm_denominator
from vsredund.control.secondary import Proximity, TaskContext


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"e0": 0.1, "e1": math.inf}, r"^\[controller\] e1 must be a finite number, got inf$"),
        ({"e0": math.nan, "e1": 0.3}, r"^\[controller\] e0 must be a finite number, got nan$"),
        ({"e0": -0.1, "e1": 0.3}, r"^\[controller\] e0 must be >= 0, got -0.1$"),  # kills `>=` → `>`
        ({"e0": 0.2, "e1": 0.2}, r"^\[controller\] e0 must be < e1, got e0 = 0.2, e1 = 0.2$"),  # `<` → `<=`
        ({"gain": 0.0}, r"^\[controller\] gain must be > 0, got 0.0$"),  # kills `> 0` → `>= 0`
        ({"gain": math.inf}, r"^\[controller\] gain must be a finite number, got inf$"),
    ],
)
def test_bad_configuration_is_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ControllerConfig(**kwargs)


def test_zero_e0_is_valid():
    """e0 = 0 is allowed (eq 25 then switches back only at e = 0). Kills: `e0 < 0` → `e0 <= 0`."""
    assert ControllerConfig(e0=0.0, e1=0.1).e0 == 0.0


def test_strings_become_enum_members():
    """A config read from TOML carries strings; the dataclass turns them into the enums the code compares by
    identity (gains.scheduled_gain uses `is`). Kills: any of the three conversions dropped or misnamed."""
    cfg = ControllerConfig(law="norm", projector="classic", gain_schedule="error-norm")
    assert cfg.law is Law.NORM
    assert cfg.projector is Projector.CLASSIC
    assert cfg.gain_schedule is GainSchedule.ERROR_NORM


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: as_vector(np.zeros((2, 2)), "e"), r"e must be a 1-D vector, got an array of shape \(2, 2\)"),
        (lambda: as_vector(np.zeros(3), "e", size=4), r"e must have 4 components, got 3"),
        (lambda: as_vector([1.0, math.inf], "e"), r"e must be finite"),
        (lambda: as_matrix(np.zeros(3), "J"), r"J must be a 2-D matrix, got an array of shape \(3,\)"),
        (lambda: as_matrix(np.zeros((2, 3)), "J", rows=4), r"J must have 4 rows, got shape \(2, 3\)"),
        (lambda: as_matrix(np.zeros((2, 3)), "J_cam", cols=4), r"J_cam must have 4 columns, got shape \(2, 3\)"),
        (lambda: as_matrix([[math.nan]], "J"), r"J must be finite"),
    ],
)
def test_bad_arrays_are_refused_by_name(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_checked_arrays_are_float64():
    """Integer input comes back as float64 (the laws divide by it). Kills: the dtype argument dropped."""
    assert as_vector([1, 2], "e").dtype == np.float64
    assert as_matrix([[1, 2]], "J").dtype == np.float64


def test_pinv_of_empty_tasks_has_the_transposed_shape():
    """k×0 and 0×n Jacobians (no joints, no features) give an n×k J⁺ of zeros."""
    assert pinv(np.zeros((8, 0))).shape == (0, 8)
    assert pinv(np.zeros((0, 6))).shape == (6, 0)


def test_unit_error_is_regular():
    """‖e‖ = 1 exactly with e in range(J) is not degenerate. Kills: `e_norm == 0` → `e_norm == 1`."""
    J = np.vstack([np.eye(6), np.zeros((2, 6))])
    e = np.zeros(8)
    e[0] = 1.0
    assert norm_denominator(e, J)[2] is False


def test_zero_jacobian_falls_back_without_nan():
    """J = 0: eᵀJJᵀe = 0 and the scale-free threshold is 0 as well, so the test must be `≤`, not `<`,
    or eq 10 divides 0 by 0. The classical fallback sends q̇ = −λJ⁺e = 0 and P_e = I."""
    J = np.zeros((8, 6))
    e = np.full(8, 0.1)
    assert norm_denominator(e, J)[2] is True
    step = RedundancyController(ControllerConfig(law="norm", projector="norm")).compute(e, J)
    assert step.degenerate
    np.testing.assert_array_equal(step.qdot, np.zeros(6))
    np.testing.assert_array_equal(step.projector, np.eye(6))


@dataclass
class RecordingTask:
    """A secondary task that records the context it was given and proposes a fixed g."""

    g: np.ndarray
    seen: list[TaskContext] = field(default_factory=list)

    def joint_velocity(self, ctx: TaskContext) -> np.ndarray:
        self.seen.append(ctx)
        return self.g


@dataclass
class ProjectorReader:
    """A secondary task that reads the n×n projector (as the iterative joint-limit scheme does)."""

    g: np.ndarray
    seen: list[np.ndarray] = field(default_factory=list)

    def joint_velocity(self, ctx: TaskContext) -> np.ndarray:
        self.seen.append(ctx.projector)
        return self.g


@pytest.mark.parametrize("with_q", [True, False])
def test_tasks_see_this_iterations_context(with_q):
    """The task sees q (zeros when the plant has none), J_cam, this iteration's q̇_main and the projector
    that will filter its g. Kills: any TaskContext field wired to None or to a default."""
    rng = np.random.default_rng(4)
    J, e = rng.normal(size=(8, 7)), rng.normal(size=8)
    q, J_cam = rng.normal(size=7), rng.normal(size=(6, 7))
    task = RecordingTask(rng.normal(size=7))
    cfg = ControllerConfig(law="blend", projector="switched", e0=0.1, e1=10.0)
    context = Context.of(q=q if with_q else None, J_cam=J_cam, T_cam_target=np.eye(4))
    step = RedundancyController(cfg, [task]).compute(e, J, context)
    (ctx,) = task.seen
    np.testing.assert_array_equal(ctx.q, q if with_q else np.zeros(7))
    assert ctx.J_cam is J_cam and ctx.context is context  # the whole iteration: poses, kinematics, k, dt
    np.testing.assert_array_equal(ctx.qdot_main, step.qdot_main)
    np.testing.assert_array_equal(ctx.projector, step.projector)
    np.testing.assert_array_equal(step.g, task.g)


@pytest.mark.parametrize("law", list(Law))
@pytest.mark.parametrize("projector", list(Projector))
def test_fallback_evaluates_nothing_singular(law, projector):
    """At e = 0 every combination falls back without evaluating eq 6/9/10 (no 0/0, even discarded).
    Kills: the norm law or P_‖e‖ computed whatever its weight (`> 0` → `>= 0`, `or True`)."""
    with np.errstate(all="raise"):
        cfg = ControllerConfig(law=law, projector=projector)
        step = RedundancyController(cfg, [RecordingTask(np.ones(6))]).compute(np.zeros(8), np.eye(8, 6))
    assert step.degenerate
    np.testing.assert_array_equal(step.qdot_main, np.zeros(6))
    np.testing.assert_array_equal(step.projector, np.zeros((6, 6)))  # P_e of a full-column-rank J


@pytest.mark.parametrize("law", list(Law))
@pytest.mark.parametrize("projector", list(Projector))
def test_fallback_with_a_rank_deficient_J_evaluates_nothing_singular(law, projector):
    """The same at e = 0 with a 6×7 J = [I_6 0] (rank 6 < 7): P_e = I − J⁺J = diag(0, …, 0, 1) is not zero, so
    P·g takes the blend path rather than the full-rank shortcut, and a task reading P forms the matrix.
    P_e g for g = 1 is (0, …, 0, 1) by hand. Kills: P_‖e‖ g or P_‖e‖ formed at λ̄ = 0 (`w > 0` → `w >= 0`,
    `or True` in ProjectorTerms.apply and .matrix): 0/0 with the denominator eᵀJJᵀe = 0."""
    P_e = np.zeros((7, 7))
    P_e[6, 6] = 1.0
    reader = ProjectorReader(np.ones(7))
    with np.errstate(all="raise"):
        cfg = ControllerConfig(law=law, projector=projector)
        step = RedundancyController(cfg, [reader]).compute(np.zeros(6), np.eye(6, 7))
    assert step.degenerate
    np.testing.assert_array_equal(step.qdot_secondary, P_e[6])
    np.testing.assert_array_equal(reader.seen, [P_e])


def test_tasks_see_the_plants_proximity_and_occlusion():
    """Kills: TaskContext built with proximity or occlusion None, or with occlusion in proximity's place."""
    rng = np.random.default_rng(5)
    J, e = rng.normal(size=(8, 7)), rng.normal(size=8)
    near = Proximity(np.array([0.2]), rng.normal(size=(1, 7)), np.zeros(1), ("link / obstacle #1",))
    margins = ImageMargins(np.array([30.0, 12.0]), rng.normal(size=(2, 7)), np.zeros(2))
    task = RecordingTask(np.zeros(7))
    RedundancyController(ControllerConfig(), [task]).compute(e, J, Context.of(proximity=near, occlusion=margins))
    (ctx,) = task.seen
    assert ctx.proximity is near and ctx.occlusion is margins


@pytest.mark.parametrize(
    ("e", "J", "message"),
    [
        (np.array([np.nan, 0.0]), np.eye(2), r"^e must be finite"),
        (np.zeros((2, 1)), np.eye(2), r"^e must be a 1-D vector"),
        (np.zeros(3), np.eye(2), r"^J must have 3 rows"),
    ],
)
def test_compute_names_its_argument(e, J, message):
    """Anchored: "None must be finite" contains "e must be finite". Kills: the names passed as None."""
    with pytest.raises(ValueError, match=message):
        RedundancyController(ControllerConfig()).compute(e, J)
