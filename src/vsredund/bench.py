"""Benchmarks (not timed tests): `python -m vsredund.bench` prints the cost of the hot paths.

Measured with time.perf_counter over many repetitions, best of several rounds (the minimum is the
least noisy estimate of the intrinsic cost on a shared 2-core machine).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vsredund.config import Scenario
    from vsredund.servo import ServoLoop
    from vsredund.sim.arm_plant import ArmPlant
    from vsredund.vision.rendered import RenderedFeatures


def best_of(fn: Callable[[], object], number: int, rounds: int = 5) -> float:
    """Seconds per call, best of `rounds` rounds of `number` calls."""
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return float(best)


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
    parser.parse_args(argv)
    results = {**bench_control_law(), **bench_free_camera(), **bench_arm_kinematic(), **bench_rendered()}
    width = max(len(k) for k in results)
    for label, seconds in results.items():
        unit, value = ("ms", seconds * 1e3) if seconds >= 1e-3 else ("us", seconds * 1e6)
        print(f"{label:<{width}}  {value:8.2f} {unit}")
    for label, megabytes in bench_streamed_memory().items():
        print(f"{label}  {megabytes:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
