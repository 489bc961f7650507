"""paper-case2b through the numpy reference, the compiled kernel and ViSP's C++, side by side, and the sweep's
throughput against ViSP's serial runs."""

from __future__ import annotations

import dataclasses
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


ENGINES = ("numpy reference", "compiled kernel", "ViSP C++")


def _run_label(engine: str, name: str, iterations: int) -> str:
    return f"{engine}: {name} whole run ({iterations} it.)"


def _iteration_label(engine: str) -> str:
    return f"{engine}: one iteration, marginal (T_n - T_1)/(n - 1)"


def _fixed_label(engine: str) -> str:
    return f"{engine}: fixed cost of a run, T_1 - one iteration"


def bench_engines(name: str = "paper-case2b") -> dict[str, float]:
    """One whole run of `name` and one of its iterations through the numpy reference, the compiled kernel and
    ViSP's C++ (vpServo + vpSimulatorCamera), on this process's CPU time (one core), best of rounds.

    The whole run T_n (n iterations) is what a user pays: the numpy loop built from the scenario and run, the
    kernel's arrays made and its trajectory assembled, ViSP's task and simulator set up. One iteration is the
    marginal cost (T_n − T_1)/(n − 1), T_1 being the same run stopped after its first iteration
    (max_iterations = 1): every fixed cost cancels, for each engine alike, without timing inside any of them.
    The fixed cost of a run, T_1 − one iteration, is given too (ViSP's set-up, for one, is negligible).
    """
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario
    from vsredund.kernel import NUMBA_AVAILABLE, free_camera_run, run_free_camera_compiled

    scenario = load_scenario(resolve_scenario(name))
    iterations = len(build_loop(scenario).run())
    first = scenario.with_(max_iterations=1)
    out: dict[str, float] = {}
    # 100 rounds of ~20 ms: on a loaded machine an unperturbed run is rare, and the best of 40 still drifts ±5 %
    run_s = best_of(partial(build_and_run, scenario), 1, rounds=100, clock=cpu_time)
    first_s = best_of(partial(build_and_run, first), 10, rounds=40, clock=cpu_time)
    _add_engine(out, ENGINES[0], name, iterations, run_s, first_s)
    if NUMBA_AVAILABLE:
        run = free_camera_run(scenario)
        t0 = time.perf_counter()
        run_free_camera_compiled(run)  # loads the cached machine code (or compiles it once)
        out["compiled kernel: first call in this process (cache load or compile)"] = time.perf_counter() - t0
        run_s = best_of(partial(run_free_camera_compiled, run), 5, rounds=40, clock=cpu_time)
        first_run = dataclasses.replace(run, max_iterations=1)
        first_s = best_of(partial(run_free_camera_compiled, first_run), 50, rounds=40, clock=cpu_time)
        _add_engine(out, ENGINES[1], name, iterations, run_s, first_s)
    visp = _visp_run(name)
    if visp is not None:
        (visp_iterations, run_s), (_, first_s) = visp
        _add_engine(out, ENGINES[2], name, visp_iterations, run_s, first_s)
    return out


def _add_engine(out: dict[str, float], engine: str, name: str, iterations: int, run_s: float, first_s: float) -> None:
    per_iteration = (run_s - first_s) / (iterations - 1)
    out[_run_label(engine, name, iterations)] = run_s
    out[_iteration_label(engine)] = per_iteration
    out[_fixed_label(engine)] = first_s - per_iteration


SWEEP_SPEC = """# free-camera starts in a ball around paper case 2b (python -m vsredund.bench)
base = "paper-case2b"
seed = 12
runs = {runs}
[random]
"camera.start" = {{ around = "base", translation_m = 0.05, rotation_deg = 10 }}
"""


def bench_sweep(
    sizes: tuple[int, ...] = (1000, 5000),
    scaling: tuple[int, ...] = (5000, 20000),
    engine: str = "compiled",
    numpy_scaling: int = 400,
) -> dict[str, float]:
    """`vsredund sweep SPEC --engine compiled` on free-camera specs, each in a fresh process as a user runs it
    (start-up, planning, the worker processes, Parquet): wall seconds end to end.

    - ``--workers 1`` with the whole process tree pinned to one core (the parent, its planning and its worker
      share it: the fair comparison with ViSP's serial runs), at every size; the marginal seconds per run
      between the smallest and the largest size are what a run costs once the fixed start-up is paid.
    - every size of `scaling` with ``--workers 1`` and with ``--workers 2``, not pinned: the parallel
      efficiency rate(2) / (2·rate(1)) on this machine's cores (2 here: the parent shares them with the
      workers, and its fixed start-up and end weigh less in a longer sweep); and `numpy_scaling` runs on the
      numpy engine, ~15 ms a run, where the parent's share of the cores is negligible.
    """
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:

        def sweep(runs: int, workers: int, pinned: bool, engine: str = engine) -> float:
            spec = Path(tmp) / f"spec{runs}.toml"
            spec.write_text(SWEEP_SPEC.format(runs=runs), encoding="utf-8")
            folder = Path(tmp) / f"out{runs}-{workers}-{pinned}-{engine}"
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
            for runs in scaling:
                for workers in (1, 2):
                    label = f"sweep ({engine}, --workers {workers}): {runs} runs, wall end to end"
                    out[label] = sweep(runs, workers, pinned=False)
            for workers in (1, 2):
                label = f"sweep (numpy, --workers {workers}): {numpy_scaling} runs, wall end to end"
                out[label] = sweep(numpy_scaling, workers, pinned=False, engine="numpy")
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
    for label, two in rates.items():
        one = rates.get(label.replace("--workers 2)", "--workers 1)"))
        if "--workers 2)" in label and one:
            what = f"{label.split(' (')[1].split(',')[0]}, {label.split(': ')[1].split()[0]} runs"
            print(f"sweep parallel efficiency, 2 workers ({what}): {two / (2.0 * one):.0%} (rate(2) / (2 rate(1)))")


def _visp_run(name: str) -> tuple[tuple[int, float], tuple[int, float]] | None:
    """(iterations, best CPU seconds per run) of the C++ driver for the whole run and for the run stopped after
    its first iteration, built with g++ -O2 into a temporary folder; None where pkg-config has no visp
    (libvisp-dev) or no g++."""
    if name != "paper-case2b" or shutil.which("g++") is None or shutil.which("pkg-config") is None:
        return None
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "visp"], capture_output=True, text=True, check=False)
    if flags.returncode != 0:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "visp_driver"
        subprocess.run(["g++", "-O2", "-o", str(exe), str(VISP_DRIVER), *flags.stdout.split()], check=True)
        # the driver's clock ticks in microseconds: the ~10 µs one-iteration run is taken over many more runs
        runs = [
            subprocess.run([str(exe), *args], capture_output=True, text=True, check=True)
            for args in (["300"], ["3000", "1"])
        ]
    results = []
    for result in runs:
        iterations, seconds, _ = result.stdout.split()
        results.append((int(iterations), float(seconds)))
    return results[0], results[1]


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


def print_engine_ratios(results: dict[str, float], goal_us: float = 50.0) -> None:
    """The engines side by side (one iteration, one whole run, runs per second on one core), their ratios,
    and issue #12's goal for the numpy reference (≤ `goal_us` an iteration)."""
    engines = {}  # engine -> (one iteration [s], whole run [s], iterations)
    for engine in ENGINES:
        run = next(((k, v) for k, v in results.items() if k.startswith(f"{engine}: ") and " whole run (" in k), None)
        if run is not None:
            iterations = int(run[0].rsplit("(", 1)[1].split()[0])
            engines[engine] = (results[_iteration_label(engine)], run[1], iterations)
    print()
    print(f"{'':<16} {'one iteration':>14} {'whole run':>11} {'iterations':>10} {'runs/s, one core':>17}")
    for engine, (per_it, run_s, iterations) in engines.items():
        print(f"{engine:<16} {per_it * 1e6:11.2f} us {run_s * 1e3:8.3f} ms {iterations:10d} {1.0 / run_s:17.1f}")
    numpy_, compiled, visp = (engines.get(engine) for engine in ENGINES)
    for label, a, b in (
        ("numpy / ViSP", numpy_, visp),
        ("compiled / ViSP", compiled, visp),
        ("compiled / numpy", compiled, numpy_),
    ):
        if a is not None and b is not None:
            print(f"{label + ':':<17} {a[0] / b[0]:7.3f} per iteration, {a[1] / b[1]:7.3f} per whole run")
    if compiled and visp:
        print(f"compiled runs/s / ViSP runs/s: {visp[1] / compiled[1]:.2f}")
    if numpy_:
        verdict = "met" if numpy_[0] * 1e6 <= goal_us else "NOT met"
        print(f"goal: numpy reference <= {goal_us:g} us an iteration: {numpy_[0] * 1e6:.2f} us, {verdict}")
