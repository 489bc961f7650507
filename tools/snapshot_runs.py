"""Run scenarios and write their outputs under one folder, or compare two such folders byte for byte.

Used for behaviour-preserving refactors: snapshot before, snapshot after, compare.

    python tools/snapshot_runs.py run OUT_DIR [--only-deterministic] [NAME ...]
    python tools/snapshot_runs.py compare BEFORE_DIR AFTER_DIR

`run` calls the `vsredund` CLI of the current interpreter (``python -m vsredund.cli``), so a checkout put on
PYTHONPATH is what runs. `compare` prints one line per scenario and exits 1 on any difference.

metrics.json's ``"provenance"`` key (scenario file and hash, resolved config, library versions: it names the
checkout's path and the versions, so it differs between checkouts by design) is the one part not compared:
the rest of the AFTER file must be byte for byte what BEFORE has. It is checked by removing the key and
writing the JSON back exactly as vsredund does (indent 2, sorted keys, a final newline): the bytes of a
file without the key are unchanged by that, so any other difference, even a float's last digit, shows.
"""

from __future__ import annotations

import argparse
import json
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


IGNORED_METRICS_KEY = "provenance"


def _comparable(path: Path) -> bytes:
    """The file's bytes; for metrics.json, without the provenance key (see the module docstring)."""
    data = path.read_bytes()
    if path.name != "metrics.json":
        return data
    metrics = json.loads(data)
    if IGNORED_METRICS_KEY not in metrics:
        return data
    del metrics[IGNORED_METRICS_KEY]
    return (json.dumps(metrics, indent=2, sort_keys=True) + "\n").encode("utf-8")


def compare(before: Path, after: Path) -> int:
    bad = 0
    for folder in sorted(p for p in before.iterdir() if p.is_dir()):
        for name in ("trajectory.csv", "metrics.json"):
            a, b = folder / name, after / folder.name / name
            same = b.is_file() and _comparable(a) == _comparable(b)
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
