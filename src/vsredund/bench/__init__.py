"""Benchmarks (not timed tests): `python -m vsredund.bench` prints the cost of the hot paths.

Measured with time.perf_counter over many repetitions, best of several rounds (the minimum is the
least noisy estimate of the intrinsic cost on a shared 2-core machine). BLAS and OpenMP are held to one
thread (`python -m vsredund.bench` restarts itself with them pinned) so that every figure is one core's.
"""

__all__ = ["engines", "loops", "timing"]
