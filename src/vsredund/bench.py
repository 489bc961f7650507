"""Benchmarks (not timed tests): `python -m vsredund.bench` prints the cost of the hot paths.

Measured with time.perf_counter over many repetitions, best of several rounds (the minimum is the
least noisy estimate of the intrinsic cost on a shared 2-core machine). BLAS and OpenMP are held to one
thread (set below, before numpy is imported) so that every figure is one core's.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vsredund.config import Scenario
    from vsredund.servo import ServoLoop
    from vsredund.sim.arm_plant import ArmPlant
    from vsredund.sim.mujoco.collisions import SceneCollisions
    from vsredund.vision.rendered import RenderedFeatures


def best_of(
    fn: Callable[[], object], number: int, rounds: int = 5, clock: Callable[[], float] = time.perf_counter
) -> float:
    """Seconds per call, best of `rounds` rounds of `number` calls, on `clock` (wall time by default)."""
    best = np.inf
    for _ in range(rounds):
        t0 = clock()
        for _ in range(number):
            fn()
        best = min(best, (clock() - t0) / number)
    return float(best)


# The engines are compared on the CPU time of this process (one core: BLAS and numba hold one thread), best of
# single runs: on a shared machine a 20 ms run is always preempted, so its wall time measures the neighbours;
# the ViSP driver reports its CPU time (std::clock) the same way.
cpu_time = time.process_time


VISP_DRIVER = Path(__file__).parent / "bench_visp" / "driver.cpp"


def bench_engines(name: str = "paper-case2b") -> dict[str, float]:
    """One free-camera iteration and one whole run of `name`: numpy reference, compiled kernel, ViSP C++."""
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario
    from vsredund.kernel import NUMBA_AVAILABLE, free_camera_run, run_free_camera_compiled

    scenario = load_scenario(resolve_scenario(name))
    iterations = len(build_loop(scenario).run())
    numpy_run = best_of(partial(_build_and_run, scenario), 1, rounds=40, clock=cpu_time)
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


def bench_control_law() -> dict[str, float]:
    from vsredund.control import ConstantTwist, ControllerConfig, GainSchedule, Law, Projector, RedundancyController

    rng = np.random.default_rng(0)
    J = rng.normal(size=(8, 6))
    e = rng.normal(size=8) * 0.1
    g = ConstantTwist(np.array([-0.02, 0.04, 0.02, 0.07, 0.07, 0.07]))
    out = {}
    for label, cfg in [
        ("eq 2 classic law + P_e", ControllerConfig(law=Law.CLASSIC, projector=Projector.CLASSIC)),
        (
            "eq 31 classic law + beta + P_lambda + g",
            ControllerConfig(projector=Projector.SWITCHED, gain_schedule=GainSchedule.BETA),
        ),
        ("eq 27 blend law + P_lambda + g", ControllerConfig(law=Law.BLEND, projector=Projector.SWITCHED)),
    ]:
        ctrl = RedundancyController(cfg, [g])
        out[f"control law 8x6: {label}"] = best_of(partial(ctrl.compute, e, J), 2000)
    return out


def _build_and_run(scenario: Scenario) -> object:
    from vsredund.build import build_loop

    return build_loop(scenario).run()


def bench_free_camera(names: tuple[str, ...] = ("paper-case2b", "paper-case3e")) -> dict[str, float]:
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario

    out = {}
    for name in names:
        scenario = load_scenario(resolve_scenario(name))
        iterations = len(build_loop(scenario).run())
        per_run = best_of(partial(_build_and_run, scenario), 3, rounds=3)
        out[f"free-camera scenario {name} ({iterations} iterations)"] = per_run
        out[f"free-camera iteration ({name})"] = per_run / iterations
    return out


def bench_arm_kinematic(names: tuple[str, ...] = ("panda-case2b", "ur5-case2b")) -> dict[str, float]:
    """One kinematic-mode iteration without rendering: Jacobian + features + law + integration."""
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario

    out = {}
    for name in names:
        # analytic features: the arms render by default now, and this measures the loop without the image
        scenario = load_scenario(resolve_scenario(name)).with_(vision={"features": "analytic"})
        iterations = len(build_loop(scenario).run())
        loops = [build_loop(scenario) for _ in range(3)]  # IK start solved outside the timing
        best = np.inf
        for loop in loops:
            t0 = time.perf_counter()
            loop.run()
            best = min(best, time.perf_counter() - t0)
        out[f"kinematic arm iteration ({name}, {iterations} iterations)"] = best / iterations
    return out


def bench_collision_check(names: tuple[str, ...] = ("panda-case2b", "ur5-case2b")) -> dict[str, float]:
    """The floor / board / self-collision query of every arm iteration (SceneCollisions.first_contact), over
    the configurations of the analytic run of `name`, and that run's whole iteration for comparison."""
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario
    from vsredund.sim.arm_plant import ArmPlant

    out = {}
    for name in names:
        scenario = load_scenario(resolve_scenario(name)).with_(vision={"features": "analytic"})
        loop = build_loop(scenario)
        trajectory = loop.run()
        plant = loop.plant
        if not isinstance(plant, ArmPlant) or plant.collisions is None:
            raise RuntimeError(f"bench_collision_check: {name} is not an arm run with the collision check")
        check = plant.collisions
        configurations = trajectory.block("q_", plant.n_dof, start=1)
        seconds = best_of(partial(_check_all, check, configurations), number=1)
        out[f"collision check per iteration ({name}, {len(configurations)} configurations)"] = seconds / len(
            configurations
        )
    return out


def _check_all(check: SceneCollisions, configurations: np.ndarray) -> list[str | None]:
    return [check.first_contact(q) for q in configurations]


def _rendered_plant(loop: ServoLoop) -> tuple[ArmPlant, RenderedFeatures]:
    """The arm plant of a rendered loop and its rendered feature source (the bench times their parts)."""
    from vsredund.sim.arm_plant import ArmPlant
    from vsredund.vision.rendered import RenderedFeatures

    plant = loop.plant
    if not (isinstance(plant, ArmPlant) and isinstance(plant.source, RenderedFeatures)):
        raise TypeError("bench_rendered needs an arm scenario with rendered features")
    return plant, plant.source


def bench_rendered(
    name: str = "panda-case3e",
    sizes: tuple[tuple[int, int], ...] = ((320, 240), (640, 480)),
    settings: tuple[str, ...] = ("none", "msaa", "supersample"),
    iterations: int = 100,
) -> dict[str, float]:
    """The rendered pipeline per frame: MuJoCo render, corner detection, and the whole loop iteration (render +
    detect + kinematics + law + integration) over the first `iterations` of `name`, per image size and
    `[vision] antialiasing` setting (see vision/rendered.py)."""
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario
    from vsredund.vision.corners import detect_square_corners
    from vsredund.vision.rendered import render_wrist_image

    base = load_scenario(resolve_scenario(name))
    out = {}
    for width, height in sizes:
        for setting in settings:
            scenario = base.with_(
                camera={"width": width, "height": height},
                vision={"features": "rendered", "antialiasing": setting},
                max_iterations=iterations,
            )
            tag = f"{width}x{height}, antialiasing {setting}"
            plant, source = _rendered_plant(build_loop(scenario))
            k, sim, camera = source.supersample, source.sim, source.camera
            image = render_wrist_image(sim, camera, k)
            plant.measure()  # one frame so that the tracker holds this image's corners: the tracking case
            reference = source.tracker.corners_px
            out[f"render wrist frame ({tag})"] = best_of(partial(render_wrist_image, sim, camera, k), 20, rounds=3)
            out[f"detect corners, tracking ({tag})"] = best_of(
                partial(detect_square_corners, image, reference), 20, rounds=3
            )
            best = np.inf
            for _ in range(2):
                loop = build_loop(scenario)
                # the GL context and framebuffer are made on the first render: outside the timing
                render_wrist_image(_rendered_plant(loop)[1].sim, camera, k)
                t0 = time.perf_counter()
                n = len(loop.run())
                best = min(best, (time.perf_counter() - t0) / n)
            out[f"rendered iteration ({tag}, {name})"] = best
    return out


def bench_arm_reuse(name: str = "panda-case3e", runs: int = 8, iterations: int = 50) -> dict[str, float]:
    """Wall time per run of one sweep worker's batch of `runs` rendered runs of `name` (each `iterations` long,
    :func:`vsredund.sweep.worker.run_batch` in this process): every run on the process's pooled arm (built
    once, :mod:`vsredund.sim.mujoco.pool`), and every run building its own model and GL context (the pool
    emptied after each run, as before the pool existed). Their difference is the per-run overhead saved."""
    import gc

    from vsredund.api import Result, run
    from vsredund.config import load_scenario, resolve_scenario
    from vsredund.sim.mujoco import pool
    from vsredund.sweep.worker import run_batch

    scenario = load_scenario(resolve_scenario(name)).with_(max_iterations=iterations)
    batch = [(str(i), scenario) for i in range(runs)]

    def fresh_build(sc: Scenario) -> Result:
        result = run(sc)
        gc.collect()  # the plant is collected: its arm is in the pool, and clear() drops it
        pool.clear()
        return result

    out = {}
    for label, runner in (("each run builds its arm", fresh_build), ("pooled arm", run)):
        gc.collect()
        pool.clear()
        run(scenario)  # imports, numba/pinocchio caches, and (pooled) the arm itself: outside the timing
        t0 = time.perf_counter()
        outcomes = run_batch(batch, runner)
        out[f"rendered sweep batch, {runs} x {name} ({iterations} it.), {label}: per run"] = (
            time.perf_counter() - t0
        ) / runs
        if any(o["status"] == "error" for o in outcomes):
            raise RuntimeError(f"bench_arm_reuse: a run failed: {outcomes}")
    fresh, pooled = out.values()
    out["per-run overhead saved by the pool"] = fresh - pooled
    return out


def bench_streamed_memory(iterations: tuple[int, ...] = (1_000, 10_000, 100_000)) -> dict[str, float]:
    """Peak Python heap (MB, tracemalloc) of a free-camera run streamed to disk (`run(..., out=DIR)`, as
    `vsredund run --out` does) against the number of iterations, and of the same longest run kept in
    memory. paper-case1d never converges (its ||e|| stalls at 5e-4), so it runs its whole budget."""
    import tempfile
    import tracemalloc

    from vsredund.api import load, run

    base = load("paper-case1d")
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in iterations:
            for label, target in (("streamed", tmp), ("kept in memory", None)):
                if target is None and n != iterations[-1]:
                    continue
                tracemalloc.start()
                run(base.with_(max_iterations=n), out=target)
                out[f"peak memory, {n} free-camera iterations, {label} [MB]"] = tracemalloc.get_traced_memory()[1] / 1e6
                tracemalloc.stop()
    return out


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
    print("engines: CPU time of one core, best of single runs; sweeps: wall time")
    _print(engines)
    print_engine_ratios(engines)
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
