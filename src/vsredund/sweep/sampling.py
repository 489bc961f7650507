"""Random draws of a sweep: start poses in a ball around a pose, uniform scalars, choices. numpy only.

Every random key has its own generator, seeded from the sweep's seed and the key's name
(:func:`key_generator`), and draws its values in draw order. So adding a random key does not change the
draws of the others, and raising ``runs`` keeps the first draws unchanged (a sweep can be extended and
resumed). Draw ``d`` of every key is used by every grid cell: the comparisons between cells are paired.

The pose ball (``{ around = "base", translation_m = r, rotation_deg = a }``), exactly:

- translation: t' = t + δt with δt uniform in the 3-D ball ‖δt‖ ≤ r (direction uniform on the sphere,
  ‖δt‖ = r·U^(1/3), U uniform in [0, 1));
- rotation: R' = exp([δθ]×)·R with the rotation vector δθ uniform in the 3-D ball ‖δθ‖ ≤ a (same
  construction), so the axis is uniform on the sphere and the angle ‖δθ‖ has density 3θ²/a³ on [0, a]
  (large angles are the common ones, as large offsets are);
- (t, R) is the pose of the target in the camera frame ([camera] start), δt and δθ are expressed in the
  camera frame: the target is displaced by δt and turned by δθ about its own origin, so the camera sees its
  target ‖δt‖ away from the base start and ‖δθ‖ turned, whatever the base start is.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsredund.spatial import pose_from_vector, rotation_from_thetau, vector_from_pose

__all__ = ["Choice", "Distribution", "PoseBall", "Uniform", "key_generator", "perturb_pose", "uniform_in_ball"]


def key_generator(seed: int, key: str) -> np.random.Generator:
    """The generator of one random key: independent of the other keys' generators, fixed by (seed, key)."""
    key_word = int.from_bytes(hashlib.sha256(key.encode("utf-8")).digest()[:8], "little")
    return np.random.default_rng(np.random.SeedSequence([seed, key_word]))


def uniform_in_ball(rng: np.random.Generator, radius: float, n: int) -> NDArray[np.float64]:
    """n points uniform in the 3-D ball of `radius`: isotropic direction, distance radius·U^(1/3), drawn one
    point after the other (three normals, then U). Computed on Python floats (a sweep plans a draw in
    microseconds), with numpy's cbrt: the same bits as the construction on arrays."""
    points = np.empty((n, 3))
    for i in range(n):
        x, y, z = rng.standard_normal(3).tolist()
        norm = math.sqrt(x * x + y * y + z * z)
        distance = radius * float(np.cbrt(rng.random()))
        points[i] = (x / norm * distance, y / norm * distance, z / norm * distance)
    return points


def perturb_pose(
    pose: Sequence[float], offset_m: NDArray[np.float64], rotation_rad: NDArray[np.float64]
) -> list[float]:
    """The pose (t [m], θu [deg]) moved by `offset_m` and turned by the rotation vector `rotation_rad`, both in
    the frame the pose is expressed in: t' = t + δt, R' = exp([δθ]×)·R (see the module docstring)."""
    T = pose_from_vector(np.asarray(pose, dtype=np.float64))
    T[:3, :3] = rotation_from_thetau(rotation_rad) @ T[:3, :3]
    T[:3, 3] += offset_m
    return [float(v) for v in vector_from_pose(T)]


@dataclass(frozen=True)
class PoseBall:
    """A pose drawn in a ball around `around` (None: the base scenario's value of the key)."""

    around: tuple[float, ...] | None
    translation_m: float
    rotation_deg: float

    def draw(self, rng: np.random.Generator, n: int, base: Any) -> list[tuple[Any, dict[str, Any]]]:
        """n (value, extra columns): the drawn pose and its offset (dx_m, dy_m, dz_m, rotation_deg)."""
        center = self.around if self.around is not None else tuple(base)
        out = []
        for _ in range(n):  # one draw after the other, so that the first k draws do not depend on n
            dt = uniform_in_ball(rng, self.translation_m, 1)[0]
            dtheta = uniform_in_ball(rng, np.deg2rad(self.rotation_deg), 1)[0]
            extra = {
                "dx_m": float(dt[0]),
                "dy_m": float(dt[1]),
                "dz_m": float(dt[2]),
                "rotation_deg": float(np.rad2deg(np.linalg.norm(dtheta))),
            }
            out.append((perturb_pose(center, dt, dtheta), extra))
        return out


@dataclass(frozen=True)
class Uniform:
    low: float
    high: float

    def draw(self, rng: np.random.Generator, n: int, base: Any) -> list[tuple[Any, dict[str, Any]]]:
        return [(float(rng.uniform(self.low, self.high)), {}) for _ in range(n)]


@dataclass(frozen=True)
class Choice:
    values: tuple[Any, ...]

    def draw(self, rng: np.random.Generator, n: int, base: Any) -> list[tuple[Any, dict[str, Any]]]:
        return [(self.values[int(rng.integers(len(self.values)))], {}) for _ in range(n)]


Distribution = PoseBall | Uniform | Choice
