"""How much a scenario's metrics move under what legitimately varies: the measurement behind a golden tolerance.

    python tools/golden_spread.py NAME [--eps 1e-4] [--runs 5] [--set controller.gain=0.52]

Runs the scenario once as written and RUNS − 1 times with its [camera] start moved by EPS·N(0, 1) in each of
its six components (m and deg): a stand-in for round-off and library changes, which move a deterministic
run by ulps and a rendered one by sub-pixel corner shifts. Prints, per numeric metric, the base value and
the spread (max − min) over the runs. ``--set KEY=VALUE`` (dotted scenario keys, repeatable) applies a
change to every run, e.g. the mutation a golden must catch. tests/golden/README.md records the spreads
measured with this and the tolerances set from them (three times the spread, with floors).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from vsredund.build import build_loop
from vsredund.check.values import flatten_metrics, is_number, plain
from vsredund.config import load_scenario, resolve_scenario
from vsredund.metrics import compute_metrics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name")
    parser.add_argument("--eps", type=float, default=1e-4, help="start perturbation scale (m and deg)")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="JSON value")
    args = parser.parse_args()
    changes = {k: json.loads(v) for k, v in (item.split("=", 1) for item in args.set)}
    base = load_scenario(resolve_scenario(args.name))
    start = np.array(base.to_mapping()["camera"]["start"], dtype=float)
    rng = np.random.default_rng(0)
    runs = []
    for i in range(args.runs):
        moved = start if i == 0 else start + args.eps * rng.normal(size=6)
        scenario = base.with_({**changes, "camera.start": moved.tolist()})
        runs.append(flatten_metrics(plain(compute_metrics(build_loop(scenario).run()))))
    for metric, value in runs[0].items():
        if is_number(value):
            values = np.array([r.get(metric, np.nan) for r in runs], dtype=float)
            print(f"{metric:32s} base {value:.6g}  spread {values.max() - values.min():.3g}")
        else:
            print(f"{metric:32s} {sorted({json.dumps(r.get(metric)) for r in runs})}")


if __name__ == "__main__":
    main()
