"""The hot paths of a run, one at a time: the control law, the free-camera and arm iterations, the collision
check, the rendered pipeline, a pooled arm, and the memory of a streamed run."""

from __future__ import annotations

import tempfile
import time
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vsredund.config import Scenario
    from vsredund.servo import ServoLoop
    from vsredund.sim.arm_plant import ArmPlant
    from vsredund.sim.mujoco.collisions import SceneCollisions
    from vsredund.vision.rendered import RenderedFeatures


from vsredund.bench.timing import best_of, build_and_run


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


def bench_free_camera(names: tuple[str, ...] = ("paper-case2b", "paper-case3e")) -> dict[str, float]:
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario

    out = {}
    for name in names:
        scenario = load_scenario(resolve_scenario(name))
        iterations = len(build_loop(scenario).run())
        per_run = best_of(partial(build_and_run, scenario), 3, rounds=3)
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
        configurations = trajectory.block("q", plant.n_dof)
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
