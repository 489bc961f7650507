"""Every mode a scenario can choose, as an enum whose values are the strings scenario files use."""

from __future__ import annotations

from enum import StrEnum

__all__ = [
    "Antialiasing",
    "DepthChoice",
    "DesiredSource",
    "FeatureSource",
    "GainSchedule",
    "JointLimitTask",
    "Law",
    "ObstacleShape",
    "Projector",
    "RobotMode",
    "Switch",
]


class Law(StrEnum):
    CLASSIC = "classic"  # q̇_e, eq 2
    NORM = "norm"  # q̇_‖e‖, eq 10
    BLEND = "blend"  # q̇_λ, eq 27


class Projector(StrEnum):
    CLASSIC = "classic"  # P_e, eq 2
    NORM = "norm"  # P_‖e‖, eq 9
    SWITCHED = "switched"  # P_λ, eq 24


class Switch(StrEnum):
    PAPER = "paper"  # λ̄ of eq 25: the rescaled sigmoid, continuous at e0 and e1
    VISP = "visp"  # ViSP 3.5: the raw sigmoid of eq 26 inside [e0, e1], jumps of ≈ 0.25 % at both ends


class GainSchedule(StrEnum):
    CONSTANT = "constant"  # λ = λ0
    ERROR_NORM = "error-norm"  # λ = λ0‖e‖: slows the main task, very slow near 0 (Fig. 2d)
    BETA = "beta"  # λ = λ0 β(‖e‖), eq 30: ‖e‖-scaled while P_‖e‖ acts, λ0 after the switch


class DepthChoice(StrEnum):
    """Which interaction matrix the point task uses (ViSP's vpServo CURRENT / DESIRED / MEAN), or L(s, Ẑ)."""

    CURRENT = "current"  # L_s(s, Z)
    DESIRED = "desired"  # L_s(s*, Z*)
    MEAN = "mean"  # ½ (L_s(s, Z) + L_s(s*, Z*))
    ESTIMATED = "estimated"  # L_s(s, Ẑ), Ẑ from the square's pose estimated on the detected corners


class RobotMode(StrEnum):
    KINEMATIC = "kinematic"  # q ← q + q̇ dt, exact
    DYNAMIC = "dynamic"  # MuJoCo physics with velocity servos


class FeatureSource(StrEnum):
    RENDERED = "rendered"  # OpenCV corners on the rendered wrist image
    ANALYTIC = "analytic"  # projection of the true pose


class DesiredSource(StrEnum):
    ANALYTIC = "analytic"  # s* = projection of [camera] goal
    TAUGHT = "taught"  # s* detected in the image rendered at the goal (IK)


class Antialiasing(StrEnum):
    MSAA = "msaa"
    SUPERSAMPLE = "supersample"
    NONE = "none"


class JointLimitTask(StrEnum):
    ITERATIVE = "iterative"  # Marey & Chaumette's bands (Chaumette & Marchand 2001)
    GRADIENT = "gradient"  # Liégeois' gradient projection


class ObstacleShape(StrEnum):
    """An [[obstacles]] entry's MuJoCo geom; ``size`` is read as MuJoCo reads it for that type."""

    SPHERE = "sphere"  # size = [radius]
    BOX = "box"  # size = [half-x, half-y, half-z]
    CAPSULE = "capsule"  # size = [radius, half-length] along the obstacle's z axis
