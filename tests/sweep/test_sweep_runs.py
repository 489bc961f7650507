"""A sweep's rows are what `vsredund.run` gives for the same configs; errors are recorded; the CLI and report."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest
from sweep_helpers import FAST_SPEC, flaky_runner, write_spec

import vsredund
from vsredund.cli import main
from vsredund.sweep.backends import LocalBackend
from vsredund.sweep.execute import run_sweep
from vsredund.sweep.results import read_results
from vsredund.sweep.spec import load_spec, plan_runs

ARM_SPEC = """
base = "panda-case3e-analytic"
seed = 5
runs = 4
[set]
max_iterations = 60
[grid]
"controller.projector" = ["classic", "switched"]
[random]
"camera.start" = { around = "base", translation_m = 0.02, rotation_deg = 5 }
"""


def _assert_rows_equal_api(out_dir, spec):
    rows, meta = read_results(out_dir)
    plan = plan_runs(spec)
    assert len(rows) == len(plan)
    by_cell_draw = {(r["cell"], r["draw"]): r for r in rows}
    for run in plan:
        row = by_cell_draw[(run.cell, run.draw)]
        assert row["run_id"] == run.run_id
        for column, value in run.params.items():
            assert row[column] == value
        result = vsredund.run(run.scenario)
        assert row["status"] == result.status.value
        assert row["stop_reason"] == result.stop_reason
        for name, value in result.metrics.items():
            got = json.loads(row[name]) if isinstance(value, list | dict) else row[name]
            assert got == value, name  # exact: the same computation, floats through Parquet and JSON unchanged
    return rows, meta


@pytest.mark.slow
def test_free_camera_sweep_of_200_runs_equals_the_api(tmp_path):
    spec = load_spec(write_spec(tmp_path, FAST_SPEC.format(runs=100)))
    run_sweep(spec, tmp_path / "out", LocalBackend(2), vsredund.run, progress=False)
    rows, meta = _assert_rows_equal_api(tmp_path / "out", spec)
    assert len(rows) == 200
    assert meta["grid_columns"] == ["controller.projector"]
    assert meta["random_columns"] == ["camera.start", "controller.gain"]
    assert 0 < sum(r["converged"] for r in rows) < 200  # the spec gives both outcomes: the report has work
    assert len({r["worker"] for r in rows}) == 2  # both worker processes ran batches


@pytest.mark.slow
def test_kinematic_arm_sweep_equals_the_api(tmp_path):
    spec = load_spec(write_spec(tmp_path, ARM_SPEC))
    run_sweep(spec, tmp_path / "out", LocalBackend(2), vsredund.run, progress=False)
    rows, _ = _assert_rows_equal_api(tmp_path / "out", spec)
    assert len(rows) == 8
    assert all(r["min_joint_margin"] is not None for r in rows)


def test_the_compiled_engine_gives_the_numpy_rows_to_round_off(tmp_path):
    """The sweep's default engine: the kernel's metrics equal the numpy reference's (counts exactly, floats
    to 1e-12 relative: the kernel agrees with the reference to 1e-12 in every logged column)."""
    from vsredund.sweep.engine import run_compiled, select_engine

    assert select_engine(None)[0] == "compiled"
    spec = load_spec(write_spec(tmp_path, FAST_SPEC.format(runs=5)))
    run_sweep(spec, tmp_path / "compiled", LocalBackend(1), run_compiled, progress=False)
    run_sweep(spec, tmp_path / "numpy", LocalBackend(1), vsredund.run, progress=False)
    compiled = {(r["cell"], r["draw"]): r for r in read_results(tmp_path / "compiled")[0]}
    reference = {(r["cell"], r["draw"]): r for r in read_results(tmp_path / "numpy")[0]}
    assert compiled.keys() == reference.keys() and len(compiled) == 10
    for key, row in reference.items():
        for column, value in row.items():
            if column in ("wall_time_s", "worker"):
                continue
            if isinstance(value, float) and not isinstance(value, bool):
                assert compiled[key][column] == pytest.approx(value, rel=1e-12, abs=1e-15), column
            else:
                assert compiled[key][column] == value, column


def test_a_run_that_raises_is_recorded_not_fatal(tmp_path):
    spec = load_spec(
        write_spec(tmp_path, FAST_SPEC.format(runs=6).replace("max_iterations = 250", "max_iterations = 5"))
    )
    run_sweep(spec, tmp_path / "out", LocalBackend(1), flaky_runner, progress=False)
    rows, _ = read_results(tmp_path / "out")
    failing = [r for r in rows if r["controller.gain"] > 1.1]
    assert failing and len(failing) < len(rows)
    for row in rows:
        if row in failing:
            assert row["status"] == "error"
            assert row["error"] == f"RuntimeError: refusing gain {row['controller.gain']}"
            assert row["iterations"] is None
        else:
            assert row["status"] == "not converged" and row["iterations"] == 5 and row["error"] is None


def test_cli_sweep_then_report(tmp_path, capsys):
    path = write_spec(tmp_path, FAST_SPEC.format(runs=4))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--engine", "compiled"]) == 0
    captured = capsys.readouterr()
    assert "8 rows, 8 distinct runs, 0 already done" in captured.err
    assert "\r" not in captured.err  # no progress bar: stderr is not a terminal (tests/sweep/test_sweep_edges.py)
    assert pq.read_table(out / "results.parquet").num_rows == 8
    # run again: everything is done, nothing runs
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert "8 already done" in capsys.readouterr().err
    assert main(["sweep-report", str(out), "--plot", str(tmp_path / "fig.png")]) == 0
    report = capsys.readouterr().out
    assert "projector=classic" in report and "projector=switched" in report
    assert "McNemar p =" in report and "sign test p =" in report
    assert (tmp_path / "fig.png").stat().st_size > 10_000
    assert main(["sweep-report", str(tmp_path / "nowhere")]) == 2
