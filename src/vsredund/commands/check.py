"""`vsredund check [NAME|PATH ...] [--quick] [--jobs N] [--update] [--report DIR] [--golden DIR]`.

Runs scenarios (every bundled one by default), compares their metrics with the golden files
(``tests/golden/<scenario name>.json``, see :mod:`vsredund.check.golden` for the format and
:mod:`vsredund.check.compare` for the rules) and prints one line per scenario as it finishes (status and wall
time). On a failure it adds the failing scenarios' metric table (scenario, metric, expected, measured,
verdict), every regression with what moved and by how much, and a command that would accept the change
(``--update``, with the scenario's bundled name or, for a user's own file, its path). ``-v`` prints every
metric of every scenario and a summary table.

Exit codes: 0 everything matches (or ``--update`` rewrote the golden files); 1 a metric regressed, a
scenario has no golden file, or a run crashed; 2 bad input (unknown scenario, invalid scenario or golden file).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, check_output

if TYPE_CHECKING:
    from vsredund.check import ScenarioReport, Target

ORDER = 10


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def _shown(path: str | Path) -> str:
    """A path relative to the working directory when it lies below it (shorter messages)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _rerun_hint(target: Target, args: argparse.Namespace, *extra: str) -> str:
    """A command that selects this very scenario again: its bundled name, else its path (a user's own file)."""
    words = ["vsredund", "check", target.bundled_as or _shown(target.path)]
    if args.golden is not None:
        words += ["--golden", _shown(args.golden)]
    return shlex.join([*words, *extra])


def _print_details(s: ScenarioReport, target: Target, args: argparse.Namespace) -> None:
    from vsredund import check as chk

    if s.status == chk.ERROR:
        print(f"ERROR {s.name}: the run failed: {s.error}")
        print(f"  reproduce: `{shlex.join(['vsredund', 'run', target.bundled_as or _shown(target.path)])}`")
    elif s.status == chk.NO_EXPECTATION:
        hint = _rerun_hint(target, args, "--update")
        print(f"NO EXPECTATION {s.name}: no {_shown(s.golden_path)}; create it with `{hint}` and review it")
    elif s.regressions:
        verb = "moved (golden updated)" if s.updated else "REGRESSION"
        for r in s.regressions:
            print(f"{verb} {s.name}: {r.message()}")
        if not s.updated:
            print(f"  if the change is intended: `{_rerun_hint(target, args, '--update')}`, then review the diff")


def _cmd_check(args: argparse.Namespace) -> int:
    from vsredund import check as chk

    if args.report is not None:
        check_output("--report", args.report, folder=True)
    if args.update:  # the golden files are rewritten there
        check_output("--golden", args.golden or chk.golden_dir(), folder=True)
    targets = chk.select_targets(args.scenarios, quick=args.quick, golden=args.golden)
    if not targets:
        print("vsredund check: no scenario selected", file=sys.stderr)
        return EXIT_OK

    def progress(rep: ScenarioReport, done: int, total: int) -> None:
        print(f"[{done}/{total}] {chk.status_line(rep)}", flush=True)

    print(
        f"vsredund check: {len(targets)} scenario(s), {args.jobs} job(s)"
        f"{', updating golden files' if args.update else ''}",
        file=sys.stderr,
        flush=True,
    )
    report = chk.check(targets, jobs=args.jobs, update=args.update, golden=args.golden, on_done=progress)

    # Details only where they are needed: every metric with -v, else the metrics of the scenarios that failed.
    shown = report.scenarios if args.verbose else [s for s in report.scenarios if s.failed]
    if shown:
        print()
        print(chk.metric_table(shown))
    if args.verbose:
        print()
        print(chk.summary_table(report))
    if shown:
        print()
    for s, target in zip(report.scenarios, targets, strict=True):
        for w in s.warnings:
            print(f"warning: {w}")
        if s.updated:
            print(f"wrote {_shown(s.golden_path)} (review the diff)")
        _print_details(s, target, args)
    if args.report is not None:
        for path in chk.write_reports(report, args.report):
            print(f"wrote {_shown(path)}")
    counts = report.counts()
    print(
        f"{len(report.scenarios)} scenario(s): {counts[chk.PASS]} passed, {counts[chk.FAIL]} regressed, "
        f"{counts[chk.NO_EXPECTATION]} without expectation, {counts[chk.ERROR]} failed to run "
        f"({report.wall_time_s:.1f} s wall, {sum(s.wall_time_s for s in report.scenarios):.1f} s of runs)"
    )
    return EXIT_OK if report.ok else EXIT_FAILED


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="regression check of convergence metrics against tests/golden/",
        description=(
            "Run scenarios and compare their convergence metrics with the reviewed expectations in the golden "
            "files (one per scenario name). Exit 0 if everything matches, 1 on a regression, a missing golden "
            "file or a failed run, 2 on bad input."
        ),
    )
    p.add_argument(
        "scenarios", nargs="*", metavar="NAME|PATH", help="bundled scenario names or .toml paths (default: all bundled)"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help='only the quick subset: every free-camera scenario plus those whose golden file says "quick": true',
    )
    p.add_argument("--jobs", "-j", type=_positive_int, default=1, metavar="N", help="parallel worker processes")
    p.add_argument(
        "--update",
        action="store_true",
        help="rewrite the golden files from the measured values (hand-set tolerances kept); review the diff",
    )
    p.add_argument(
        "--report",
        type=Path,
        default=None,
        metavar="DIR",
        help="write check-report.json and check-report.xml (JUnit) here (nothing is written without it)",
    )
    p.add_argument(
        "--golden",
        type=Path,
        default=None,
        metavar="DIR",
        help="golden files folder, <DIR>/<scenario name>.json (default: tests/golden of the checkout vsredund runs "
        "from; required with an installed wheel)",
    )
    p.add_argument(
        "--verbose",
        "-v",
        action="store_true",
        help="print every metric of every scenario and a summary table (default: one line per scenario, "
        "details of failures only)",
    )
    p.set_defaults(func=_cmd_check)
