"""The regression check itself, in the normal pytest run: the quick subset against tests/golden/."""

from __future__ import annotations

import pytest

from vsredund import check as chk


@pytest.mark.slow  # runs the quick subset of the check (CI runs the whole check)
def test_quick_subset_matches_golden():
    report = chk.check(chk.select_targets([], quick=True))
    problems = [f"{s.name}: {s.status} {s.error or ''}" for s in report.scenarios if s.status == chk.ERROR]
    problems += [f"{s.name}: {r.message()}" for s in report.scenarios for r in s.regressions]
    problems += [f"{s.name}: no golden file" for s in report.scenarios if s.status == chk.NO_EXPECTATION]
    assert report.ok, "\n".join(problems)
