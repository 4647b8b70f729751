"""The FMU never harms its host: hundreds of host processes load, run, unload and exit cleanly.

pythonfmu's own binary finalizes Python from an exit handler after the C++
runtime has freed memory it then reads; whether that aborts the host
("corrupted double-linked list", exit 134) depends on the memory layout, so
one clean exit proves nothing: 200 consecutive processes of each host must
all exit 0. valgrind, where installed, checks a whole life cycle in each host
for invalid reads and writes (which it finds at every exit with pythonfmu's
binary).
"""

import concurrent.futures
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import read_model_description

from phaseplane.fmi import build as build_fmu

HERE = Path(__file__).parent
PROCESSES = 200


def _arguments(unzipped):
    md = read_model_description(str(unzipped))
    alpha = next(v.valueReference for v in md.modelVariables if v.name == "alpha")
    return str(unzipped / build_fmu.LINUX_BINARY), md.guid, (unzipped / "resources").as_uri(), alpha


def _commands(host, c_host, unzipped):
    binary, guid, resources, alpha = _arguments(unzipped)
    if host == "python":
        # Isolated and without site: a Python host that starts in milliseconds
        # (the FMU brings its own copy of pythonfmu).
        return [sys.executable, "-I", "-S", str(HERE / "ctypes_host.py"), binary, guid, resources, str(alpha), "10"]
    return [str(c_host), binary, guid, resources, "0.01", "0.001", str(alpha)]


def _consecutive(command, env):
    """Run ``command`` PROCESSES times, one after the other: (failures, stdout of the last)."""
    failures = []
    for i in range(PROCESSES):
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=60)
        if done.returncode != 0:
            failures.append((i, done.returncode, done.stderr.strip().splitlines()[-1:]))
    return failures, done.stdout


@pytest.mark.slow
def test_consecutive_host_processes_all_exit_0(unzipped, c_host, host_env):
    # The two hosts' sequences side by side, each on a core of its own.
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        futures = {host: pool.submit(_consecutive, _commands(host, c_host, unzipped), host_env) for host in ("python", "c")}
    for host, future in futures.items():
        failures, stdout = future.result()
        assert not failures, f"{host} host: {len(failures)} of {PROCESSES} processes failed, e.g. {failures[:3]}"
        # The run's answer, printed last: alpha(10 ms) of Table 1's forced pendulum, held by static
        # friction until M_w = sin(t) exceeds M_TS0 = 0.2 N.m, at t = asin(0.2) = 0.2 s.
        assert float(stdout.split()[-1]) == 0.0, host


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
@pytest.mark.parametrize("host", ["python", "c"])
def test_valgrind_finds_no_memory_error_in_a_host_life_cycle(unzipped, c_host, host_env, host):
    """Load, run, unload and exit: pythonfmu's binary gives an invalid read in finalizePythonInterpreter
    at every exit of either host."""
    done = subprocess.run(["valgrind", "--error-exitcode=99", "--errors-for-leak-kinds=none",
                           *_commands(host, c_host, unzipped)], env=host_env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr
