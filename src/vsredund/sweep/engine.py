"""Which implementation runs a sweep's scenarios: the one place the engine is chosen."""

from __future__ import annotations

from collections.abc import Callable

from vsredund.api import Result, run
from vsredund.config import Scenario

__all__ = ["ENGINES", "Runner", "select_engine"]

ENGINES = ("numpy", "compiled")
Runner = Callable[[Scenario], Result]


def select_engine(requested: str | None) -> tuple[str, Runner, str | None]:
    """(engine used, a picklable function running one scenario, a note for stderr or None).

    None asks for the fastest available engine. The compiled kernel is not part of this build yet: asking for
    it runs the numpy reference and says so."""
    if requested not in (None, *ENGINES):
        raise ValueError(f"unknown engine {requested!r} (engines: {', '.join(ENGINES)})")
    if requested == "compiled":
        return "numpy", run, "vsredund sweep: the compiled engine is not available in this build; running numpy"
    return "numpy", run, None
