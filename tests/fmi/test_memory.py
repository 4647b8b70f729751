"""Memory under load: 10^6 steps in one run, 1000 instances in one process.

Each load runs in a child process (rss_worker.py): the resident set size is
the FMU's alone, and a crash fails the test instead of killing pytest. The
numbers are printed (pytest -s shows them) for the record.
"""

import json
import math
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
