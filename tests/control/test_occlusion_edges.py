"""Occlusion avoidance (control/occlusion.py) at its edges: the in-view test at its exact boundaries, a feature
at the very centre of the occluder's image, the point rows against eq 11 written out by hand, the proximity's
fields, and every bad input refused by name. Written for the mutation run (tests/MUTATION.md): each test names
the mutants it kills. The numbers are powers of two where a boundary is tested, so that the boundary is hit
exactly in floating point."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.control.context import ImageMargins
from vsredund.control.occlusion import (
    OcclusionAvoidance,
    _point_rows,
    min_margin,
    occluder_in_view,
    occlusion_image_margins,
    occlusion_margins,
)

# f = 256 px, a disc of radius 1/8 m at 1/2 m: its image radius is 256·(1/8)/(1/2) = 64 px exactly
F_PX, R_M, Z_M = 256.0, 0.125, 0.5
W_PX, H_PX = 320, 240  # half sizes 160 and 120 px


def in_view(u_px: float, v_px: float) -> bool:
    """The disc whose image centre is at (u, v) px from the principal point (X = u·Z/f: exact here)."""
    return occluder_in_view(np.array([u_px * Z_M / F_PX, v_px * Z_M / F_PX, Z_M]), R_M, F_PX, W_PX, H_PX)


def test_in_view_when_the_image_circle_overlaps_the_image_and_not_when_it_only_touches_it() -> None:
    # overlap along u: |u| < 160 + 64 = 224 (kills occluder_in_view 11: ρ = f·r·Z_c, 25: 160 − ρ, 27: w/3)
    assert in_view(200.0, 0.0)
    assert in_view(-200.0, 0.0)
    assert not in_view(230.0, 0.0)  # kills 26 (w·2)
    assert not in_view(224.0, 0.0)  # tangent to the border: hides nothing (kills 24, `<` → `<=`)
    # along v: |v| < 120 + 64 = 184 (kills 30: 120 − ρ, 32: h/3)
    assert in_view(0.0, 170.0)
    assert not in_view(0.0, 200.0)  # kills 18 (v = f·Y·Z_c) and 31 (h·2)
    assert not in_view(0.0, 184.0)  # kills 29
    assert in_view(-150.0, -150.0)  # a corner: both rectangles' bands overlap


def test_in_view_at_the_depth_and_image_radius_limits() -> None:
    # image radius r/Z_c = 1 exactly (45°) is still modelled; above it the disc is beside the camera (kills 8)
    assert occluder_in_view(np.array([0.0, 0.0, 0.25]), 0.25, F_PX, W_PX, H_PX)
    # on the optical axis and closer than its radius: r/Z_c = 2, not in view (kills 7: r·Z_c)
    assert not occluder_in_view(np.array([0.0, 0.0, 0.005]), 0.01, F_PX, W_PX, H_PX)
    # the centre exactly at the minimum depth 1e-6 m is not in front (kills 6, `>` → `>=`)
    assert not occluder_in_view(np.array([0.0, 0.0, 1e-6]), 1e-7, F_PX, W_PX, H_PX)
    assert occluder_in_view(np.array([0.0, 0.0, 2e-6]), 1e-7, F_PX, W_PX, H_PX)


def test_point_rows_are_eq_11_written_out() -> None:
    """x = 1/2, y = −1/4, Z = 2 by hand: rows [−1/2, 0, 1/4, −1/8, −5/4, −1/4] and [0, −1/2, −1/8, 17/16, 1/8,
    −1/2] (kills _point_rows 3, 8, 10, 14: the constants 0 and 1 of eq 11, which cancel in the margin's
    L(p_j) − L(c) and so are invisible to every margin test)."""
    expected = np.array(
        [
            [-0.5, 0.0, 0.25, -0.125, -1.25, -0.25],
            [0.0, -0.5, -0.125, 1.0625, 0.125, -0.5],
        ]
    )
    np.testing.assert_array_equal(_point_rows(0.5, -0.25, 0.5), expected)


def test_a_feature_at_the_very_centre_of_the_image_circle() -> None:
    """At c the margin is −f·ρ and its gradient direction n is undefined: any unit vector is taken. With the
    feature at the same (x, y) as c but at depth Z_j, L(p_j) − L(c) has only translational entries, with
    k = 1/Z_j − 1/Z_c: row[:2] = −f·k·n, row[2] = f·(k·(x, y)·n − ρ/Z_c), row[3:] = −f·(ρ·y_c, −ρ·x_c, 0).
    Kills occlusion_margins 91, 95 (no fallback normal: uninitialised), 96, 104 (0/0 = nan at the centre),
    101, 102 (a fallback that is not a unit vector)."""
    C = np.array([0.1, 0.05, 0.25])  # 1/Z_c = 4 exactly, so c = 4·(X_c, Y_c) is the same float as the code's
    xc, yc, rho, k = 0.1 * 4.0, 0.05 * 4.0, R_M * 4.0, 1.0 / 0.5 - 4.0
    margin, rows, _ = occlusion_margins(np.array([xc, yc]), np.array([0.5]), C, R_M, F_PX)
    assert margin[0] == pytest.approx(-F_PX * rho)
    assert np.all(np.isfinite(rows))
    n = -rows[0, :2] / (F_PX * k)
    assert np.linalg.norm(n) == pytest.approx(1.0)
    assert rows[0, 2] == pytest.approx(F_PX * (k * (xc * n[0] + yc * n[1]) - rho * 4.0))
    np.testing.assert_allclose(rows[0, 3:], -F_PX * np.array([rho * yc, -rho * xc, 0.0]), atol=1e-12)


def test_the_image_margins_carry_the_margins_the_drift_and_one_label_per_feature() -> None:
    """Kills occlusion_image_margins 7, 13 (the occluder's velocity not handed on), 25, 27, 28, 32 (fields)."""
    s = np.array([0.1, 0.0, -0.1, 0.05])
    Z = np.array([0.6, 0.5])
    C, u = np.array([0.0, 0.0, 0.25]), np.array([0.02, -0.01, 0.03])
    J_cam = np.arange(12.0).reshape(6, 2) / 10.0
    margin, rows, drift = occlusion_margins(s, Z, C, 0.01, F_PX, u)
    assert np.any(drift != 0.0)
    prox = occlusion_image_margins(s, Z, C, 0.01, F_PX, J_cam, u)
    np.testing.assert_array_equal(prox.margin_px, margin)
    np.testing.assert_array_equal(prox.drift_px_s, drift)
    np.testing.assert_allclose(prox.margin_jacobian, rows @ J_cam)
    assert prox.labels == ("feature 0 and the occluder", "feature 1 and the occluder")


def test_min_margin() -> None:
    """Kills min_margin 1–5 (which no test ran)."""
    assert min_margin(None) is None
    empty = ImageMargins(margin_px=np.zeros(0), margin_jacobian=np.zeros((0, 6)), drift_px_s=np.zeros(0))
    assert min_margin(empty) is None
    one = ImageMargins(margin_px=np.array([12.5]), margin_jacobian=np.zeros((1, 6)), drift_px_s=np.zeros(1))
    assert min_margin(one) == 12.5
    three = ImageMargins(
        margin_px=np.array([30.0, -2.0, 7.0]), margin_jacobian=np.zeros((3, 6)), drift_px_s=np.zeros(3)
    )
    assert min_margin(three) == -2.0


S, Z, C = np.array([0.1, 0.0, -0.1, 0.05]), np.array([0.6, 0.5]), np.array([0.0, 0.0, 0.25])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"s": np.zeros((2, 2))}, r"^s must be a 1-D vector"),  # occlusion_margins 3, 6, 7
        ({"Z_m": np.zeros((2, 1))}, r"^Z_m must be a 1-D vector"),  # 14, 19–21
        ({"Z_m": np.ones(3)}, r"^Z_m must have 2 components"),  # 15, 17, 18
        ({"center_cam_m": np.zeros((3, 1))}, r"^center_cam_m must be a 1-D vector"),  # 24, 29, 30
        ({"center_cam_m": np.array([0.0, 0.0, 0.25, 1.0])}, r"^center_cam_m must have 3 components"),  # 25, 27, 28
        ({"center_cam_m": np.array([0.0, 0.0, -0.2])}, r"^the occluder's centre .* Z_c = -0\.2 m"),  # 35, 36
        ({"center_cam_m": np.array([0.0, 0.0, 1e-6])}, r"in front of the camera"),  # 34 (`>` → `>=`)
        ({"radius_m": 0.0}, r"^radius_m and focal_px must be > 0, got 0\.0 and 256\.0"),  # 39, 43
        ({"focal_px": 0.0}, r"^radius_m and focal_px must be > 0"),  # 38 (`and` → `or`), 41
        ({"velocity_cam_m_s": np.zeros((3, 1))}, r"^velocity_cam_m_s must be a 1-D vector"),  # 132, 137, 138
        ({"velocity_cam_m_s": np.zeros(4)}, r"^velocity_cam_m_s must have 3 components"),  # 133, 135, 136
    ],
)
def test_bad_inputs_are_refused_by_name(kwargs, message) -> None:
    args = {"s": S, "Z_m": Z, "center_cam_m": C, "radius_m": 0.01, "focal_px": F_PX, **kwargs}
    with pytest.raises(ValueError, match=message):
        occlusion_margins(**args)


def test_a_focal_length_below_one_pixel_is_accepted() -> None:
    """Any f > 0 is a focal length (kills occlusion_margins 42, `f > 0` → `f > 1`)."""
    margin, _, _ = occlusion_margins(S, Z, C, 0.01, 0.5)
    assert np.all(np.isfinite(margin))


def test_J_cam_must_have_six_rows_named() -> None:
    """Kills occlusion_image_margins 16, 17, 20–23."""
    with pytest.raises(ValueError, match=r"^J_cam must have 6 rows"):
        occlusion_image_margins(S, Z, C, 0.01, F_PX, np.zeros((5, 7)))


@pytest.mark.parametrize(
    ("safe", "critical"),
    [(40.0, 0.0), (15.0, 15.0), (np.inf, 15.0)],  # __post_init__ 3, 5, 7: the band law's own check would
)  # refuse them too, but naming d_critical_m / d_safe_m, not the occlusion task's keys
def test_bad_margins_are_refused_with_the_occlusion_names(safe, critical) -> None:
    # anchored: kills __post_init__ 9 (the message's text)
    with pytest.raises(ValueError, match=r"^0 < margin_critical_px < margin_safe_px < inf is required"):
        OcclusionAvoidance(safe, critical)


def test_the_band_law_gets_every_parameter() -> None:
    """A critical margin below 1 px is valid (kills __post_init__ 2); the band law is built with the given
    recovery gain and pivot floor (kills 27, 28)."""
    task = OcclusionAvoidance(40.0, 0.5, lambda_tune=0.4, recovery_gain_per_s=3.0, pivot_floor=0.05)
    band = task.band
    assert (band.d_safe_m, band.d_critical_m) == (40.0, 0.5)
    assert (band.lambda_tune, band.recovery_gain_per_s, band.pivot_floor) == (0.4, 3.0, 0.05)
