"""paper-case2b through the numpy reference, the compiled kernel and ViSP's C++, side by side, and the sweep's
throughput against ViSP's serial runs."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

from vsredund.bench.timing import best_of, build_and_run, cpu_time

VISP_DRIVER = Path(__file__).parents[1] / "bench_visp" / "driver.cpp"


def bench_engines(name: str = "paper-case2b") -> dict[str, float]:
    """One free-camera iteration and one whole run of `name`: numpy reference, compiled kernel, ViSP C++."""
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario
    from vsredund.kernel import NUMBA_AVAILABLE, free_camera_run, run_free_camera_compiled

    scenario = load_scenario(resolve_scenario(name))
    iterations = len(build_loop(scenario).run())
    numpy_run = best_of(partial(build_and_run, scenario), 1, rounds=40, clock=cpu_time)
    out = {f"numpy reference: {name} run ({iterations} it.)": numpy_run}
    if NUMBA_AVAILABLE:
        run = free_camera_run(scenario)
        t0 = time.perf_counter()
        run_free_camera_compiled(run)  # loads the cached machine code (or compiles it once)
        out["compiled kernel: first call in this process (cache load or compile)"] = time.perf_counter() - t0
        compiled = partial(run_free_camera_compiled, run)
        out[f"compiled kernel: {name} run"] = best_of(compiled, 5, rounds=40, clock=cpu_time)
    visp = _visp_run(name)
    if visp is not None:
        out[f"ViSP C++ (vpServo + vpSimulatorCamera): {name} run ({visp[0]} it.)"] = visp[1]
    return out


SWEEP_SPEC = """# free-camera starts in a ball around paper case 2b (python -m vsredund.bench)
base = "paper-case2b"
seed = 12
runs = {runs}
[random]
"camera.start" = {{ around = "base", translation_m = 0.05, rotation_deg = 10 }}
"""


def bench_sweep(sizes: tuple[int, ...] = (1000, 5000), engine: str = "compiled") -> dict[str, float]:
    """`vsredund sweep SPEC --engine compiled` on free-camera specs, each in a fresh process as a user runs it
    (start-up, planning, the worker processes, Parquet): wall seconds end to end.

    - ``--workers 1`` with the whole process tree pinned to one core (the parent, its planning and its worker
      share it: the fair comparison with ViSP's serial runs), at every size; the marginal seconds per run
      between the smallest and the largest size are what a run costs once the fixed start-up is paid.
    - the largest size with ``--workers 1`` and with ``--workers 2``, not pinned: the parallel efficiency
      rate(2) / (2·rate(1)) on this machine's cores (2 here: the parent shares them with the workers).
    """
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:

        def sweep(runs: int, workers: int, pinned: bool) -> float:
            spec = Path(tmp) / f"spec{runs}.toml"
            spec.write_text(SWEEP_SPEC.format(runs=runs), encoding="utf-8")
            folder = Path(tmp) / f"out{runs}-{workers}-{pinned}"
            command = [sys.executable, "-m", "vsredund.cli", "sweep", str(spec), "--out", str(folder)]
            command += ["--workers", str(workers), "--engine", engine, "--no-progress"]
            t0 = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True, preexec_fn=_one_core if pinned else None)
            return time.perf_counter() - t0

        one_core = [sweep(runs, 1, pinned=True) for runs in sizes]
        for runs, wall in zip(sizes, one_core, strict=True):
            out[f"sweep ({engine}, --workers 1, one core): {runs} runs, wall end to end"] = wall
        if len(sizes) > 1:
            label = f"sweep ({engine}, --workers 1, one core): marginal wall per run ({sizes[0]} -> {sizes[-1]} runs)"
            out[label] = (one_core[-1] - one_core[0]) / (sizes[-1] - sizes[0])
        if (os.cpu_count() or 1) >= 2:
            for workers in (1, 2):
                out[f"sweep ({engine}, --workers {workers}): {sizes[-1]} runs, wall end to end"] = sweep(
                    sizes[-1], workers, pinned=False
                )
    return out


def _one_core() -> None:
    """preexec_fn: the child and everything it starts run on one CPU (the first this process may use)."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def print_sweep_ratios(results: dict[str, float], visp_runs_per_s: float | None) -> None:
    """Runs per second of every sweep figure, against ViSP's serial runs per second, and the efficiency."""
    rates: dict[str, float] = {}
    for label, seconds in results.items():
        if not label.startswith("sweep"):
            continue
        runs = 1 if "marginal" in label else int(label.split(": ")[1].split()[0])
        rates[label] = runs / seconds
        versus = f"  = {rates[label] / visp_runs_per_s:.2f} x ViSP's serial runs/s" if visp_runs_per_s else ""
        print(f"{label}: {rates[label]:7.1f} runs/s{versus}")
    one = next((r for k, r in rates.items() if "--workers 1)" in k), None)
    two = next((r for k, r in rates.items() if "--workers 2)" in k), None)
    if one and two:
        print(f"sweep parallel efficiency, 2 workers: {two / (2.0 * one):.0%} (rate(2) / (2 rate(1)))")


def _visp_run(name: str) -> tuple[int, float] | None:
    """(iterations, best seconds per run) of the C++ driver, built with g++ -O2 into a temporary folder;
    None where pkg-config has no visp (libvisp-dev) or no g++."""
    if name != "paper-case2b" or shutil.which("g++") is None or shutil.which("pkg-config") is None:
        return None
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "visp"], capture_output=True, text=True, check=False)
    if flags.returncode != 0:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "visp_driver"
        subprocess.run(["g++", "-O2", "-o", str(exe), str(VISP_DRIVER), *flags.stdout.split()], check=True)
        result = subprocess.run([str(exe), "300"], capture_output=True, text=True, check=True)
    iterations, seconds, _ = result.stdout.split()
    return int(iterations), float(seconds)


def cached_process_times(name: str = "paper-case2b") -> dict[str, float]:
    """Wall time of `import vsredund.kernel` + the first compiled run in a fresh process, with an empty
    numba cache (the compile) and with the cache it left (what every later process pays)."""
    code = (
        "import time; t = time.perf_counter()\n"
        "from vsredund.kernel import free_camera_run, run_free_camera_compiled\n"
        "from vsredund.config import load_scenario, resolve_scenario\n"
        f"run_free_camera_compiled(free_camera_run(load_scenario(resolve_scenario({name!r}))))\n"
        "print(time.perf_counter() - t)\n"
    )
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("fresh process, empty numba cache (compiles)", "fresh process, numba cache filled"):
            proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
            out[f"compiled kernel: import + first run, {label}"] = float(proc.stdout.split()[-1])
    return out


def print_engine_ratios(results: dict[str, float]) -> None:
    def find(prefix: str) -> tuple[str, float] | None:
        return next(((k, v) for k, v in results.items() if k.startswith(prefix) and " run" in k), None)

    numpy_ = find("numpy reference")
    compiled = find("compiled kernel: paper")
    visp = find("ViSP")
    iterations = int(numpy_[0].split("(")[1].split()[0]) if numpy_ else 0
    print()
    for label, entry, n_it in (
        ("numpy reference", numpy_, iterations),
        ("compiled kernel", compiled, iterations),
        ("ViSP C++", visp, int(visp[0].split("(")[-1].split()[0]) if visp else 0),
    ):
        if entry is not None:
            per_it = entry[1] / n_it
            print(f"{label:<16} {per_it * 1e6:8.2f} us/iteration  {1.0 / entry[1]:9.1f} runs/s on one core")
    if numpy_ and compiled:
        print(f"compiled / numpy per iteration: {compiled[1] / numpy_[1]:.3f}")
    if visp and numpy_ and compiled:
        visp_it = visp[1] / int(visp[0].split("(")[-1].split()[0])
        print(f"numpy / ViSP per iteration: {numpy_[1] / iterations / visp_it:.2f}")
        print(f"compiled / ViSP per iteration: {compiled[1] / iterations / visp_it:.3f}")
        print(f"compiled runs/s / ViSP runs/s: {visp[1] / compiled[1]:.2f}")
