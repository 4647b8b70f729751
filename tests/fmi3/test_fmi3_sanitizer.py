"""The FMI 3.0 state-machine table and the early-return tests on a bridge built with AddressSanitizer and
UBSan: 0 errors (as test_sanitizer.py does for FMI 2.0: libasan preloaded, PYTHONMALLOC=malloc, leak
checking off since the interpreter is never finalized)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from phaseplane.fmi import build, build3

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def sanitized_fmu3(tmp_path_factory):
    from conftest import MODEL_DIR

    if build.sanitizer_runtime() is None:
        pytest.skip("the C compiler has no libasan (Debian: apt-get install libasan8, which gcc depends on)")
    return build3.build(tmp_path_factory.mktemp("sanitized3"), MODEL_DIR, sanitize=True)


@pytest.mark.slow
def test_the_state_machine_and_early_returns_under_the_sanitizers(sanitized_fmu3, tmp_path):
    reports = tmp_path / "sanitizer"
    env = {**os.environ, "FMU3_UNDER_TEST": str(sanitized_fmu3), "LD_PRELOAD": str(build.sanitizer_runtime()),
           "PYTHONMALLOC": "malloc", "ASAN_OPTIONS": f"detect_leaks=0:halt_on_error=1:log_path={reports}",
           "UBSAN_OPTIONS": f"halt_on_error=1:print_stacktrace=1:log_path={reports}"}
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(HERE / "test_fmi3_state_machine.py"), str(HERE / "test_early_return.py")],
                          env=env, cwd=HERE.parent, capture_output=True, text=True, timeout=900)
    findings = "".join(path.read_text() for path in tmp_path.glob("sanitizer.*"))
    assert not findings, findings[:5000]
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert " passed" in done.stdout.splitlines()[-1]
