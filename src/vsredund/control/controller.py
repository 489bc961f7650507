"""The redundancy controller: one main-task law, one projector, a gain schedule and secondary tasks.

    q̇ = q̇_main + P · Σ g_j

with q̇_main ∈ {q̇_e (eq 2), q̇_‖e‖ (eq 10), q̇_λ (eq 27)} and P ∈ {P_e (eq 2), P_‖e‖ (eq 9), P_λ (eq 24)}.
The paper's schemes are combinations: eq 29 is (classic law, switched projector); eq 31 adds the β gain
schedule (eq 30). :meth:`RedundancyController.compute` is a pure function of (e, J, q, J_cam): it
returns every intermediate quantity so that the loop can log it and tests can check it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from vsredund.config.enums import Law, Projector
from vsredund.config.sections import ControllerConfig
from vsredund.control.gains import scheduled_gain
from vsredund.control.laws import blend_law, classic_law, norm_law_from
from vsredund.control.linalg import as_matrix, as_vector, pinv
from vsredund.control.projectors import (
    classic_projector,
    norm_denominator,
    norm_projector_from,
    switched_projector,
)
from vsredund.control.secondary import Proximity, SecondaryTask, TaskContext, combined_velocity
from vsredund.control.switching import switch_weight


@dataclass(frozen=True)
class ControlStep:
    """Everything one control evaluation produced (joint space; for the free camera, the twist)."""

    qdot: NDArray[np.float64]  # total command q̇_main + P g
    qdot_main: NDArray[np.float64]
    qdot_secondary: NDArray[np.float64]  # P g (zeros without a secondary task)
    g: NDArray[np.float64] | None  # unprojected secondary motion, None without a secondary task
    projector: NDArray[np.float64]
    error_norm: float
    switch_weight: float  # λ̄(‖e‖), eq 25
    law_weight: float  # weight of q̇_‖e‖ in the law actually used (1 norm, 0 classic, λ̄ blend)
    projector_weight: float  # weight of P_‖e‖ in the projector actually used
    gain: float  # λ of this iteration after the schedule
    degenerate: bool  # e = 0 or e ∈ Ker(Jᵀ): the norm law / operator fell back to the classical one


@dataclass
class RedundancyController:
    config: ControllerConfig
    tasks: Sequence[SecondaryTask] = field(default_factory=tuple)

    def compute(
        self,
        e: NDArray[np.float64],
        J: NDArray[np.float64],
        q: NDArray[np.float64] | None = None,
        J_cam: NDArray[np.float64] | None = None,
        proximity: Proximity | None = None,
    ) -> ControlStep:
        """One evaluation of q̇ = q̇_main + P g for error e (k) and task Jacobian J (k×n); ``proximity`` (the
        plant's robot–obstacle distances) is passed on to the secondary tasks."""
        e = as_vector(e, "e")
        J = as_matrix(J, "J", rows=e.shape[0])
        cfg = self.config
        n = J.shape[1]

        error_norm = float(np.linalg.norm(e))
        weight = switch_weight(error_norm, cfg.e0, cfg.e1, cfg.switch)
        gain = scheduled_gain(cfg.gain_schedule, cfg.gain, error_norm, weight)

        law_weight = {Law.CLASSIC: 0.0, Law.NORM: 1.0, Law.BLEND: weight}[cfg.law]
        projector_weight = {Projector.CLASSIC: 0.0, Projector.NORM: 1.0, Projector.SWITCHED: weight}[cfg.projector]

        Jt_e, denominator, degenerate = norm_denominator(e, J)
        if degenerate:
            # Section II: eq 6, 9, 10 are singular at e = 0 and on Ker(Jᵀ); use the classical ones.
            law_weight = projector_weight = 0.0

        J_pinv = pinv(J) if (law_weight < 1.0 or projector_weight < 1.0) else None

        qdot_classic = classic_law(gain, e, J, J_pinv) if law_weight < 1.0 else None
        qdot_norm = norm_law_from(gain, e, Jt_e, denominator) if law_weight > 0.0 else None
        if qdot_norm is None:
            assert qdot_classic is not None
            qdot_main = qdot_classic
        elif qdot_classic is None:
            qdot_main = qdot_norm
        else:
            qdot_main = blend_law(law_weight, qdot_norm, qdot_classic)

        P_classic = classic_projector(J, J_pinv) if projector_weight < 1.0 else None
        P_norm = norm_projector_from(Jt_e, denominator) if projector_weight > 0.0 else None
        if P_norm is None:
            assert P_classic is not None
            P = P_classic
        elif P_classic is None:
            P = P_norm
        else:
            P = switched_projector(projector_weight, P_norm, P_classic)

        g = None
        if self.tasks:
            q_vec = np.zeros(n) if q is None else q
            ctx = TaskContext(q=q_vec, J_cam=J_cam, qdot_main=qdot_main, projector=P, proximity=proximity)
            g = combined_velocity(self.tasks, ctx)
        qdot_secondary = np.zeros(n) if g is None else P @ g
        return ControlStep(
            qdot=qdot_main + qdot_secondary,
            qdot_main=qdot_main,
            qdot_secondary=qdot_secondary,
            g=g,
            projector=P,
            error_norm=error_norm,
            switch_weight=weight,
            law_weight=law_weight,
            projector_weight=projector_weight,
            gain=gain,
            degenerate=degenerate,
        )
