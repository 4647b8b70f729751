"""Random FMI call sequences never crash the host and always return a valid status.

The hypothesis state machine (fmi_call_machine.py) runs under pytest in a
child process: a segmentation fault there is a failed test here.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

MACHINE = Path(__file__).with_name("fmi_call_machine.py")


@pytest.mark.slow
def test_random_fmi_call_sequences(fmu_path):
    env = {**os.environ, "FMU_UNDER_TEST": str(fmu_path)}
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(MACHINE)],
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"exit code {done.returncode} (negative: killed by signal)\n" \
                                 f"{done.stdout[-4000:]}\n{done.stderr[-2000:]}"
