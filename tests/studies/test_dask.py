"""gearplay study --scheduler: the same rows on a Dask distributed cluster as locally."""

import json
import os
import socket
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

distributed = pytest.importorskip("distributed")

from gearplay.apps.cli import main  # noqa: E402

SHORT = ["--set", "simulation.duration=1.5", "--set", "simulation.output_rate=200"]
SRC = os.path.join(os.path.dirname(__file__), "..", "..", "src")


def _study(out, *args):
    return main(["study", "physical-test1", *SHORT, *args, "--quiet", "--out", str(out)])


def _same(a, b):
    ta = pq.read_table(str(a / "runs.parquet")).to_pylist()
    tb = pq.read_table(str(b / "runs.parquet")).to_pylist()
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sb["execution"]["backend"] == "dask"
    sa.pop("execution"), sb.pop("execution")
    assert ta == tb and sa == sb


def _cluster():
    from distributed import LocalCluster

    return LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0")


def test_local_cluster_gives_the_local_results(tmp_path):
    assert _study(tmp_path / "local", "--draws", "6", "--workers", "2") == 0
    with _cluster() as cluster:
        assert _study(tmp_path / "dask", "--draws", "6", "--scheduler", cluster.scheduler_address) == 0
    _same(tmp_path / "local", tmp_path / "dask")


def test_worst_case_search_on_a_local_cluster(tmp_path):
    """The search submits one batch per generation; the cluster gives the same search."""
    assert _study(tmp_path / "local", "--worst-case", "--draws", "12", "--workers", "2") == 0
    with _cluster() as cluster:
        assert _study(tmp_path / "dask", "--worst-case", "--draws", "12", "--scheduler", cluster.scheduler_address) == 0
    _same(tmp_path / "local", tmp_path / "dask")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_dask_scheduler_and_worker_processes(tmp_path):
    """`dask scheduler` and `dask worker` as separate processes (the way a cluster is started), preload included."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=os.path.abspath(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [subprocess.Popen([*dask, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(2.0)
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nworkers", "2",
                                       "--nthreads", "1", "--preload", "gearplay.studies.dask_preload"],
                                      env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        assert _study(tmp_path / "local", "--draws", "8", "--workers", "2") == 0
        assert _study(tmp_path / "dask", "--draws", "8", "--scheduler", addr) == 0
        _same(tmp_path / "local", tmp_path / "dask")
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_a_scheduler_without_workers_is_one_line_after_the_worker_wait():
    """Connecting is bounded by 5 s; the first worker gets WORKER_WAIT (a fresh `dask worker` with the
    preload imports numba and the package, more than 5 s on a busy machine)."""
    from distributed import LocalCluster

    from gearplay.studies.executor import WORKER_WAIT, DaskExecutor, SchedulerError

    assert DaskExecutor("tcp://127.0.0.1:1").worker_timeout == WORKER_WAIT >= 30.0
    with LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as cluster:
        t0 = time.monotonic()
        with pytest.raises(SchedulerError, match=r"no worker joined within 0\.5 s"):
            with DaskExecutor(cluster.scheduler_address, worker_timeout=0.5):
                pass
        assert time.monotonic() - t0 < 5.0
