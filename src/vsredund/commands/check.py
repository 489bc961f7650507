"""`vsredund check [NAME|PATH ...] [--quick] [--jobs N] [--update] [--report DIR] [--golden DIR]`.

Runs scenarios (every bundled one by default), compares their metrics with the golden files
(``tests/golden/<scenario name>.json``, see :mod:`vsredund.check` for the format) and prints a table
(scenario, metric, expected, measured, verdict), one progress line per finished scenario on stderr, each
scenario's wall time, and every regression with what moved and by how much.

Exit codes: 0 everything matches (or ``--update`` rewrote the golden files); 1 a metric regressed, a
scenario has no golden file, or a run crashed; 2 bad input (unknown scenario, invalid scenario or golden file).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vsredund.cli_util import EXIT_FAILED, EXIT_OK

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


def _cmd_check(args: argparse.Namespace) -> int:
    from vsredund import check as chk

    targets = chk.select_targets(args.scenarios, quick=args.quick, golden=args.golden)
    if not targets:
        print("vsredund check: no scenario selected", file=sys.stderr)
        return EXIT_OK

    def progress(rep: chk.ScenarioReport, done: int, total: int) -> None:
        what = rep.status
        if rep.status == chk.FAIL:
            what += " (" + ", ".join(r.metric for r in rep.regressions) + ")"
        if rep.updated:
            what += ", golden updated"
        print(f"[{done}/{total}] {rep.name}: {what} in {rep.wall_time_s:.2f} s", file=sys.stderr, flush=True)

    print(
        f"vsredund check: {len(targets)} scenario(s), {args.jobs} job(s)"
        f"{', updating golden files' if args.update else ''}",
        file=sys.stderr,
        flush=True,
    )
    report = chk.check(targets, jobs=args.jobs, update=args.update, golden=args.golden, on_done=progress)

    print(chk.metric_table(report))
    print()
    print(chk.summary_table(report))
    print()
    for s in report.scenarios:
        for w in s.warnings:
            print(f"warning: {w}")
        if s.updated:
            print(f"wrote {_shown(s.golden_path)} (review the diff)")
        if s.status == chk.ERROR:
            print(f"ERROR {s.name}: the run failed: {s.error}")
        elif s.status == chk.NO_EXPECTATION:
            print(
                f"NO EXPECTATION {s.name}: no {_shown(s.golden_path)}; "
                f"run `vsredund check {s.name} --update` and review it"
            )
        elif s.regressions:
            verb = "moved (golden updated)" if s.updated else "REGRESSION"
            for r in s.regressions:
                print(f"{verb} {s.name}: {r.message()}")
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
    p.set_defaults(func=_cmd_check)
