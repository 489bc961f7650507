"""Vision: pinhole camera conventions, point features and their interaction matrix, corner detection.

The package imports none of its modules itself: ``vsredund.vision.features`` (numpy only, used by every run)
must not pull in OpenCV through ``corners``, ``pose`` or ``rendered``. ``__all__`` names the modules.
"""

__all__ = ["camera", "corners", "corrupt", "features", "pose", "rendered", "source", "synthetic"]
