"""One check: run the targets, judge each run against its golden file and, with ``update``, rewrite it."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from vsredund.check.compare import MetricResult, compare, new_metrics
from vsredund.check.golden import golden_dir, write_golden
from vsredund.check.policy import scenario_kind
from vsredund.check.runner import RunResult, run_scenarios
from vsredund.check.targets import Target
from vsredund.check.update import updated_golden

PASS, FAIL, NO_EXPECTATION, ERROR = "pass", "regressed", "no expectation", "error"


@dataclass
class ScenarioReport:
    name: str
    path: str
    plant: str
    kind: str
    golden_path: str
    wall_time_s: float
    status: str  # pass, regressed, no expectation, error
    results: list[MetricResult] = field(default_factory=list)  # against the golden file as it was before
    error: str | None = None
    updated: bool = False  # --update rewrote the golden file
    warnings: list[str] = field(default_factory=list)

    @property
    def regressions(self) -> list[MetricResult]:
        return [r for r in self.results if r.regressed]

    @property
    def failed(self) -> bool:
        return self.status in (FAIL, NO_EXPECTATION, ERROR)


@dataclass
class CheckReport:
    scenarios: list[ScenarioReport]
    golden_dir: str
    update: bool
    wall_time_s: float
    jobs: int

    @property
    def ok(self) -> bool:
        return not any(s.failed for s in self.scenarios)

    def counts(self) -> dict[str, int]:
        out = {PASS: 0, FAIL: 0, NO_EXPECTATION: 0, ERROR: 0}
        for s in self.scenarios:
            out[s.status] += 1
        return out


def judge(target: Target, run: RunResult, *, update: bool = False) -> ScenarioReport:
    """One run against its target's golden file; with `update`, the file rewritten from the run.

    With `update`, a scenario whose file changed still lists what moved (against the old file) but its
    status is "pass": the diff of the golden folder is what gets reviewed."""
    t = target
    rep = ScenarioReport(t.name, run.path, t.plant, t.kind, str(t.golden_path), run.wall_time_s, PASS, error=run.error)
    if run.metrics is None:
        rep.status = ERROR
        return rep
    rep.kind = scenario_kind(target.scenario, run.metrics)
    if target.golden is not None:
        rep.results = compare(target.golden, run.metrics)
        rep.status = FAIL if rep.regressions else PASS
    else:
        rep.results = new_metrics(run.metrics, "no golden file")
        rep.status = NO_EXPECTATION
    if update:
        new, rep.warnings = updated_golden(
            target.golden, target.name, target.plant, rep.kind, run.metrics, tolerance=target.tolerance
        )
        rep.updated = write_golden(target.golden_path, new)
        recheck = [x for x in compare(new, run.metrics) if x.regressed]
        # cannot happen by construction; say so loudly rather than pass silently
        rep.warnings += [f"{target.name}: still regressed after --update: {x.message()}" for x in recheck]
        rep.status = FAIL if recheck else PASS
    return rep


def check(
    targets: Sequence[Target],
    *,
    jobs: int = 1,
    update: bool = False,
    golden: Path | None = None,
    on_done: Callable[[ScenarioReport, int, int], None] | None = None,
) -> CheckReport:
    """Run `targets`, compare with their golden files and, with `update`, rewrite those files (see :func:`judge`).

    `on_done(report, done, total)` is called as each scenario finishes (for a progress line)."""
    t0 = time.perf_counter()
    by_path = {str(t.path): t for t in targets}
    reports: dict[str, ScenarioReport] = {}

    def finish(run: RunResult) -> None:
        reports[run.path] = judge(by_path[run.path], run, update=update)
        if on_done is not None:
            on_done(reports[run.path], len(reports), len(targets))

    run_scenarios([str(t.path) for t in targets], jobs=jobs, on_done=finish)
    ordered = [reports[str(t.path)] for t in targets]
    return CheckReport(ordered, str(golden or golden_dir()), update, time.perf_counter() - t0, jobs)
