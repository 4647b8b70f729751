"""The FMI call-sequence tests on a bridge built with AddressSanitizer and UBSan: 0 errors.

The FMU is built with build(..., sanitize=True) (every finding fatal) and
driven by the random call sequences of fmi_call_machine.py and the
state-machine table of test_state_machine.py, in a child pytest whose Python
host has the compiler's libasan preloaded (a sanitized library must come
after the ASan runtime), and PYTHONMALLOC=malloc so that Python objects too
come from the heap ASan watches (a reference released once too often is a
use-after-free it reports). Leak checking is off: the interpreter the
bridge uses is never finalized, by design.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from phaseplane.fmi import build

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def sanitized_fmu(tmp_path_factory):
    from conftest import MODEL_DIR

    if build.sanitizer_runtime() is None:
        pytest.skip("the C compiler has no libasan (Debian: apt-get install libasan8, which gcc depends on)")
    return build.build(tmp_path_factory.mktemp("sanitized"), MODEL_DIR, sanitize=True)


@pytest.mark.slow
def test_fmi_call_sequences_under_the_sanitizers(sanitized_fmu, tmp_path):
    reports = tmp_path / "sanitizer"  # the sanitizers write their findings to reports.<pid>
    env = {**os.environ, "FMU_UNDER_TEST": str(sanitized_fmu), "LD_PRELOAD": str(build.sanitizer_runtime()),
           "PYTHONMALLOC": "malloc",
           "ASAN_OPTIONS": f"detect_leaks=0:halt_on_error=1:log_path={reports}",
           "UBSAN_OPTIONS": f"halt_on_error=1:print_stacktrace=1:log_path={reports}",
           "FMI_CALL_EXAMPLES": "100"}
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(HERE / "fmi_call_machine.py"), str(HERE / "test_state_machine.py")],
                          env=env, cwd=HERE.parent, capture_output=True, text=True, timeout=600)
    findings = "".join(path.read_text() for path in tmp_path.glob("sanitizer.*"))
    assert not findings, findings[:5000]
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert " passed" in done.stdout.splitlines()[-1]
