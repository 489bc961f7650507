"""The random draws: the pose ball's bounds and distribution, seeded reproducibility, independence of keys."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.spatial import pose_from_vector
from vsredund.sweep.sampling import Choice, PoseBall, Uniform, key_generator, uniform_in_ball

BASE = [-0.1, 0.1, 1.0, 20.0, -10.0, 5.0]


def _angle_deg(R):
    return np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


def test_pose_ball_within_its_radius_and_angle():
    draws = PoseBall(None, 0.05, 10.0).draw(key_generator(3, "camera.start"), 2000, BASE)
    T0 = pose_from_vector(np.array(BASE))
    distances, angles = [], []
    for pose, extra in draws:
        T = pose_from_vector(np.array(pose))
        offset = T[:3, 3] - T0[:3, 3]
        distances.append(np.linalg.norm(offset))
        angles.append(_angle_deg(T[:3, :3] @ T0[:3, :3].T))  # the rotation that took R0 to R
        assert offset == pytest.approx([extra["dx_m"], extra["dy_m"], extra["dz_m"]], abs=1e-12)
        assert angles[-1] == pytest.approx(extra["rotation_deg"], abs=1e-6)
    distances, angles = np.array(distances), np.array(angles)
    assert distances.max() <= 0.05 + 1e-12
    assert angles.max() <= 10.0 + 1e-6
    # uniform in the ball: P(r < R/2) = 1/8; with 2000 draws, 4 sigma = 4 * sqrt(0.125 * 0.875 / 2000) = 0.03
    assert abs(np.mean(distances < 0.025) - 0.125) < 0.03
    assert abs(np.mean(angles < 5.0) - 0.125) < 0.03
    assert distances.max() > 0.049  # the draws fill the ball


def test_uniform_in_ball_is_isotropic():
    points = uniform_in_ball(np.random.default_rng(0), 1.0, 20000)
    assert np.abs(points.mean(axis=0)).max() < 0.02  # sigma of the mean: sqrt(1/5 / 20000) = 0.003
    # each coordinate's variance in the unit ball is 1/5
    assert points.var(axis=0) == pytest.approx([0.2] * 3, abs=0.01)


def test_draws_are_seeded_per_key_and_extend_as_a_prefix():
    ball = PoseBall(None, 0.05, 10.0)
    first = ball.draw(key_generator(7, "camera.start"), 10, BASE)
    again = ball.draw(key_generator(7, "camera.start"), 20, BASE)
    assert again[:10] == first  # raising `runs` keeps the first draws
    assert ball.draw(key_generator(8, "camera.start"), 10, BASE) != first
    gains = Uniform(0.3, 0.8).draw(key_generator(7, "controller.gain"), 1000, None)
    values = np.array([v for v, _ in gains])
    assert values.min() >= 0.3 and values.max() < 0.8
    assert [v for v, _ in Uniform(0.3, 0.8).draw(key_generator(7, "controller.e0"), 5, None)] != list(values[:5])
    picks = [v for v, _ in Choice(("a", "b", "c")).draw(key_generator(7, "x"), 3000, None)]
    assert set(picks) == {"a", "b", "c"}
    assert abs(picks.count("a") / 3000 - 1 / 3) < 0.04  # 4 sigma


def test_a_ball_point_is_the_construction_on_arrays_bit_for_bit():
    """The draw on Python floats gives the very bits of the construction written with arrays (normals over
    their norm, times radius·cbrt(U)), draw after draw from one generator: the runs of a sweep planned by the
    array version keep their run_ids."""
    fast, reference = np.random.default_rng(17), np.random.default_rng(17)
    for _ in range(2000):
        point = uniform_in_ball(fast, 0.05, 1)[0]
        direction = reference.standard_normal((1, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        expected = (direction * (0.05 * np.cbrt(reference.random(1)))[:, None])[0]
        assert point.tolist() == expected.tolist()
