"""`[controller] switch = "visp"`: ViSP 3.5's un-rescaled sigmoid, by hand and against ViSP itself.

The closed-form values come from eq 26 evaluated by hand at points where its exponent is a round number
(−12 (‖e‖ − e0)/(e1 − e0) + 6 = 6, 3, 0, −6). Where libvisp-dev is installed, tests/visp/case2b_visp.cpp
runs case 2b with ViSP's own vpServo + vpSimulatorCamera, and every iteration's twist must agree with ours.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.config import parse_scenario, scenario_paths
from vsredund.control import ControllerConfig, RedundancyController, Switch, switch_weight, visp_switch_weight
from vsredund.errors import ScenarioError

E0, E1 = 0.1, 0.7  # ViSP 3.5's hard-coded thresholds
AT_E0 = 1.0 / (1.0 + math.exp(6.0))  # exponent +6 at ‖e‖ = e0
AT_E1 = 1.0 / (1.0 + math.exp(-6.0))  # exponent −6 at ‖e‖ = e1
QUARTER = E0 + 0.25 * (E1 - E0)  # exponent −12/4 + 6 = 3


def test_visp_weight_closed_form():
    assert visp_switch_weight(E0 - 1e-12) == 0.0
    assert visp_switch_weight(E0) == pytest.approx(0.0024726231566347743, abs=1e-15)
    assert visp_switch_weight(QUARTER) == pytest.approx(1.0 / (1.0 + math.exp(3.0)), rel=1e-12)
    assert visp_switch_weight(0.5 * (E0 + E1)) == pytest.approx(0.5, abs=1e-15)
    assert visp_switch_weight(E1) == pytest.approx(0.9975273768433653, abs=1e-15)
    assert visp_switch_weight(E1 + 1e-12) == 1.0


def test_visp_weight_jumps_by_a_quarter_percent_at_both_ends():
    jump_e0 = visp_switch_weight(E0) - visp_switch_weight(E0 - 1e-12)
    jump_e1 = visp_switch_weight(E1 + 1e-12) - visp_switch_weight(E1)
    assert jump_e0 == pytest.approx(jump_e1, rel=1e-12)
    assert 0.0024 < jump_e0 < 0.0025  # 0.247 %
    # the paper's λ̄ has no jump there
    assert switch_weight(E0, E0, E1) == 0.0
    assert switch_weight(E1, E0, E1) == pytest.approx(1.0, abs=1e-15)


def test_paper_weight_is_the_visp_one_rescaled():
    paper = switch_weight(QUARTER, E0, E1, Switch.PAPER)
    visp = switch_weight(QUARTER, E0, E1, Switch.VISP)
    assert visp == visp_switch_weight(QUARTER)
    assert paper == pytest.approx((visp - AT_E0) / (AT_E1 - AT_E0), rel=1e-12)
    assert paper < visp  # rescaling from [λ0, λ1] to [0, 1] lowers the weight below the midpoint


def test_visp_weight_uses_the_configured_thresholds():
    # e0 = 0.1, e1 = 0.3: the midpoint 0.2 has exponent 0
    assert switch_weight(0.2, 0.1, 0.3, Switch.VISP) == pytest.approx(0.5, abs=1e-15)
    assert switch_weight(0.3, 0.1, 0.3, Switch.VISP) == pytest.approx(AT_E1, abs=1e-15)


def test_controller_reports_the_selected_weight():
    e = np.full(8, QUARTER / math.sqrt(8.0))  # ‖e‖ = QUARTER
    J = np.random.default_rng(3).normal(size=(8, 6))
    steps = {
        sw: RedundancyController(ControllerConfig(e0=E0, e1=E1, switch=sw)).compute(e, J) for sw in ("paper", "visp")
    }
    assert steps["visp"].switch_weight == pytest.approx(1.0 / (1.0 + math.exp(3.0)), rel=1e-12)
    assert steps["paper"].switch_weight == pytest.approx((steps["visp"].switch_weight - AT_E0) / (AT_E1 - AT_E0))
    assert ControllerConfig().switch is Switch.PAPER
    with pytest.raises(ValueError, match=r"\[controller\] switch = 'matlab' is not one of 'paper', 'visp'"):
        ControllerConfig(switch="matlab")  # type: ignore[arg-type]


def _case2b(**controller: object) -> dict:
    raw = tomllib.loads(scenario_paths()["paper-case2b"].read_text(encoding="utf-8"))
    raw["controller"].update(controller)
    return raw


def test_scenario_key():
    assert parse_scenario(_case2b(), "case2b.toml").controller.switch is Switch.PAPER
    assert parse_scenario(_case2b(switch="visp"), "case2b.toml").controller.switch is Switch.VISP
    with pytest.raises(
        ScenarioError, match=r"case2b.toml: \[controller\] switch = 'ViSP' is not one of 'paper', 'visp'"
    ):
        parse_scenario(_case2b(switch="ViSP"), "case2b.toml")


def _visp_program(tmp_path: Path) -> Path:
    pkg_config, compiler = shutil.which("pkg-config"), shutil.which("g++")
    if pkg_config is None or compiler is None:
        pytest.skip("needs pkg-config and g++ to build the ViSP reference program")
    flags = subprocess.run([pkg_config, "--cflags", "--libs", "visp"], capture_output=True, text=True)
    if flags.returncode != 0:
        pytest.skip("pkg-config finds no visp (install libvisp-dev to compare with ViSP itself)")
    exe = tmp_path / "case2b_visp"
    source = Path(__file__).parent / "visp" / "case2b_visp.cpp"
    subprocess.run([compiler, "-O1", "-o", str(exe), str(source), *flags.stdout.split()], check=True)
    return exe


@pytest.mark.slow  # compiles a C++ driver against ViSP
def test_visp_switch_reproduces_a_visp_trajectory(tmp_path):
    """Case 2b (eq 29) with e0 = 0.1, e1 = 0.7: ‖e‖ = 0.4 at the start, so it crosses the band to e0."""
    traj = build_loop(parse_scenario(_case2b(e0=E0, e1=E1, switch="visp"), "case2b-visp")).run()
    assert traj.converged
    ours = traj.twist()
    rows = np.loadtxt(
        subprocess.run(
            [str(_visp_program(tmp_path)), str(len(ours))], capture_output=True, text=True, check=True
        ).stdout.splitlines()
    )
    visp_norm, visp_twist = rows[:, 1], rows[:, 2:]
    in_band = (visp_norm >= E0) & (visp_norm <= E1)
    assert in_band[0] and not in_band[-1] and in_band.sum() > 50  # the run crosses the whole switching band
    np.testing.assert_allclose(traj.column("error_norm"), visp_norm, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours, visp_twist, rtol=0, atol=1e-12)
    # and the paper's λ̄ does not reproduce it: the comparison can tell the two apart
    paper = build_loop(parse_scenario(_case2b(e0=E0, e1=E1), "case2b-paper")).run().twist()
    n = min(len(paper), len(visp_twist))
    assert np.abs(paper[:n] - visp_twist[:n]).max() > 1e-6
