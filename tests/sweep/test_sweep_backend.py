"""The sweep's machinery around the runs: the engine choice without numba, the workers started before the plan
and released on every way out, the part files' pace."""

from __future__ import annotations

import multiprocessing
import sys

import pytest
from sweep_helpers import FAST_SPEC, write_spec

import vsredund
from vsredund.sweep import results
from vsredund.sweep.backends import LocalBackend
from vsredund.sweep.engine import NO_NUMBA, numba_installed, prepare_worker, run_compiled, select_engine
from vsredund.sweep.execute import run_sweep
from vsredund.sweep.results import PARTS_DIR, PartWriter
from vsredund.sweep.spec import SpecError, load_spec


def test_without_numba_the_default_engine_is_numpy_with_a_note(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # hidden from the import system
    assert not numba_installed()
    assert select_engine(None) == ("numpy", vsredund.run, NO_NUMBA)
    assert select_engine("compiled") == ("numpy", vsredund.run, NO_NUMBA)
    assert "numba cannot be imported" in NO_NUMBA


def test_the_engine_choice_does_not_import_numba_in_the_parent():
    """The parent only plans and writes: numba's import (~0.4 s) is the workers' business."""
    import subprocess

    code = "import sys; from vsredund.sweep.engine import select_engine as s; s(None); print('numba' in sys.modules)"
    assert (
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
        == "False"
    )


def test_prepare_worker_loads_the_kernel_only_for_the_compiled_engine():
    import numba  # a dependency of vsredund

    from vsredund.kernel import loop

    prepare_worker(vsredund.run)  # the numpy engine: nothing to load
    prepare_worker(run_compiled)
    assert isinstance(loop.free_camera_loop, numba.core.registry.CPUDispatcher)
    assert loop.free_camera_loop.signatures  # the machine code is there before the first real run


def test_a_refused_plan_releases_the_started_workers(tmp_path):
    bad = FAST_SPEC.format(runs=3).replace("uniform = [0.8, 1.2]", "uniform = [-1.2, -0.8]")  # gains <= 0
    spec = load_spec(write_spec(tmp_path, bad))
    backend = LocalBackend(2)
    with pytest.raises(SpecError, match="controller"):
        run_sweep(spec, tmp_path / "out", backend, vsredund.run, progress=False)
    assert multiprocessing.active_children() == []  # no worker left behind
    assert not (tmp_path / "out").exists()  # and nothing written


def test_part_files_wait_for_enough_rows_and_a_minimum_interval(tmp_path, monkeypatch):
    now = [100.0]
    monkeypatch.setattr(results.time, "monotonic", lambda: now[0])
    writer = PartWriter(tmp_path, flush_rows=2, flush_s=2.0, min_interval_s=0.25)

    def parts() -> int:
        return len(list((tmp_path / PARTS_DIR).glob("part-*.parquet")))

    row = {"run_id": "a", "status": "converged", "stop_reason": None, "metrics_json": "{}", "error": None}
    row.update(wall_time_s=0.1, worker="w")
    writer.add([row])
    assert parts() == 0  # one row, no time passed
    writer.add([dict(row, run_id="b")])
    assert parts() == 0  # enough rows, but within the minimum interval
    now[0] += 0.25
    writer.add([dict(row, run_id="c")])
    assert parts() == 1  # enough rows and the interval has passed
    now[0] += 2.0
    writer.add([dict(row, run_id="d")])
    assert parts() == 2  # one row only, but flush_s has passed: a slow sweep still writes every 2 s
    writer.add([dict(row, run_id="e")])
    writer.flush()
    assert parts() == 3 and set(results.read_outcomes(tmp_path)) == set("abcde")
