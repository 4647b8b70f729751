"""The FMU in a host that is not a Python process: tests/hosts/c_host.c.

The C host dlopens the FMU binary with no LD_PRELOAD, PYTHONHOME or
LD_LIBRARY_PATH: the binary (the project's FMI bridge,
phaseplane.fmi.build.bridge_binary) finds the build machine's libpython as a
needed library of its own and starts Python itself.
"""

import os
import shutil
import subprocess
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description

from phaseplane.fmi import build as build_fmu

C_HOST = Path(__file__).with_name("c_host.c")
CASES = {
    "forced variant 4 (defaults)": {},
    "free variant 2": {"M_TK0": 0.0, "M_TS0": 0.0, "M_w0": 0.0, "alpha_start": 0.05},
}


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        pytest.skip("no C compiler")
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([compiler, "-O2", "-Wall", "-Werror", "-o", str(exe), str(C_HOST)], check=True)
    return exe


@pytest.fixture(scope="module")
def unzipped(fmu_path, tmp_path_factory):
    return Path(extract(str(fmu_path), str(tmp_path_factory.mktemp("unzipped"))))


def _run_c_host(c_host, unzipped, parameters, t_stop=20.0, step=1e-3):
    md = read_model_description(str(unzipped))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONHOME", "PYTHONPATH",
                                                             "LD_LIBRARY_PATH")}
    args = [str(c_host), str(unzipped / build_fmu.LINUX_BINARY), md.guid, (unzipped / "resources").as_uri(),
            repr(t_stop), repr(step), str(vrs["alpha"])]
    args += [f"{vrs[name]}={value!r}" for name, value in parameters.items()]
    done = subprocess.run(args, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return np.loadtxt(done.stdout.splitlines()).T


def test_binary_needs_libpython(unzipped):
    """ldd resolves libpython from the binary's own RUNPATH."""
    ldd = subprocess.run(["ldd", str(unzipped / build_fmu.LINUX_BINARY)], capture_output=True, text=True,
                         check=True).stdout
    assert "not found" not in ldd
    assert sysconfig.get_config_var("INSTSONAME") in ldd


@pytest.mark.parametrize("case", CASES)
def test_c_host_matches_fmpy(c_host, unzipped, runner, case):
    time, alpha = _run_c_host(c_host, unzipped, CASES[case])
    expected = runner.run(CASES[case], t_stop=20.0, step_size=1e-3, outputs=("alpha",))
    np.testing.assert_allclose(time, expected["time"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(alpha, expected["alpha"], rtol=0, atol=1e-12)
    assert np.ptp(alpha) > 1e-3  # the pendulum moved: not a trivially equal pair of zeros


def test_without_a_compiler_the_build_warns_and_keeps_the_plain_binary(monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-here")
    with pytest.warns(UserWarning, match="Python hosts only.*C compiler"):
        assert build_fmu.bridge_binary() == {}
