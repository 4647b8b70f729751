"""Sweeps on a real Dask cluster, started as a user starts one: ``dask scheduler`` and two ``dask worker``
processes, each in a directory of its own, none in the client's, so that no worker can find the FMU by the
client's (relative) path. Against the same sweep run serially: identical numbers with a worker killed
mid-sweep, with the client killed mid-sweep and started again (a part cut as well), and with two clients
started on the same result directory at once; freqresp and orbit on it too.
"""

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from store_checks import same_readings, stored_rows

from phaseplane import cli
from phaseplane.studies.cluster import dask_client

DASK = Path(sys.executable).with_name("dask")  # the distributed package's own command
# A result on its way from the killed worker is fetched again once the scheduler has given up connecting
# to it, after Dask's connect timeout (30 s by default): 5 s is ample on the loopback (README: On a cluster).
ENV = dict(os.environ, DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="5s")
N_RUNS = 24
SPEC = """\
[fixed]
Ampl = 1.0
[grid]
Luz = [0.0, 0.005, 0.01, 0.02]
Omega = [3.0, 5.0, 7.0, 9.0, 11.0, 13.0]
sigma = [1e-4]
[run]
t_transient = 2.0
periods = 8
steps_per_period = 32
"""
# The client of test_a_killed_client_resumes: the library's own path, writing a part per finished run.
CLIENT = """\
import sys
from phaseplane.studies.cluster import dask_client
from phaseplane.studies.runners import fmu_guid
from phaseplane.studies.sweep import ResultStore, load_spec, run_sweep

spec = load_spec("spec.toml", fmu_guid("SteeringPendulum.fmu"))
with dask_client(sys.argv[1]) as client:
    run_sweep(spec, "SteeringPendulum.fmu", ResultStore("out", spec.varied), client, flush_every=1)
"""


class Cluster:
    """Processes of a Dask cluster (and its clients) under ``root``, one directory and session each."""

    def __init__(self, root):
        self.root, self.processes = root, {}
        with socket.socket() as s:  # a free port on the loopback
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        self.address = f"tcp://127.0.0.1:{port}"
        # --idle-timeout and --death-timeout: should this test process die, the cluster ends itself.
        self.spawn("scheduler", [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                 "--no-dashboard", "--dashboard-address", "127.0.0.1:0", "--idle-timeout", "300"])

    def add_worker(self, name, threads=1):
        self.spawn(name, [str(DASK), "worker", self.address, "--name", name, "--host", "127.0.0.1",
                          "--nthreads", str(threads), "--nworkers", "1", "--no-dashboard", "--dashboard-address",
                          "127.0.0.1:0", "--local-directory", "scratch", "--memory-limit", "0",
                          "--death-timeout", "60"])

    def spawn(self, name, argv, cwd=None):
        """Start ``argv`` in a session of its own (so that killing it kills its children), output to a log."""
        cwd = cwd or self.root / name
        cwd.mkdir(exist_ok=True)
        with open(self.root / f"{name}.log", "wb") as log:
            self.processes[name] = subprocess.Popen(argv, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                                                    start_new_session=True, env=ENV)
        return self.processes[name]

    def log(self, name):
        return (self.root / f"{name}.log").read_text()

    def kill(self, name, sig=signal.SIGKILL):
        process = self.processes.pop(name)
        with contextlib.suppress(ProcessLookupError):  # already ended
            os.killpg(process.pid, sig)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):  # already ended
                os.killpg(process.pid, signal.SIGKILL)
            process.wait()

    def close(self):
        for name in [n for n in self.processes if n != "scheduler"] + ["scheduler"]:
            if name in self.processes:
                self.kill(name, signal.SIGTERM)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler, the workers w1 (two threads: two FMU instances in one process) and w2, and a Client of
    the test's own to watch them."""
    from distributed import Client

    cluster = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        cluster.add_worker("w1", threads=2)
        cluster.add_worker("w2")
        with Client(cluster.address, timeout=60) as watch:
            watch.wait_for_workers(2, timeout=60)
            cluster.watch = watch
            yield cluster
    finally:
        cluster.close()


@pytest.fixture(scope="module")
def reference(fmu_path, tmp_path_factory):
    """``{key: row}`` of the sweep run serially (--workers 0) in this process."""
    directory = tmp_path_factory.mktemp("serial")
    (directory / "spec.toml").write_text(SPEC)
    assert cli.main(["sweep", str(directory / "spec.toml"), "--out", str(directory / "out"), "--fmu",
                     str(fmu_path), "--workers", "0", "--no-progress"]) == 0
    rows = stored_rows(directory / "out")
    assert len(rows) == N_RUNS and all(row["error"] == "" and row["amplitude"] > 0 for row in rows.values())
    return rows


@pytest.fixture
def client_dir(fmu_path, tmp_path, cluster):
    """The client's working directory: the FMU and the spec, given to the sweep by relative paths."""
    shutil.copy(fmu_path, tmp_path / "SteeringPendulum.fmu")
    (tmp_path / "spec.toml").write_text(SPEC)
    cluster.watch.wait_for_workers(2, timeout=60)
    return tmp_path


def _sweep_argv(cluster, out="out", *extra):
    return [sys.executable, "-m", "phaseplane", "sweep", "spec.toml", "--out", out, "--fmu", "SteeringPendulum.fmu",
            "--scheduler", cluster.address, "--no-progress", *extra]


def _scheduler_state(cluster):
    """(tasks the scheduler holds, {worker name: tasks it is running})."""
    def state(dask_scheduler):
        return len(dask_scheduler.tasks), {ws.name: len(ws.processing) for ws in dask_scheduler.workers.values()}

    return cluster.watch.run_on_scheduler(state)


def _wait_for(condition, what, cluster, *names, timeout=120):
    """Poll ``condition`` while one of the processes ``names`` runs; fail with their output should all end."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert any(cluster.processes[name].poll() is None for name in names), \
            f"{', '.join(names)} ended before {what}:\n" + "\n".join(cluster.log(name) for name in names)
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def _finish(cluster, name, timeout=180):
    process = cluster.processes[name]
    process.wait(timeout)
    cluster.processes.pop(name)
    return process.returncode, cluster.log(name)


def _shipped_copies(cluster, name):
    return list((cluster.root / name / "scratch").glob("dask-scratch-space/worker-*/phaseplane-fmu/*/*.fmu"))


def _worker_addresses(cluster):
    """{worker name: address}; a worker process its nanny restarted comes back at another address."""
    return {info["name"]: address for address, info in cluster.watch.scheduler_info()["workers"].items()}


def _wait_midway(cluster, *names, busy=None):
    """Wait until the one sweep of the processes ``names`` has 4 of its runs back and more going on (one
    of them on the worker ``busy``); return the runs left."""
    seen = 0

    def midway():
        nonlocal seen
        n_tasks, running = _scheduler_state(cluster)
        seen = max(seen, n_tasks)
        return seen == N_RUNS and n_tasks <= N_RUNS - 4 and sum(running.values()) and running.get(busy, 1)

    _wait_for(midway, f"4 runs done{f' and {busy} running one' if busy else ''}", cluster, *names)
    return _scheduler_state(cluster)[0]


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_loses_no_run(cluster, client_dir, reference):
    w1 = _worker_addresses(cluster)["w1"]
    started = time.perf_counter()
    cluster.spawn("sweep", _sweep_argv(cluster), cwd=client_dir)
    n_tasks = _wait_midway(cluster, "sweep", busy="w2")
    cluster.kill("w2")
    cluster.add_worker("w3")  # a worker joining mid-sweep gets the FMU from the scheduler
    code, output = _finish(cluster, "sweep")
    elapsed = time.perf_counter() - started
    assert code == 0, output
    assert f"{N_RUNS} runs done, 0 already in out, 0 failed" in output
    rows = stored_rows(client_dir / "out")  # each run once, Parquet and CSV alike
    assert same_readings(rows, reference)
    cluster.watch.wait_for_workers(2, timeout=60)
    # w1 ran two runs at a time, each on its own FMU instance, and never died.
    assert _worker_addresses(cluster)["w1"] == w1
    for name in ("w1", "w3"):
        copies = _shipped_copies(cluster, name)
        assert len(copies) == 1 and copies[0].read_bytes() == (client_dir / "SteeringPendulum.fmu").read_bytes()
    print(f"\nreal cluster, worker w2 killed with {n_tasks} of {N_RUNS} runs left: {N_RUNS} runs, "
          f"{len(rows)} results, 0 duplicates, 0 missing, {elapsed:.1f} s")


@pytest.mark.slow
def test_a_killed_client_resumes_on_the_same_out(cluster, client_dir, reference):
    cluster.spawn("client", [sys.executable, "-c", CLIENT, cluster.address], cwd=client_dir)
    parts = client_dir / "out" / "parts"
    _wait_for(lambda: len(list(parts.glob("part-*.parquet"))) >= 6, "six parts", cluster, "client")
    cluster.kill("client")
    written = sorted(parts.glob("part-*.parquet"))
    assert len(written) < N_RUNS, "the client finished before it was killed"
    # A part cut as a crash of the machine would cut it: never read as a result, its run redone.
    cut = written[1]
    cut.write_bytes(cut.read_bytes()[:100])
    cluster.spawn("resume", _sweep_argv(cluster), cwd=client_dir)
    code, output = _finish(cluster, "resume")
    assert code == 0, output
    kept = len(written) - 1
    assert f"{N_RUNS - kept} runs done, {kept} already in out, 0 failed" in output
    assert "cannot be read (cut mid-write?)" in output
    assert (client_dir / "out" / "corrupt" / cut.name).is_file()
    rows = stored_rows(client_dir / "out")
    assert same_readings(rows, reference)
    print(f"\nclient killed after {len(written)} of {N_RUNS} runs, one part cut; resumed: {N_RUNS - kept} runs "
          f"done, {kept} kept, {len(rows)} results, 0 duplicates, 0 missing")


def test_two_sweeps_started_on_the_same_out_at_once(cluster, client_dir, reference):
    workers = _worker_addresses(cluster)
    for name in ("first", "second"):
        cluster.spawn(name, _sweep_argv(cluster, "shared"), cwd=client_dir)
    # And another client arriving on the cluster while the runs go on (a second user's study): its set-up
    # of the workers must leave the instances the runs are using alone.
    _wait_midway(cluster, "first", "second")
    with dask_client(cluster.address):
        pass
    outcomes = [_finish(cluster, name) for name in ("first", "second")]
    ran = [i for i, (code, output) in enumerate(outcomes) if code == 0 and f"{N_RUNS} runs done, 0 already" in output]
    assert len(ran) == 1, outcomes
    ok, (other, other_output) = outcomes[ran[0]][0], outcomes[1 - ran[0]]
    if other == 2:  # refused: the first held the directory
        assert other_output.startswith("phaseplane: error: shared is being written by another sweep (pid ")
        assert len(other_output.splitlines()) == 1
    else:  # or it came after the first had finished, and found everything done
        assert other == 0 and f"0 runs done, {N_RUNS} already" in other_output, other_output
    rows = stored_rows(client_dir / "shared")
    assert same_readings(rows, reference)
    assert _worker_addresses(cluster) == workers  # no worker died of the other client's arrival
    print(f"\ntwo sweeps on one --out at once: exit codes {ok} and {other}; {len(rows)} results, "
          "0 duplicates, 0 missing")


def test_freqresp_and_orbit_send_the_fmu_too(cluster, client_dir, monkeypatch):
    from phaseplane.studies.freqresp import frequency_response
    from phaseplane.studies.orbit import orbit_diagram
    from phaseplane.studies.settings import RunSettings

    monkeypatch.chdir(client_dir)  # the FMU by a path relative to the client's directory: no worker has it
    where = {"fmu": "SteeringPendulum.fmu", "settings": RunSettings(t_transient=2.0, periods=4, steps_per_period=32)}
    for study, args in ((frequency_response, ([5.0, 14.0], [1.0])), (orbit_diagram, ("Omega", [8.0, 12.0]))):
        on_cluster = study(*args, scheduler=cluster.address, **where).to_pylist()
        assert on_cluster and on_cluster == study(*args, workers=0, **where).to_pylist()


@pytest.mark.slow
def test_shimmy_sends_both_fmus_and_equals_its_serial_run(cluster, client_dir, tyre_fmu_path, monkeypatch):
    from phaseplane.studies.shimmy import shimmy
    from phaseplane.studies.shimmy_settings import ShimmySettings

    shutil.copy(tyre_fmu_path, client_dir / "TyreRelaxation.fmu")
    monkeypatch.chdir(client_dir)  # both FMUs by paths relative to the client's directory: no worker has them
    where = {"pendulum_fmu": "SteeringPendulum.fmu", "tyre_fmu": "TyreRelaxation.fmu", "variants": (1, 3),
             "amplitudes": (0.02,), "readings_speeds": (), "settings": ShimmySettings(step=1e-3, t_stop=3.0)}
    on_cluster = shimmy((5.0, 40.0), scheduler=cluster.address, **where)
    serial = shimmy((5.0, 40.0), workers=0, **where)
    def rows(study):  # NaN (no amplitude of a run that grew) as None, to compare
        return [{k: None if v != v else v for k, v in row.items()} for row in study.runs.to_pylist()]

    assert rows(on_cluster) == rows(serial) and len(rows(serial)) == 4
    assert on_cluster.critical_speed == serial.critical_speed and len(serial.critical_speed["cosimulation"]) == 1
