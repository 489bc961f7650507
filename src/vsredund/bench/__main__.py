"""Benchmarks (not timed tests): `python -m vsredund.bench` prints the cost of the hot paths.

Measured with time.perf_counter over many repetitions, best of several rounds (the minimum is the
least noisy estimate of the intrinsic cost on a shared 2-core machine). BLAS and OpenMP are held to one
thread (set below, before numpy is imported) so that every figure is one core's.
"""

from __future__ import annotations

import os
import sys

_PINNED = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")

if any(os.environ.get(var) != "1" for var in _PINNED):
    # BLAS reads its thread count when numpy is first loaded, and `python -m vsredund.bench` has already loaded
    # it (through vsredund's own __init__): start again with every figure on one core.
    os.environ.update(dict.fromkeys(_PINNED, "1"))
    os.execv(sys.executable, [sys.executable, "-m", "vsredund.bench", *sys.argv[1:]])

import argparse

from vsredund.bench.engines import (
    bench_engines,
    bench_sweep,
    cached_process_times,
    print_engine_ratios,
    print_sweep_ratios,
)
from vsredund.bench.loops import (
    bench_arm_kinematic,
    bench_arm_reuse,
    bench_collision_check,
    bench_control_law,
    bench_free_camera,
    bench_rendered,
    bench_streamed_memory,
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vsredund.bench", description=__doc__)
    parser.add_argument(
        "--engines-only", action="store_true", help="only the numpy / compiled / ViSP comparison (fast)"
    )
    args = parser.parse_args(argv)
    print(f"load average at start (1, 5, 15 min): {_load()} on {os.cpu_count()} cores")
    engines = bench_engines()
    from vsredund.kernel import NUMBA_AVAILABLE

    if NUMBA_AVAILABLE:
        engines.update(cached_process_times())
    engines.update(bench_sweep(engine="compiled" if NUMBA_AVAILABLE else "numpy"))
    print("engines: CPU time of one core, best of single runs; sweeps: wall time of one sweep each")
    _print(engines)
    print_engine_ratios(engines)
    visp = next((s for label, s in engines.items() if label.startswith("ViSP") and " whole run (" in label), None)
    print_sweep_ratios(engines, None if visp is None else 1.0 / visp)
    print(f"load average at end: {_load()}")
    if not args.engines_only:
        print()
        _print(
            {
                **bench_control_law(),
                **bench_free_camera(),
                **bench_arm_kinematic(),
                **bench_collision_check(),
                **bench_rendered(),
                **bench_arm_reuse(),
            }
        )
        for label, megabytes in bench_streamed_memory().items():
            print(f"{label}  {megabytes:8.2f}")
    return 0


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _print(results: dict[str, float]) -> None:
    width = max(len(k) for k in results)
    for label, seconds in results.items():
        unit, value = ("ms", seconds * 1e3) if seconds >= 1e-3 else ("us", seconds * 1e6)
        print(f"{label:<{width}}  {value:8.2f} {unit}")


if __name__ == "__main__":
    raise SystemExit(main())
