"""The engines comparison's arithmetic and report, on made-up timings (nothing is timed here)."""

from __future__ import annotations

import pytest

from vsredund.bench.engines import ENGINES, _add_engine, print_engine_ratios


def _results() -> dict[str, float]:
    out: dict[str, float] = {}
    # numpy: 101 iterations in 4.1 ms, the 1-iteration run 0.14 ms -> (4.1 - 0.14) / 100 = 39.6 us an iteration
    _add_engine(out, ENGINES[0], "case", 101, 4.1e-3, 0.14e-3)
    # compiled: 101 iterations in 0.21 ms, 1 iteration in 0.012 ms -> 1.98 us an iteration
    _add_engine(out, ENGINES[1], "case", 101, 0.21e-3, 0.012e-3)
    # ViSP: 100 iterations in 0.8 ms, 1 iteration in 0.011 ms -> 0.789 / 99 ms = 7.97 us an iteration
    _add_engine(out, ENGINES[2], "case", 100, 0.8e-3, 0.011e-3)
    return out


def test_one_iteration_is_the_marginal_cost_and_the_rest_is_fixed():
    out = _results()
    per_it = out["numpy reference: one iteration, marginal (T_n - T_1)/(n - 1)"]
    assert per_it == pytest.approx(39.6e-6)
    assert out["numpy reference: fixed cost of a run, T_1 - one iteration"] == pytest.approx(0.14e-3 - 39.6e-6)
    assert out["numpy reference: case whole run (101 it.)"] == 4.1e-3
    # the fixed cost and n iterations make the whole run again
    assert out["numpy reference: fixed cost of a run, T_1 - one iteration"] + 101 * per_it == pytest.approx(4.1e-3)


def test_the_report_gives_the_ratios_and_the_goal(capsys):
    print_engine_ratios(_results(), goal_us=40.0)
    lines = capsys.readouterr().out.splitlines()
    numpy_row = next(line for line in lines if line.startswith("numpy reference"))
    assert numpy_row.split()[2:] == ["39.60", "us", "4.100", "ms", "101", "243.9"]  # 1 / 4.1 ms = 243.9 runs/s
    visp_it = 0.789e-3 / 99
    ratios = {line.split(":")[0]: line.split(":")[1].split() for line in lines if " / " in line}
    assert float(ratios["numpy / ViSP"][0]) == pytest.approx(39.6e-6 / visp_it, abs=5e-4)
    assert float(ratios["numpy / ViSP"][3]) == pytest.approx(4.1 / 0.8, abs=5e-4)  # per whole run
    assert float(ratios["compiled / numpy"][0]) == pytest.approx(1.98 / 39.6, abs=5e-4)
    assert "goal: numpy reference <= 40 us an iteration: 39.60 us, met" in lines
    print_engine_ratios(_results(), goal_us=39.0)
    assert "goal: numpy reference <= 39 us an iteration: 39.60 us, NOT met" in capsys.readouterr().out


def test_the_report_without_visp_or_numba_leaves_their_rows_out(capsys):
    out = {k: v for k, v in _results().items() if not k.startswith(("ViSP", "compiled"))}
    print_engine_ratios(out)
    text = capsys.readouterr().out
    assert "numpy reference" in text and "ViSP" not in text and "compiled" not in text


def test_the_sweep_report_gives_runs_per_second_against_visp_and_the_efficiency(capsys):
    from vsredund.bench.engines import print_sweep_ratios

    results = {
        "sweep (compiled, --workers 1, one core): 1000 runs, wall end to end": 2.5,  # 400 runs/s
        "sweep (compiled, --workers 1, one core): marginal wall per run (1000 -> 5000 runs)": 1.25e-3,  # 800 runs/s
        "sweep (compiled, --workers 1): 5000 runs, wall end to end": 8.0,  # 625 runs/s
        "sweep (compiled, --workers 2): 5000 runs, wall end to end": 5.0,  # 1000 runs/s: 1000 / (2 * 625) = 80 %
        "numpy reference: case whole run (101 it.)": 4.1e-3,  # not a sweep: left out
    }
    print_sweep_ratios(results, visp_runs_per_s=320.0)
    lines = capsys.readouterr().out.splitlines()
    rates = {line.split(": ")[1]: line.split(": ")[2].split() for line in lines if "runs/s" in line}
    assert rates["1000 runs, wall end to end"][:2] == ["400.0", "runs/s"]
    assert rates["1000 runs, wall end to end"][3] == "1.25"  # 400 / 320
    assert rates["marginal wall per run (1000 -> 5000 runs)"][0] == "800.0"
    assert rates["marginal wall per run (1000 -> 5000 runs)"][3] == "2.50"
    assert lines[-1].startswith("sweep parallel efficiency, 2 workers (compiled, 5000 runs): 80%")
    assert len(lines) == 5
