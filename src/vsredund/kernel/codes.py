"""Integer codes for the enums (numba has no StrEnum), shared by the kernel and its adapter."""

LAW_CLASSIC, LAW_NORM, LAW_BLEND = 0, 1, 2  # eq 2, eq 10, eq 27
PROJ_CLASSIC, PROJ_NORM, PROJ_SWITCHED = 0, 1, 2  # eq 2, eq 9, eq 24
GAIN_CONSTANT, GAIN_ERROR_NORM, GAIN_BETA = 0, 1, 2  # λ0, λ0‖e‖, λ0 β (eq 30)
DEPTH_CURRENT, DEPTH_DESIRED, DEPTH_MEAN = 0, 1, 2
SWITCH_PAPER, SWITCH_VISP = 0, 1  # eq 25 rescaled, ViSP 3.5's raw sigmoid (control/switching.py)
# how a run ended: the iteration budget, ‖e‖ < tolerance, or servo.ServoLoop's stops
RAN_OUT, CONVERGED, TARGET_LOST, NON_FINITE, DIVERGED, RUNAWAY = 0, 1, 2, 3, 4, 5
