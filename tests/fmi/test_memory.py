"""Memory under load: 10^6 steps in one run, 1000 instances in one process; valgrind over the driver's loop.

Each load runs in a child process (rss_worker.py): the resident set size is
the FMU's alone, and a crash fails the test instead of killing pytest. The
numbers are printed (pytest -s shows them) for the record.
"""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

WORKER = Path(__file__).with_name("rss_worker.py")
MB = 1e6


def run_worker(mode, fmu, count, timeout):
    done = subprocess.run([sys.executable, str(WORKER), mode, str(fmu), str(count)], capture_output=True,
                          text=True, timeout=timeout)
    assert done.returncode == 0, f"worker exit code {done.returncode}: {done.stderr[-2000:]}"
    result = json.loads(done.stdout)
    return result, {int(k): v for k, v in result["rss"].items()}


@pytest.mark.slow
def test_a_million_steps_do_not_grow_memory(fmu_path):
    result, rss = run_worker("steps", fmu_path, 1_000_000, timeout=120)
    growth = rss[1_000_000] - rss[100_000]
    print(f"\n10^6 steps: RSS {rss[100_000] / MB:.1f} MB after 10^5 steps, {rss[1_000_000] / MB:.1f} MB after "
          f"10^6 ({growth / MB:+.3f} MB)")
    assert math.isfinite(result["alpha"])
    assert growth < 1 * MB  # a leak of 1 byte per step would show


@pytest.mark.slow
def test_a_thousand_instances_are_created_and_freed(fmu_path):
    _, rss = run_worker("instances", fmu_path, 1000, timeout=120)
    per_instance = (rss[1000] - rss[100]) / 900
    print(f"\n1000 instances: RSS {rss[100] / MB:.1f} MB after 100, {rss[1000] / MB:.1f} MB after 1000 "
          f"({per_instance / 1e3:.1f} kB per instance)")
    # pythonfmu's own binary executed the FMU's class statement anew for every
    # fmi2Instantiate and never released the class (~35 kB each); the FMU's
    # bridge imports its module once (0.5 kB each measured). The bound catches
    # a leaked instance (a slave with its variables and model: tens of kB).
    assert per_instance < 8e3


DRIVER_RUN = """
import math, sys
from phaseplane.fmi.driver import FmuRunner
with FmuRunner(sys.argv[1]) as runner:
    outputs = ("alpha", "alpha_dot", "stuck", "E_input")  # two Get calls a step, each into its rows
    runner.run({"alpha_start": 0.05}, 0.1, 1e-3, M_ext=lambda t: 0.1 * math.sin(t), outputs=outputs)
    print(runner.run({}, 0.1, 1e-3, outputs=outputs)["alpha"][-1])
"""


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_valgrind_finds_no_memory_error_in_the_driver_s_loop(fmu_path, host_env):
    """The driver calls fmi2DoStep, fmi2SetReal and fmi2Get<Type> itself, each Get writing into the record's
    rows by address: a wrong address or size is an invalid write valgrind reports."""
    suppressions = Path(__file__).parents[1] / "hosts" / "valgrind.supp"
    done = subprocess.run(["valgrind", f"--suppressions={suppressions}", "--error-exitcode=99",
                           "--errors-for-leak-kinds=none", sys.executable, "-c", DRIVER_RUN, str(fmu_path)],
                          env=host_env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr
    assert float(done.stdout) == 0.0  # Table 1, forced from rest: held by static friction until t = 0.2 s
