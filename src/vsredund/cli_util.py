"""Exit codes shared by every subcommand (`run`, `figure`, `compare`, `check`, ...):

- 0 success: every run converged (a check: no regression);
- 1 a run that did not converge or stopped safely (runaway, diverged, target lost, ...), or a regression;
- 2 bad input: unknown scenario, invalid file, key or argument, an unusable ``--out`` (before any work);
- 130 / 143 interrupted by SIGINT (Ctrl-C) / SIGTERM: 128 + the signal number, as a shell reports it; the
  outputs of the iterations done are written.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def exit_interrupted(signum: int) -> int:
    """128 + the signal number: 130 for SIGINT, 143 for SIGTERM."""
    return 128 + signum


@contextmanager
def stop_on_signals(request_stop: Callable[[str], None]) -> Iterator[list[int]]:
    """While inside, SIGINT and SIGTERM call ``request_stop(name)`` (a clean stop at the next iteration)
    instead of killing the process; the list yielded receives the first signal's number. A second signal
    gets the previous handlers back, so that a run that does not stop can still be killed."""
    received: list[int] = []
    previous = {s: signal.getsignal(s) for s in STOP_SIGNALS}

    def restore() -> None:
        for s, handler in previous.items():
            signal.signal(s, handler)

    def handler(signum: int, _frame: object) -> None:
        received.append(signum)
        restore()
        request_stop(signal.Signals(signum).name)

    for s in STOP_SIGNALS:
        signal.signal(s, handler)
    try:
        yield received
    finally:
        restore()
