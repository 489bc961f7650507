"""The free-camera servo loop and the redundancy control law, written for numba (scalar loops, no allocation
inside an iteration). The numpy reference (control/, vision/features.py, spatial.py, sim/free_camera.py,
servo.py) is what a reader checks against the paper; this is the same arithmetic, equation for equation,
and a test holds the two to 1e-12 on every free-camera scenario.

Its building blocks are in :mod:`vsredund.kernel.blocks`; integer codes stand for the enums
(:mod:`vsredund.kernel.codes`, mapped in :mod:`vsredund.kernel.adapter`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vsredund.control.linalg import PINV_RCOND
from vsredund.control.projectors import KERNEL_RTOL
from vsredund.kernel.blocks import (
    exp_se3_into,
    interaction_rows,
    scheduled_gain,
    svd_jacobi,
    switch_weight,
)
from vsredund.kernel.codes import (
    CONVERGED,
    DEPTH_CURRENT,
    DEPTH_DESIRED,
    DIVERGED,
    LAW_CLASSIC,
    LAW_NORM,
    NON_FINITE,
    PROJ_CLASSIC,
    PROJ_NORM,
    RAN_OUT,
    RUNAWAY,
    TARGET_LOST,
)
from vsredund.kernel.jit import njit
from vsredund.vision.features import MIN_DEPTH_M

N_SCALARS = 12  # iteration … saturation_scale, then twist, main, sec (6 each), e, s: column_names(k, None)
C_SAT, C_TWIST, C_MAIN, C_SEC, C_E = 11, 12, 18, 24, 30


@njit
def control_law(
    e: NDArray[np.float64],
    J: NDArray[np.float64],
    g: NDArray[np.float64],
    has_g: bool,
    law: int,
    projector: int,
    schedule: int,
    gain0: float,
    e0: float,
    e1: float,
    switch: int,
    work_A: NDArray[np.float64],
    work_V: NDArray[np.float64],
    out_qdot_main: NDArray[np.float64],
    out_qdot_sec: NDArray[np.float64],
    out_scalars: NDArray[np.float64],
) -> None:
    """q̇_main (eq 2, 10 or 27) and P·g (eq 2, 9 or 24) for error e (k), Jacobian J (k×n) and g (n).

    As RedundancyController.compute: the degenerate case (e = 0 or e ∈ Ker(Jᵀ)) falls back to the
    classical law and projector; J⁺ keeps the singular values above 1e-6·σ_max. out_scalars receives
    (‖e‖, λ̄, law weight, projector weight, λ, degenerate, ‖P g‖/‖g‖, (P g)·g/‖g‖², ‖g‖). work_A (k×n),
    work_V (n×n) are scratch.
    """
    k, n = J.shape
    ee = 0.0
    for i in range(k):
        ee += e[i] * e[i]
    error_norm = math.sqrt(ee)
    weight = switch_weight(error_norm, e0, e1, switch)
    gain = scheduled_gain(schedule, gain0, error_norm, weight)
    law_w = 0.0 if law == LAW_CLASSIC else (1.0 if law == LAW_NORM else weight)
    proj_w = 0.0 if projector == PROJ_CLASSIC else (1.0 if projector == PROJ_NORM else weight)

    # Jᵀe, eᵀJJᵀe (eq 6, 9, 10) and the scale-free kernel test of control/projectors.py
    Jt_e = np.empty(n)
    JJ = 0.0
    for j in range(n):
        acc = 0.0
        for i in range(k):
            acc += J[i, j] * e[i]
            JJ += J[i, j] * J[i, j]
        Jt_e[j] = acc
    denominator = 0.0
    for j in range(n):
        denominator += Jt_e[j] * Jt_e[j]
    bound = KERNEL_RTOL * math.sqrt(JJ) * error_norm
    degenerate = error_norm == 0.0 or denominator <= bound * bound
    if degenerate:
        law_w = 0.0
        proj_w = 0.0

    need_pinv = law_w < 1.0 or (has_g and proj_w < 1.0)  # J⁺ only where the law or P·g uses it
    sigma_cut = 0.0
    if need_pinv:
        svd_jacobi(J, work_A, work_V)
        sigma_max = 0.0
        for j in range(n):
            sj = 0.0
            for i in range(k):
                sj += work_A[i, j] * work_A[i, j]
            sigma_max = max(sigma_max, math.sqrt(sj))
        sigma_cut = PINV_RCOND * sigma_max

    # q̇_e = −λ J⁺e (eq 2) with J⁺e = Σ_kept V_j (A_jᵀe)/σ_j²
    for j in range(n):
        out_qdot_main[j] = 0.0
    if law_w < 1.0:
        for j in range(n):
            sj2 = 0.0
            ae = 0.0
            for i in range(k):
                sj2 += work_A[i, j] * work_A[i, j]
                ae += work_A[i, j] * e[i]
            if math.sqrt(sj2) > sigma_cut:
                coef = -gain * (1.0 - law_w) * ae / sj2
                for r in range(n):
                    out_qdot_main[r] += coef * work_V[r, j]
    if law_w > 0.0:  # q̇_‖e‖ = −λ‖e‖²/(eᵀJJᵀe) Jᵀe (eq 10); the blend of eq 27 when 0 < λ̄ < 1
        coef = -gain * ee / denominator * law_w
        for j in range(n):
            out_qdot_main[j] += coef * Jt_e[j]

    # P g = λ̄ P_‖e‖ g + (1 − λ̄) P_e g (eq 24), P_e g = g − Σ_kept V_j V_jᵀ g (eq 2),
    # P_‖e‖ g = g − Jᵀe (eᵀJ g)/(eᵀJJᵀe) (eq 9)
    g_norm2 = 0.0
    sec_norm2 = 0.0
    sec_dot_g = 0.0
    for j in range(n):
        out_qdot_sec[j] = 0.0
    if has_g:
        for j in range(n):
            out_qdot_sec[j] = g[j]
            g_norm2 += g[j] * g[j]
        if proj_w < 1.0:
            for j in range(n):
                sj2 = 0.0
                for i in range(k):
                    sj2 += work_A[i, j] * work_A[i, j]
                if math.sqrt(sj2) > sigma_cut:
                    vg = 0.0
                    for r in range(n):
                        vg += work_V[r, j] * g[r]
                    for r in range(n):
                        out_qdot_sec[r] -= (1.0 - proj_w) * vg * work_V[r, j]
        if proj_w > 0.0:
            jg = 0.0
            for j in range(n):
                jg += Jt_e[j] * g[j]
            coef = proj_w * jg / denominator
            for j in range(n):
                out_qdot_sec[j] -= coef * Jt_e[j]
        for j in range(n):
            sec_norm2 += out_qdot_sec[j] * out_qdot_sec[j]
            sec_dot_g += out_qdot_sec[j] * g[j]
    out_scalars[0] = error_norm
    out_scalars[1] = weight
    out_scalars[2] = law_w
    out_scalars[3] = proj_w
    out_scalars[4] = gain
    out_scalars[5] = 1.0 if degenerate else 0.0
    out_scalars[6] = math.sqrt(sec_norm2) / math.sqrt(g_norm2) if g_norm2 > 0.0 else 0.0
    out_scalars[7] = sec_dot_g / g_norm2 if g_norm2 > 0.0 else 0.0  # (P g)·g / ‖g‖², trajectory.py
    out_scalars[8] = math.sqrt(g_norm2)


@njit
def free_camera_loop(
    T_cam_target0: NDArray[np.float64],
    corners_target: NDArray[np.float64],
    s_star: NDArray[np.float64],
    Z_star: NDArray[np.float64],
    depth_mode: int,
    law: int,
    projector: int,
    schedule: int,
    gain0: float,
    e0: float,
    e1: float,
    switch: int,
    g: NDArray[np.float64],
    has_g: bool,
    max_linear_speed: float,
    max_angular_speed_rad: float,
    max_command_v2: float,
    max_command_w2: float,
    dt_s: float,
    max_iterations: int,
    tolerance: float,
    divergence_factor: float,
    out: NDArray[np.float64],
    out_T: NDArray[np.float64],
    out_L: NDArray[np.float64],
    out_qdot: NDArray[np.float64],
) -> tuple[int, int, int, int]:
    """The whole free-camera run, servo.ServoLoop's iteration rule: measure s at the current pose, compute
    the command, log row k; stop without applying it on a non-finite command, on a runaway command
    (‖v‖² > max_command_v2 or ‖ω‖² > max_command_w2, the squares compared as ServoLoop.step does), when
    ‖e‖ < tolerance (converged), or once ‖e‖ > divergence_factor·max(‖e_0‖, 1e-3); otherwise saturate
    (plant.saturation_scale), move by exp(−v dt) and go on.

    Speeds inf mean "no bound". Rows go into `out` (max_iterations × columns). On return `out_T` holds the
    last pose T_cam_target, `out_L` the last interaction matrix and `out_qdot` the last command, from which
    the adapter words the stop as the numpy loop does. Returns (rows written, outcome code, fallback count,
    first fallback).
    """
    n_pts = corners_target.shape[0]
    kf = 2 * n_pts
    n = 6
    c_s = C_E + kf
    T = T_cam_target0.copy()
    step = np.empty((4, 4))
    T_new = np.empty((4, 4))
    s = np.empty(kf)
    Z = np.empty(n_pts)
    e = np.empty(kf)
    L = np.empty((kf, n))
    L_star = np.zeros((kf, n))
    interaction_rows(s_star, Z_star, L_star, 1.0)
    work_A = np.empty((kf, n))
    work_V = np.empty((n, n))
    qdot_main = np.empty(n)
    qdot_sec = np.empty(n)
    qdot = np.empty(n)
    twist = np.empty(n)
    scalars = np.empty(9)
    fallback_count = 0
    fallback_first = -1
    divergence_bound = np.inf
    outcome = RAN_OUT
    rows = 0
    for k in range(max_iterations):
        # measure: s = (X/Z, Y/Z) of every corner (vision/features.project_points)
        lost = False
        for p in range(n_pts):
            X = corners_target[p, 0] * T[0, 0] + corners_target[p, 1] * T[0, 1] + corners_target[p, 2] * T[0, 2]
            Y = corners_target[p, 0] * T[1, 0] + corners_target[p, 1] * T[1, 1] + corners_target[p, 2] * T[1, 2]
            D = corners_target[p, 0] * T[2, 0] + corners_target[p, 1] * T[2, 1] + corners_target[p, 2] * T[2, 2]
            X += T[0, 3]
            Y += T[1, 3]
            D += T[2, 3]
            Z[p] = D
            if not (D > MIN_DEPTH_M and math.isfinite(X + Y + D)):  # the test of project_points
                lost = True
            else:
                s[2 * p] = X / D
                s[2 * p + 1] = Y / D
        if lost:  # the plant's measure() refuses: no row
            outcome = TARGET_LOST
            break
        if depth_mode == DEPTH_DESIRED:
            L[:, :] = L_star
        else:
            L[:, :] = 0.0
            if depth_mode == DEPTH_CURRENT:
                interaction_rows(s, Z, L, 1.0)
            else:  # ½ (L_s(s, Z) + L_s(s*, Z*))
                interaction_rows(s, Z, L, 0.5)
                for i in range(kf):
                    for j in range(n):
                        L[i, j] += 0.5 * L_star[i, j]
        for i in range(kf):
            e[i] = s[i] - s_star[i]
        control_law(
            e,
            L,
            g,
            has_g,
            law,
            projector,
            schedule,
            gain0,
            e0,
            e1,
            switch,
            work_A,
            work_V,
            qdot_main,
            qdot_sec,
            scalars,
        )
        error_norm = scalars[0]
        if scalars[5] != 0.0:
            fallback_count += 1
            if fallback_first < 0:
                fallback_first = k
        if k == 0:
            divergence_bound = divergence_factor * max(error_norm, 1e-3)
        row = out[k]
        rows = k + 1
        row[0] = k
        row[1] = k * dt_s
        row[2:8] = scalars[:6]
        row[8:11] = scalars[6:9]
        row[C_SAT] = 1.0
        for i in range(kf):
            row[C_E + i] = e[i]
            row[c_s + i] = s[i]
        finite = True
        for j in range(n):
            qdot[j] = qdot_main[j] + qdot_sec[j]
            finite = finite and math.isfinite(qdot[j])
        v2 = qdot[0] * qdot[0] + qdot[1] * qdot[1] + qdot[2] * qdot[2]
        w2 = qdot[3] * qdot[3] + qdot[4] * qdot[4] + qdot[5] * qdot[5]
        if not finite:
            outcome = NON_FINITE
            row[C_SAT] = 0.0
            break
        if v2 > max_command_v2 or w2 > max_command_w2:
            outcome = RUNAWAY
            row[C_SAT] = 0.0
            break
        if error_norm < tolerance:
            outcome = CONVERGED
            for j in range(n):
                row[C_TWIST + j] = qdot[j]
                row[C_MAIN + j] = qdot_main[j]
                row[C_SEC + j] = qdot_sec[j]
            break
        if error_norm > divergence_bound:
            outcome = DIVERGED
            row[C_SAT] = 0.0
            break
        # saturation (plant.saturation_scale): one factor on the whole twist, keeping its direction
        scale = 1.0
        speed = math.sqrt(v2)
        if speed > max_linear_speed:
            scale = max_linear_speed / speed
        speed = math.sqrt(w2)
        if speed > max_angular_speed_rad:
            scale = min(scale, max_angular_speed_rad / speed)
        for j in range(n):
            twist[j] = qdot[j] * scale if scale < 1.0 else qdot[j]
            row[C_TWIST + j] = twist[j]
            row[C_MAIN + j] = scale * qdot_main[j]
            row[C_SEC + j] = scale * qdot_sec[j]
        row[C_SAT] = scale
        # T_cam_target ← exp(v dt)⁻¹ T_cam_target = exp(−v dt) T_cam_target (sim/free_camera.py)
        exp_se3_into(twist, -dt_s, step)
        for i in range(4):
            for j in range(4):
                acc = 0.0
                for m in range(4):
                    acc += step[i, m] * T[m, j]
                T_new[i, j] = acc
        T[:, :] = T_new
    out_T[:, :] = T
    out_L[:, :] = L
    out_qdot[:] = qdot
    return rows, outcome, fallback_count, fallback_first
