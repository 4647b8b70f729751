"""The FMU sent to a Dask worker: written once into its local directory, checked before its first run;
threads of one worker load their FMU instances one at a time.

A worker is stood in for by its two attributes the plugin and the tasks use; the real thing, with
``dask worker`` processes, is test_cluster.py.
"""

import dataclasses
import hashlib
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import fmpy.fmi1
import pytest

from phaseplane.fmi.driver import FmuFileError
from phaseplane.studies.cluster import ShipFmu
from phaseplane.studies.runners import ShippedFmu, cached_runner, close_runners, fmu_guid
from phaseplane.studies.runs import make_run, run_task
from phaseplane.studies.settings import RunSettings


@pytest.fixture
def worker(tmp_path, monkeypatch):
    """A stand-in Dask worker with its own local directory, as ``distributed.get_worker()`` returns it."""
    import distributed

    worker = SimpleNamespace(local_directory=str(tmp_path / "worker"), address="tcp://127.0.0.1:1")
    monkeypatch.setattr(distributed, "get_worker", lambda: worker)
    yield worker
    close_runners()


def test_the_shipped_fmu_is_checked_before_its_first_run(fmu_path, worker):
    data = fmu_path.read_bytes()
    fmu = ShippedFmu(hashlib.sha256(data).hexdigest(), fmu_guid(fmu_path), fmu_path.name)
    with pytest.raises(FmuFileError, match="was not received by worker tcp://127.0.0.1:1"):
        cached_runner(fmu)  # never the client's path instead
    ShipFmu(data, fmu).setup(worker)
    copy = fmu.copy_in(worker.local_directory)
    assert copy.read_bytes() == data and copy.parent.name == fmu.sha256
    copy.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))  # a byte changed on the worker's disk
    with pytest.raises(FmuFileError, match="holds a changed copy"):
        cached_runner(fmu)
    ShipFmu(data, fmu).setup(worker)  # set up again (a restarted worker): the copy is rewritten
    with pytest.raises(FmuFileError, match="has the GUID"):
        cached_runner(dataclasses.replace(fmu, guid="not-the-client-s"))
    run = make_run({"Omega": 9.0}, RunSettings(t_transient=1.0, periods=3, steps_per_period=32), fmu.guid)
    assert run_task(run, fmu) == run_task(run, str(fmu_path))  # the copy runs as the original


def test_a_plugin_refuses_changed_bytes_and_another_version(fmu_path, worker):
    data = fmu_path.read_bytes()
    fmu = ShippedFmu(hashlib.sha256(data).hexdigest(), fmu_guid(fmu_path), fmu_path.name)
    with pytest.raises(FmuFileError, match="arrived changed at worker"):
        ShipFmu(data[:-1], fmu).setup(worker)
    plugin = ShipFmu(data, fmu)
    plugin.version = "0.0.1"  # as a client of another phaseplane release would send it
    with pytest.raises(ValueError, match="the client 0.0.1: install the same version on every worker"):
        plugin.setup(worker)
    assert not fmu.copy_in(worker.local_directory).exists()


def test_threads_load_their_fmu_instances_one_at_a_time(fmu_path, monkeypatch):
    """fmpy changes into the FMU's binary folder while it loads it; two threads loading at once must not
    leave the process in one's folder, which is deleted when that instance is closed."""
    real_loader, inside = fmpy.fmi1.cdll, threading.Barrier(2, timeout=2)

    class SlowLoader:
        """Holds each load in the binary's folder until the other thread is there too (or 2 s pass)."""

        def LoadLibrary(self, path):
            try:
                inside.wait()
            except threading.BrokenBarrierError:
                pass  # loads one at a time: the other thread never came
            time.sleep(0.05)
            return real_loader.LoadLibrary(path)

    monkeypatch.setattr(fmpy.fmi1, "cdll", SlowLoader())
    start = os.getcwd()
    try:
        with ThreadPoolExecutor(2) as pool:
            list(pool.map(lambda _: cached_runner(str(fmu_path)), range(2)))
        assert os.getcwd() == start
    finally:
        os.chdir(start)
        close_runners()
