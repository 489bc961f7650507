"""Which implementation runs a sweep's scenarios: the one place the engine is chosen."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable

from vsredund.api import Result, run
from vsredund.config import Scenario
from vsredund.metrics import compute_metrics

__all__ = ["ENGINES", "NO_NUMBA", "Runner", "numba_installed", "prepare_worker", "run_compiled", "select_engine"]

ENGINES = ("numpy", "compiled")
Runner = Callable[[Scenario], Result]
NO_NUMBA = (
    "vsredund sweep: numba cannot be imported (a dependency of vsredund: reinstall vsredund): the runs use the "
    "numpy reference"
)


def run_compiled(scenario: Scenario) -> Result:
    """One scenario through the numba kernel where it covers it (free camera, the paper's switch, no
    plug-ins), else the numpy reference, silently: a sweep's arm runs need no notice each.

    The Result has no provenance: a sweep records its spec, base and versions once, in results.parquet's
    metadata, and building the provenance of every run costs ~0.1 ms (measured), a tenth of a compiled run."""
    from vsredund.kernel import free_camera_run, run_free_camera_compiled, unsupported

    if unsupported(scenario) is not None:
        return run(scenario)
    trajectory = run_free_camera_compiled(free_camera_run(scenario))
    return Result(scenario, trajectory, compute_metrics(trajectory))


def prepare_worker(runner: Runner) -> None:
    """What a worker process does once, before its first run (while the parent makes the plan): import what
    the runner needs and, for the compiled engine, load the kernel's machine code (~0.5 s together)."""
    if runner is run_compiled:
        from vsredund.kernel import load_compiled

        load_compiled()


def numba_installed() -> bool:
    """Whether numba can be imported, without importing it: the sweep's parent process never runs the kernel
    (its workers do), so it need not pay numba's import (~0.4 s)."""
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):  # hidden from the import system (sys.modules["numba"] = None)
        return False


def select_engine(requested: str | None) -> tuple[str, Runner, str | None]:
    """(engine used, a picklable function running one scenario, a note for stderr or None).

    None asks for the default, the compiled kernel (issue #12), which falls back to numpy where numba is not
    installed (the note says so) or where the kernel does not cover a scenario (arms, plug-ins)."""
    if requested not in (None, *ENGINES):
        raise ValueError(f"unknown engine {requested!r} (engines: {', '.join(ENGINES)})")
    if requested == "numpy":
        return "numpy", run, None
    if not numba_installed():
        return "numpy", run, NO_NUMBA
    return "compiled", run_compiled, None
