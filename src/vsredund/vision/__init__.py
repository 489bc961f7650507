"""Vision: pinhole camera conventions, point features and their interaction matrix, feature tasks, corner
detection.

The package imports only its numpy modules (``features``, ``tasks``) itself: every run uses them, and they
must not pull in OpenCV through ``corners``, ``pose`` or ``rendered``, which are imported where used.
"""

from vsredund.vision.features import DepthMode, feature_jacobian, interaction_matrix, project_points, square_corners
from vsredund.vision.tasks import FeatureTask, PointFeatureTask

__all__ = [
    "DepthMode",
    "FeatureTask",
    "PointFeatureTask",
    "feature_jacobian",
    "interaction_matrix",
    "project_points",
    "square_corners",
]
