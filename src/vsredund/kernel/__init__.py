"""The compiled engine (numba): the whole free-camera loop and the arms' control law, held to the numpy
reference to 1e-12 by tests. `vsredund run NAME --engine compiled` uses it."""

from vsredund.kernel.adapter import (
    FreeCameraRun,
    compiled_control_law,
    free_camera_run,
    load_compiled,
    lower,
    numpy_loop,
    run_free_camera_compiled,
    run_free_camera_numpy,
    unsupported,
)
from vsredund.kernel.jit import NUMBA_AVAILABLE

__all__ = [
    "NUMBA_AVAILABLE",
    "FreeCameraRun",
    "compiled_control_law",
    "free_camera_run",
    "load_compiled",
    "lower",
    "numpy_loop",
    "run_free_camera_compiled",
    "run_free_camera_numpy",
    "unsupported",
]
