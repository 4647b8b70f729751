"""The FMI 3.0 FMU in two independent FMI 3.0 hosts, against the FMI 2.0 FMU.

fmpy (FMU3Slave, through the package's driver) and tests/hosts/c_host3.c (a C
host written against the standard's FMI 3.0 headers, started with no help to
find Python) run Table 1's four variants, free and forced, and two parameter
sets unlike Table 1; alpha must be that of the FMI 2.0 FMU to 1e-14 rad at
every step. (libcosimpy 0.0.6, the FMI 2.0 suite's second host, has no FMI
3.0: it crashes loading any FMI 3.0 FMU; ecospy 0.7.2 needs a system libtbb.)
c_host3 -e asks for early return at every event, as test_early_return.py
does with fmpy: the same trajectory at the grid points.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from phaseplane.fmi.build import FMI3_BRIDGE
from phaseplane.fmi.driver import FmuRunner

FREE = {"M_w0": 0.0, "alpha_start": 0.05}
VARIANTS = {"1": {"alpha_0": 0.0, "M_TK0": 0.0, "M_TS0": 0.0}, "2": {"M_TK0": 0.0, "M_TS0": 0.0},
            "3": {"alpha_0": 0.0}, "4": {}}
CASES = {f"variant {v} {kind}": {**parameters, **(FREE if kind == "free" else {})}
         for v, parameters in VARIANTS.items() for kind in ("free", "forced")}
# Two sets unlike Table 1: a light, stiff wheel near resonance with static above kinetic friction and
# a generator freeplay; a heavy, soft one with static below kinetic friction (the Filippov case).
SET_A = {"J": 0.2, "mu": 0.05, "k": 250.0, "alpha_0": 0.02, "M_TK0": 0.3, "M_TS0": 0.45, "M_w0": 2.5,
         "omega": 30.0, "phi": 0.4, "luz_gen": 0.3}
SET_B = {"J": 1.7, "mu": 2.0, "k": 40.0, "alpha_0": 0.005, "M_TK0": 0.5, "M_TS0": 0.3, "M_w0": 0.8, "omega": 3.0}
CASES.update({"set A forced": SET_A, "set A free": {**SET_A, **FREE}, "set B forced": SET_B,
              "set B free": {**SET_B, **FREE, "alpha_start": 0.4}})
T_STOP, H = 10.0, 1e-3


@pytest.fixture(scope="module")
def fmi2_alpha(fmu_path):
    with FmuRunner(fmu_path) as runner:
        return {case: runner.run(p, T_STOP, H, outputs=("alpha",))["alpha"] for case, p in CASES.items()}


@pytest.mark.parametrize("case", CASES)
def test_fmpy_runs_the_fmi3_fmu_as_the_fmi2_one(runner3, fmi2_alpha, case):
    assert runner3.fmi3
    alpha = runner3.run(CASES[case], T_STOP, H, outputs=("alpha",))["alpha"]
    np.testing.assert_allclose(alpha, fmi2_alpha[case], rtol=0, atol=1e-14)
    assert np.ptp(alpha) > 1e-4  # it moved


def _c_host3(c_host3, unzipped3, env, parameters, early_return=False):
    md = read_model_description(str(unzipped3))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    args = [str(c_host3), *(["-e"] if early_return else []), str(unzipped3 / FMI3_BRIDGE.binary()), md.guid,
            str(unzipped3 / "resources") + "/", repr(T_STOP), repr(H), str(vrs["alpha"])]
    args += [f"{vrs[name]}={value!r}" for name, value in parameters.items()]
    done = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.splitlines()
    grid = np.loadtxt([line for line in lines if not line.startswith("early")]).T
    early = [tuple(map(float, line.split()[1:])) for line in lines if line.startswith("early")]
    return grid, early


@pytest.mark.parametrize("case", CASES)
def test_a_c_host_runs_the_fmi3_fmu_as_fmpy_the_fmi2_one(c_host3, unzipped3, host_env, fmi2_alpha, case):
    (time, alpha), early = _c_host3(c_host3, unzipped3, host_env, CASES[case])
    assert early == []
    np.testing.assert_allclose(time, np.arange(len(time)) * H, rtol=0, atol=1e-12)
    np.testing.assert_allclose(alpha, fmi2_alpha[case], rtol=0, atol=1e-14)


@pytest.mark.parametrize("case", ["variant 4 forced", "variant 3 free", "set A forced"])
def test_a_c_host_that_returns_early_at_every_event_gets_the_same_trajectory(c_host3, unzipped3, host_env,
                                                                              fmi2_alpha, case):
    (time, alpha), early = _c_host3(c_host3, unzipped3, host_env, CASES[case], early_return=True)
    assert len(early) >= 5
    times = [t for t, _ in early]
    assert all(a < b for a, b in zip(times, times[1:]))  # each event once, in order
    np.testing.assert_allclose(alpha, fmi2_alpha[case], rtol=0, atol=1e-14)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
@pytest.mark.parametrize("host", ["fmpy", "c"])
def test_valgrind_finds_no_memory_error_in_a_host_life_cycle(c_host3, unzipped3, host_env, host, tmp_path):
    """Load, run (early returns included), unload and exit, in each host; in fmpy's, the dynamic loader's
    over-reads that fmpy's own imports show without any FMU are suppressed (tests/hosts/valgrind.supp)."""
    md = read_model_description(str(unzipped3))
    if host == "c":
        md_vrs = {v.name: v.valueReference for v in md.modelVariables}
        command = [str(c_host3), "-e", str(unzipped3 / FMI3_BRIDGE.binary()), md.guid, str(unzipped3 / "resources") + "/",
                   "0.3", "0.01", str(md_vrs["alpha"])]
    else:
        script = tmp_path / "fmpy_host.py"
        script.write_text(FMPY_HOST)
        command = [sys.executable, str(script), str(unzipped3)]
    suppressions = Path(__file__).parents[1] / "hosts" / "valgrind.supp"
    done = subprocess.run(["valgrind", f"--suppressions={suppressions}", "--error-exitcode=99",
                           "--errors-for-leak-kinds=none", *command], env=host_env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr


FMPY_HOST = """
import sys
from fmpy import read_model_description
from fmpy.fmi3 import FMU3Slave

unzipped = sys.argv[1]
md = read_model_description(unzipped)
vrs = {v.name: v.valueReference for v in md.modelVariables}
fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="SteeringPendulum", instanceName="valgrind")
events = []
def update(env, t, set_requested, get_allowed, finished, can_return_early, requested, when):
    events.append(fmu.getFloat64([vrs["alpha"]])[0])
    requested[0] = True
fmu.instantiate(earlyReturnAllowed=True, intermediateUpdate=update, requiredIntermediateVariables=[vrs["alpha"]])
fmu.enterInitializationMode(startTime=0.0)
fmu.exitInitializationMode()
t = 0.0
while t < 0.3:
    t = fmu.doStep(t, 0.01)[3]
state = fmu.getFMUState()
fmu.setFMUState(state)
fmu.freeFMUState(state)
fmu.terminate()
fmu.freeInstance()
assert events, "no event"
print(t, len(events))
"""
