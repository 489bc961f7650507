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


def bench_sweep(sizes: tuple[int, ...] = (200, 1000), engine: str = "compiled") -> dict[str, float]:
    """`vsredund sweep SPEC --workers 1 --engine compiled` on free-camera specs of `sizes` runs, each in a fresh
    process as a user runs it: wall seconds end to end (start-up, planning, the worker process, Parquet), and
    the marginal seconds per run between the smallest and the largest spec (what a run costs once the
    fixed start-up is paid)."""
    import resource

    def children_cpu_s() -> float:  # CPU of the finished sweep processes and their (reaped) worker processes
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime

    out: dict[str, float] = {}
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for runs in sizes:
            spec = Path(tmp) / f"spec{runs}.toml"
            spec.write_text(SWEEP_SPEC.format(runs=runs), encoding="utf-8")
            command = [sys.executable, "-m", "vsredund.cli", "sweep", str(spec), "--out", str(Path(tmp) / f"out{runs}")]
            command += ["--workers", "1", "--engine", engine, "--no-progress"]
            t0, c0 = time.perf_counter(), children_cpu_s()
            subprocess.run(command, check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
            cpus.append(children_cpu_s() - c0)
            out[f"sweep ({engine}, --workers 1): {runs} free-camera runs, wall end to end"] = walls[-1]
            out[f"sweep ({engine}, --workers 1): {runs} free-camera runs, CPU end to end"] = cpus[-1]
    if len(sizes) > 1:
        span = sizes[-1] - sizes[0]
        label = f"sweep ({engine}, --workers 1): marginal"
        out[f"{label} wall per run ({sizes[0]} -> {sizes[-1]} runs)"] = (walls[-1] - walls[0]) / span
        out[f"{label} CPU per run ({sizes[0]} -> {sizes[-1]} runs)"] = (cpus[-1] - cpus[0]) / span
    return out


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
    sweeps = {k: v for k, v in results.items() if k.startswith("sweep")}
    for label, seconds in sweeps.items():
        if "marginal" in label:
            rate = 1.0 / seconds
        else:
            rate = int(label.split(": ")[1].split()[0]) / seconds
        versus = f"  = {rate * visp[1]:.2f} x ViSP's serial runs/s" if visp else ""
        print(f"{label}: {rate:7.1f} runs/s{versus}")
