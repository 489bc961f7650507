"""The redundancy controller: one main-task law, one projector, a gain schedule and secondary tasks.

    q̇ = q̇_main + P · Σ g_j

with q̇_main ∈ {q̇_e (eq 2), q̇_‖e‖ (eq 10), q̇_λ (eq 27)} and P ∈ {P_e (eq 2), P_‖e‖ (eq 9), P_λ (eq 24)}.
The paper's schemes are combinations: eq 29 is (classic law, switched projector); eq 31 adds the β gain
schedule (eq 30). :meth:`RedundancyController.compute` is a pure function of (e, J, context): it
returns every intermediate quantity so that the loop can log it and tests can check it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vsredund.config.enums import Law, Projector
from vsredund.config.sections import ControllerConfig
from vsredund.control.context import Context
from vsredund.control.gains import scheduled_gain
from vsredund.control.laws import blend_law, norm_law_from
from vsredund.control.linalg import as_matrix, as_vector, pinv_factors
from vsredund.control.projectors import Projection, ProjectorTerms, norm_denominator
from vsredund.control.secondary import SecondaryTask, TaskContext, combined_velocity
from vsredund.control.switching import switch_weight


class ControlStep(NamedTuple):
    """Everything one control evaluation produced (joint space; for the free camera, the twist). Made every
    iteration: a NamedTuple, immutable and several times cheaper to build than a frozen dataclass."""

    qdot: NDArray[np.float64]  # total command q̇_main + P g
    qdot_main: NDArray[np.float64]
    qdot_secondary: NDArray[np.float64]  # P g (zeros without a secondary task)
    g: NDArray[np.float64] | None  # unprojected secondary motion, None without a secondary task
    projection: Projection  # P as a map g ↦ P·g (ProjectorTerms: its factors); `projector` forms the matrix
    error_norm: float
    switch_weight: float  # λ̄(‖e‖), eq 25
    law_weight: float  # weight of q̇_‖e‖ in the law actually used (1 norm, 0 classic, λ̄ blend)
    projector_weight: float  # weight of P_‖e‖ in the projector actually used
    gain: float  # λ of this iteration after the schedule
    degenerate: bool  # e = 0 or e ∈ Ker(Jᵀ): the norm law / operator fell back to the classical one

    @property
    def projector(self) -> NDArray[np.float64]:
        """The n×n projector P of this iteration (eq 2, 9 or 24), formed at each read (the loop only needs
        P·g, so nothing forms it unless a recorder or a test asks)."""
        return self.projection.matrix()


@dataclass
class RedundancyController:
    """q̇ = q̇_main + P·Σg for one configuration and its secondary tasks (validated when built)."""

    config: ControllerConfig
    tasks: Sequence[SecondaryTask] = field(default_factory=tuple)
    # False for the servo loop, which builds e and J itself: the checks then happen once, when the loop is
    # built (a non-finite value gives a non-finite q̇, which the loop stops on), not at every iteration
    check_inputs: bool = True

    def __post_init__(self) -> None:
        # Law and projector weights fixed by the configuration (None: λ̄ of the iteration, eq 24/27).
        cfg = self.config
        self._law_weight = {Law.CLASSIC: 0.0, Law.NORM: 1.0, Law.BLEND: None}[cfg.law]
        self._projector_weight = {Projector.CLASSIC: 0.0, Projector.NORM: 1.0, Projector.SWITCHED: None}[cfg.projector]

    def compute(self, e: NDArray[np.float64], J: NDArray[np.float64], ctx: Context | None = None) -> ControlStep:
        """One evaluation of q̇ = q̇_main + P g for error e (k) and task Jacobian J (k×n); shapes and
        finiteness checked unless the controller was built with ``check_inputs=False``. The iteration's
        :class:`Context` (q, J_cam, the plant's robot–obstacle distances, the occluder's image margins, the
        poses and the arm's kinematics) is passed on to the secondary tasks; None: no plant (q = 0)."""
        if self.check_inputs:
            e = as_vector(e, "e")
            J = as_matrix(J, "J", rows=e.shape[0])
        cfg = self.config
        n = J.shape[1]

        error_norm = math.sqrt(e.dot(e))  # ndarray.dot: the same product as @, without matmul's dispatch
        weight = switch_weight(error_norm, cfg.e0, cfg.e1, cfg.switch)
        gain = scheduled_gain(cfg.gain_schedule, cfg.gain, error_norm, weight)
        law_weight = weight if self._law_weight is None else self._law_weight
        projector_weight = weight if self._projector_weight is None else self._projector_weight

        Jt_e, denominator, degenerate = norm_denominator(e, J, error_norm)
        if degenerate:
            # Section II: eq 6, 9, 10 are singular at e = 0 and on Ker(Jᵀ); use the classical ones.
            law_weight = projector_weight = 0.0

        # J⁺ (eq 2) as its SVD factors, only when the classical law or P_e takes part
        U_r, inv_sigma, Vt_r = pinv_factors(J) if (law_weight < 1.0 or projector_weight < 1.0) else _NO_FACTORS

        # eq 2: −λ J⁺e = −λ V_r Σ_r⁻¹ U_rᵀ e, as vector–matrix products (eᵀU_r = (U_rᵀe)ᵀ)
        qdot_classic = (e.dot(U_r) * inv_sigma).dot(Vt_r) * -gain if law_weight < 1.0 else None
        qdot_norm = norm_law_from(gain, e, Jt_e, denominator) if law_weight > 0.0 else None
        if qdot_norm is None:
            assert qdot_classic is not None
            qdot_main = qdot_classic
        elif qdot_classic is None:
            qdot_main = qdot_norm
        else:
            qdot_main = blend_law(law_weight, qdot_norm, qdot_classic)

        terms = ProjectorTerms(projector_weight, Vt_r, Jt_e, denominator)
        g = None
        if self.tasks:
            # the n×n P is formed only if a task reads ctx.projector (the iterative joint-limit scheme);
            # positional, in the field order of TaskContext (q, J_cam, qdot_main, projection, proximity,
            # occlusion, context)
            if ctx is None:
                task_ctx = TaskContext(np.zeros(n), None, qdot_main, terms)
            else:
                m = ctx.measurement
                q = m.q
                q_vec = np.zeros(n) if q is None else q
                task_ctx = TaskContext(q_vec, m.J_cam, qdot_main, terms, m.proximity, m.occlusion, ctx)
            g = combined_velocity(self.tasks, task_ctx)
        qdot_secondary = np.zeros(n) if g is None else terms.apply(g)
        # positional, in the field order of ControlStep (the loop builds one per iteration)
        return ControlStep(
            qdot_main + qdot_secondary,
            qdot_main,
            qdot_secondary,
            g,
            terms,
            error_norm,
            weight,
            law_weight,
            projector_weight,
            gain,
            degenerate,
        )


# stand-in factors when neither the classical law nor P_e is used (their products are never evaluated)
_NO_FACTORS = (np.empty((0, 0)), np.empty(0), np.empty((0, 0)))
