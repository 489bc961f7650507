"""The goldens catch the changes issue 14 found them blind to: each mutation, applied to a copy of a bundled
scenario (or to a measured value), must be a regression of the check. The tolerances that make it so are
justified in tests/golden/README.md ("Why these numbers"); each test here fails on the looser golden."""

from __future__ import annotations

from pathlib import Path

import pytest

from vsredund import check as chk
from vsredund.check import golden_dir, load_golden
from vsredund.config import scenario_paths

RENDERED = sorted(p.stem for p in golden_dir().glob("*.json") if load_golden(p)["kind"] == chk.RENDERED)


def _mutated_copy(tmp_path: Path, name: str, old: str, new: str) -> Path:
    """The bundled scenario `name` with one textual change, under its own stem (so its golden file applies)."""
    text = scenario_paths()[name].read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


def _regressions(path: Path) -> list[str]:
    (report,) = chk.check(chk.select_targets([str(path)])).scenarios
    assert report.status in (chk.PASS, chk.FAIL), report.error
    return [r.metric for r in report.regressions]


def test_paper_case1a_fails_with_the_gain_changed_from_0_5_to_0_59(tmp_path):
    # the norm law's tail chatters (its last values are not compared), but its first iterations are
    # deterministic: the peak speed scales with λ (measured 0.4698 -> 0.5307 m/s), pinned to 0.1 %
    regressed = _regressions(_mutated_copy(tmp_path, "paper-case1a", "gain = 0.5 ", "gain = 0.59 "))
    assert "max_speed" in regressed and "max_angular_speed" in regressed


def test_paper_case1a_passes_unchanged(tmp_path):
    assert _regressions(_mutated_copy(tmp_path, "paper-case1a", "gain = 0.5 ", "gain = 0.5 ")) == []


@pytest.mark.slow  # one rendered run (about 5 s)
def test_a_rendered_golden_fails_with_a_4_percent_gain_change(tmp_path):
    regressed = _regressions(_mutated_copy(tmp_path, "panda-case3e", "gain = 0.5\n", "gain = 0.52\n"))
    assert "iterations" in regressed and "max_speed" in regressed  # measured 337 -> 325, +3.0 %


def _golden_value(name: str, metric: str) -> float:
    spec = load_golden(golden_dir() / f"{name}.json")["metrics"][metric]
    return float(spec["value"])


@pytest.mark.parametrize("name", RENDERED)
def test_a_halved_joint_margin_is_a_regression_of_every_rendered_arm_golden(name):
    golden = load_golden(golden_dir() / f"{name}.json")
    spec = golden["metrics"]["min_joint_margin"]
    halved = 0.5 * _golden_value(name, "min_joint_margin")
    assert chk.compare_metric("min_joint_margin", spec, halved).regressed
    # and a margin only 10 % smaller too: the rendered margin moves by < 0.1 % (tests/golden/README.md)
    assert chk.compare_metric("min_joint_margin", spec, 0.9 * _golden_value(name, "min_joint_margin")).regressed


def test_two_percent_of_g_through_p_e_is_a_regression_of_ur5_classic():
    # P_e = 0 exactly for the UR5's full-rank 8×6 J_e: any leak of g is a change of behaviour
    spec = load_golden(golden_dir() / "ur5-classic.json")["metrics"]["secondary_share"]
    assert chk.compare_metric("secondary_share", spec, 0.02).regressed
    assert not chk.compare_metric("secondary_share", spec, 0.0).regressed
