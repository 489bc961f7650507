"""Mutation run of the control core, the servo loop, the metrics and the check tool, outside CI (slow: it runs
the covering tests once per mutant).

    python tools/mutation.py                          # every mutant, then the per-module table
    python tools/mutation.py 'vsredund.servo*'        # only the mutants whose names match (fnmatch)
    python tools/mutation.py --summary                # the per-module table of the last run, nothing re-run

What is mutated and which tests run per mutant live in pyproject.toml [tool.mutmut]: control/, servo.py,
trajectory.py, metrics.py and check/, against the fast tests of tests/control, tests/servo, tests/check,
tests/metrics and tests/scenarios/test_paper_claims.py (never a `slow` one, nor the multi-second ones that run
the loop in another process). mutmut's stats run maps each function to the tests that execute it and a mutant runs only
those, so a check/ mutant never runs a control property test. mutmut keeps its results in mutants/
(git-ignored) and re-runs only mutants whose function changed. One worker, at low priority: the machines
this runs on are shared. CI=1 selects the derandomised hypothesis profile (tests/conftest.py), so two runs
on the same code draw the same examples and give the same score. Scores are recorded in tests/MUTATION.md.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# mutmut's status names; a timeout means the mutant made the tests hang, i.e. they noticed it.
DETECTED = {"killed", "timeout", "caught by type check", "segfault"}
# "vsredund.check.compare.x_equal__mutmut_3", "vsredund.servo.xǁServoLoopǁstep__mutmut_12": the module is the
# dotted path before the mangled function name (x_ for a function, xǁ for a method)
RESULT_LINE = re.compile(r"^\s+(?P<name>vsredund\.(?P<module>\w+(?:\.\w+)*?)\.x[_ǁ]\S+): (?P<status>.+)$")


def mutmut(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, CI="1", MUJOCO_GL="egl")
    command = ["nice", "-n", "10", sys.executable, "-m", "mutmut", *args]
    return subprocess.run(command, cwd=ROOT, env=env, text=True, capture_output=args[0] == "results", check=False)


def summary() -> int:
    """Print a markdown table of the last run per module (score = detected / checked) and the mutants that
    were checked and not detected; 1 if there is no result yet."""
    results = mutmut("results", "--all", "true")
    counts: dict[str, Counter[str]] = defaultdict(Counter)
    undetected: list[str] = []
    for line in results.stdout.splitlines():
        match = RESULT_LINE.match(line)
        if match is None:
            continue
        counts[match["module"]][match["status"]] += 1
        if match["status"] not in DETECTED | {"not checked"}:
            undetected.append(f"{match['name']}: {match['status']}")
    if not counts:
        print("no mutation results: run `python tools/mutation.py` first", file=sys.stderr)
        return 1
    print("| module | mutants | checked | detected | survived | no tests | score |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for module, c in sorted(counts.items()):
        total = sum(c.values())
        checked = total - c["not checked"]
        detected = sum(c[s] for s in DETECTED)
        score = f"{100.0 * detected / checked:.1f} %" if checked else "–"
        path = module.replace(".", "/") + ".py"
        print(f"| {path} | {total} | {checked} | {detected} | {c['survived']} | {c['no tests']} | {score} |")
    print("\nnot detected:")
    for name in undetected:
        print(f"  {name}")
    return 0


def main(argv: list[str]) -> int:
    if argv[:1] == ["--summary"]:
        return summary()
    run = mutmut("run", "--max-children", "1", *argv)
    if run.returncode != 0:
        print(f"mutmut run exited with {run.returncode}", file=sys.stderr)
        return run.returncode
    return summary()


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
