"""Which implementation runs a sweep's scenarios: the one place the engine is chosen."""

from __future__ import annotations

from collections.abc import Callable

from vsredund.api import Result, run
from vsredund.config import Scenario

__all__ = ["ENGINES", "Runner", "run_compiled", "select_engine"]

ENGINES = ("numpy", "compiled")
Runner = Callable[[Scenario], Result]


def run_compiled(scenario: Scenario) -> Result:
    """One scenario through the numba kernel where it covers it (free camera, the paper's switch, no
    plug-ins), else the numpy reference, silently: a sweep's arm runs need no notice each."""
    from vsredund.kernel import unsupported

    return run(scenario, engine="compiled" if unsupported(scenario) is None else "numpy")


def select_engine(requested: str | None) -> tuple[str, Runner, str | None]:
    """(engine used, a picklable function running one scenario, a note for stderr or None).

    None asks for the default, the compiled kernel (issue #12), which falls back to numpy where numba is not
    installed (the note says so) or where the kernel does not cover a scenario (arms, plug-ins)."""
    if requested not in (None, *ENGINES):
        raise ValueError(f"unknown engine {requested!r} (engines: {', '.join(ENGINES)})")
    if requested == "numpy":
        return "numpy", run, None
    from vsredund.kernel import NUMBA_AVAILABLE
    from vsredund.kernel.jit import FALLBACK_MESSAGE

    if not NUMBA_AVAILABLE:
        return "numpy", run, FALLBACK_MESSAGE
    return "compiled", run_compiled, None
