"""`--scheduler`: a real Dask scheduler and two workers as local processes; the same results as the local
backend, and a worker killed mid-sweep loses nothing."""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from sweep_helpers import FAST_SPEC, comparable, env, kill_group, sweep_process, wait_for, write_spec

import vsredund
from vsredund.sweep.backends import LocalBackend
from vsredund.sweep.execute import run_sweep
from vsredund.sweep.results import PARTS_DIR, read_results
from vsredund.sweep.spec import load_spec

pytest.importorskip("distributed", reason="dask.distributed is not installed (the 'distributed' extra)")
pytestmark = pytest.mark.slow
DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(*args: str) -> subprocess.Popen[bytes]:
    command = [str(DASK) if DASK.exists() else shutil.which("dask") or "dask", *args]
    return subprocess.Popen(
        command, env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )


@pytest.fixture
def cluster():
    """(address, [worker processes]): a scheduler and two single-threaded workers on 127.0.0.1."""
    from distributed import Client

    address = f"tcp://127.0.0.1:{_free_port()}"
    processes = [_start("scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1], "--no-dashboard")]
    try:
        workers = [_start("worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard") for _ in range(2)]
        processes += workers
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
        yield address, workers
    finally:
        for process in reversed(processes):
            kill_group(process)


@pytest.fixture
def spec_and_reference(tmp_path):
    spec_path = write_spec(tmp_path, FAST_SPEC.format(runs=150))
    run_sweep(load_spec(spec_path), tmp_path / "local", LocalBackend(2), vsredund.run, progress=False)
    return spec_path, comparable(read_results(tmp_path / "local")[0])


def test_dask_gives_the_local_results(cluster, spec_and_reference, tmp_path):
    address, _ = cluster
    spec_path, reference = spec_and_reference
    process = sweep_process(spec_path, "--out", tmp_path / "dask", "--scheduler", address)
    _, err = process.communicate(timeout=300)
    assert process.returncode == 0, err
    rows, _ = read_results(tmp_path / "dask")
    assert comparable(rows) == reference
    assert len({r["worker"] for r in rows}) == 2


def test_a_worker_killed_mid_sweep_loses_nothing(cluster, spec_and_reference, tmp_path):
    address, workers = cluster
    spec_path, reference = spec_and_reference
    out = tmp_path / "dask"
    process = sweep_process(spec_path, "--out", out, "--scheduler", address)
    try:
        wait_for(lambda: any((out / PARTS_DIR).glob("part-*.parquet")), 120, "the first finished runs")
        kill_group(workers[0])
        _, err = process.communicate(timeout=300)
    finally:
        kill_group(process)
    assert process.returncode == 0, err
    rows, _ = read_results(out)
    assert comparable(rows) == reference  # every run, none an error: the other worker took over
