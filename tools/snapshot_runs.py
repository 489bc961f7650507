"""Run scenarios and write their outputs under one folder, or compare two such folders byte for byte.

Used for behaviour-preserving refactors: snapshot before, snapshot after, compare.

    python tools/snapshot_runs.py run OUT_DIR [--only-deterministic] [NAME ...]
    python tools/snapshot_runs.py compare BEFORE_DIR AFTER_DIR

`run` calls the `vsredund` CLI of the current interpreter (``python -m vsredund.cli``), so a checkout put on
PYTHONPATH is what runs. `compare` prints one line per scenario and exits 1 on any difference.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tomllib
from pathlib import Path


def _deterministic(path: Path) -> bool:
    """Free camera, or an arm on the analytic projection (kinematic or dynamic): no rendering."""
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    return raw.get("plant") == "free-camera" or raw.get("vision", {}).get("features") == "analytic"


def run(out: Path, names: list[str], only_deterministic: bool, scenarios: Path) -> int:
    paths = sorted(scenarios.glob("*.toml"))
    selected = [p for p in paths if (not names or p.stem in names) and (not only_deterministic or _deterministic(p))]
    for p in selected:
        proc = subprocess.run(
            [sys.executable, "-m", "vsredund.cli", "run", p.stem, "--out", str(out / p.stem)],
            capture_output=True,
            text=True,
            check=False,
        )
        print(f"{p.stem}: exit {proc.returncode}")
        if proc.returncode not in (0, 1):
            print(proc.stderr, file=sys.stderr)
            return 2
    return 0


def compare(before: Path, after: Path) -> int:
    bad = 0
    for folder in sorted(p for p in before.iterdir() if p.is_dir()):
        for name in ("trajectory.csv", "metrics.json"):
            a, b = folder / name, after / folder.name / name
            same = b.is_file() and a.read_bytes() == b.read_bytes()
            bad += not same
            print(f"{folder.name}/{name}: {'identical' if same else 'DIFFERENT'}")
    print(f"{bad} file(s) differ")
    return 1 if bad else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    r.add_argument("names", nargs="*")
    r.add_argument("--only-deterministic", action="store_true")
    r.add_argument("--scenarios", type=Path, required=True, help="folder of the scenario files to run")
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    args = parser.parse_args()
    if args.cmd == "run":
        return run(args.out, args.names, args.only_deterministic, args.scenarios)
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
