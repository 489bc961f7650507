"""Exit codes shared by every subcommand (`run`, `figure`, `compare`, `check`, ...):

- 0 success: every run converged (a check: no regression);
- 1 a run that did not converge or stopped safely (runaway, diverged, target lost, ...), or a regression;
- 2 bad input: unknown scenario, invalid file, key or argument, an unusable output path (``--out``,
  ``--plot``, ``--rerun``, ``--report``, ...: checked by :func:`check_output` before any work);
- 130 / 143 interrupted by SIGINT (Ctrl-C) / SIGTERM: 128 + the signal number, as a shell reports it; the
  outputs of the iterations done are written.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from vsredund.errors import VsredundError

if TYPE_CHECKING:
    from vsredund.api import Result
    from vsredund.config import Scenario

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class OutputError(VsredundError):
    """An output option names a path that cannot be written: the message names the option, the path and why."""


def check_output(option: str, path: Path, *, folder: bool) -> None:
    """Refuse, before any work and without creating anything, an output path that cannot be written: raise
    :class:`OutputError` ("--out /proc/x/y.png: cannot create the folder /proc/x: ..."), exit 2 from the CLI.

    `folder`: the option names a folder that receives files (``run --out DIR``), else one file
    (``figure --out FILE.png``). What is missing is created later by the command, so the nearest existing
    ancestor must be a folder one can write in. The write is tried for real (a temporary file, removed at
    once): permission bits say nothing for root, an immutable (``chattr +i``) folder or a read-only mount."""
    if path.exists():
        if folder and not path.is_dir():
            raise OutputError(f"{option} {path}: exists and is not a folder")
        if not folder and path.is_dir():
            raise OutputError(f"{option} {path}: is a folder, a file name is expected")
    existing = path if folder and path.is_dir() else path.parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"{option} {path}: cannot create it, {existing} is not a folder")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot write in the folder {existing} ({exc.strerror})") from None
    if not folder and path.is_file():
        try:  # an existing file must be replaceable: appending nothing leaves its bytes and times alone
            with path.open("ab"):
                pass
        except OSError as exc:
            raise OutputError(f"{option} {path}: cannot overwrite it ({exc.strerror})") from None


def scenario_or_saved_run(ref: str) -> Scenario | Result:
    """A NAME|PATH|DIR argument of `compare` and `figure`: a bundled scenario by its name (a folder of that
    name never shadows it: write ``./NAME`` for the folder), a saved run folder (metrics.json and
    trajectory.csv, reopened by :func:`vsredund.load_result` without running), else a scenario file."""
    from vsredund.api import load, load_result
    from vsredund.config import scenario_paths
    from vsredund.record.files import METRICS_FILE

    path = Path(ref)
    if ref in scenario_paths():
        if (path / METRICS_FILE).is_file():
            print(
                f"vsredund: note: {ref} is the bundled scenario, not the run folder of that name "
                f"(write ./{ref} to reopen the folder)",
                file=sys.stderr,
            )
        return load(ref)
    return load_result(path) if path.is_dir() else load(ref)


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


def add_run_sources(parser: argparse.ArgumentParser) -> None:
    """The positional runs of `compare` and `figure`: scenarios to run or saved run folders to reopen."""
    parser.add_argument(
        "scenarios",
        nargs="+",
        metavar="NAME|PATH|DIR",
        help="bundled scenario names, .toml paths or saved run folders (a bundled name wins over a folder of "
        "that name: write ./NAME for the folder)",
    )
