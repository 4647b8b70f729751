"""Bad input gets a non-OK FMI status and a message naming the variable and its range.

A refused value fails its setter with fmi2Error (the FMU's bridge turns the
binding's exception into it); a step that cannot be taken returns
fmi2Discard. Either way the instance still answers afterwards and the
process survives.
"""

import math
import subprocess
import sys
from pathlib import Path

import fmpy

import numpy as np
import pytest

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime

from phaseplane.fmi import build
from phaseplane.fmi.driver import FmuError, FmuRunner
from phaseplane.model.parameters import INPUTS, PARAMETERS

ERROR, DISCARD = 3, 2
NAN, INF = math.nan, math.inf
REPO = Path(__file__).resolve().parents[2]

BAD_PARAMETERS = [("J", 0.0), ("J", -0.5), ("k", -1.0), ("mu", -0.1), ("alpha_0", -0.01), ("M_TK0", -0.2),
                  ("M_TS0", -0.2), ("luz_gen", -0.1), ("J", NAN), ("k", INF), ("M_w0", -INF), ("phi", NAN),
                  ("phi", 1e16), ("phi", -1e300), ("omega", 1e9), ("omega", 1e300),
                  ("epsilon", 0.0), ("h_karnopp", -1e-4), ("solver", 2), ("solver", -1)]


def _reference(fmu_path):
    with FmuRunner(fmu_path) as fresh:
        return fresh.run({}, 0.5, 1e-2)


def _assert_still_answers(runner, fmu_path):
    """The failed instance, reset, and a fresh one both give the default run."""
    expected = _reference(fmu_path)
    result = runner.run({}, 0.5, 1e-2)
    for name in expected:
        assert np.array_equal(result[name], expected[name])


@pytest.mark.parametrize("name, value", BAD_PARAMETERS)
def test_bad_parameter_is_refused_with_its_range(runner, fmu_path, name, value):
    with pytest.raises(FmuError) as error:
        runner.start({name: value})
    assert error.value.status == ERROR
    message = error.value.messages[0]
    assert message.startswith(f"{name} = ") and PARAMETERS[name].allowed() in message
    _assert_still_answers(runner, fmu_path)


@pytest.mark.parametrize("value", [NAN, INF, -INF])
def test_non_finite_input_is_refused(runner, fmu_path, value):
    with pytest.raises(FmuError) as error:
        runner.run({}, 0.1, 1e-2, M_ext=np.full(10, value))
    assert error.value.status == ERROR
    message = error.value.messages[0]
    assert message.startswith("M_ext = ") and INPUTS["M_ext"].allowed() in message
    _assert_still_answers(runner, fmu_path)


@pytest.mark.parametrize("step_size, allowed", [(0.0, "> 0"), (-1e-3, "> 0"), (NAN, "finite"), (INF, "finite")])
def test_bad_step_size_is_discarded(runner, fmu_path, step_size, allowed):
    runner.start({})
    with pytest.raises(FmuError) as error:
        runner.step(0.0, step_size)
    assert error.value.status == DISCARD
    assert "step size" in error.value.messages[0] and allowed in error.value.messages[0]
    _assert_still_answers(runner, fmu_path)


def test_step_from_a_wrong_time_is_discarded(runner):
    runner.start({})
    with pytest.raises(FmuError) as error:
        runner.step(1.0, 1e-3)
    assert error.value.status == DISCARD and "does not match the FMU time" in error.value.messages[0]


def test_fixed_parameter_after_initialization_is_refused(runner, fmu_path):
    runner.start({})
    with pytest.raises(FmuError) as error:
        runner.set("J", 2.0)
    assert error.value.status == ERROR
    message = error.value.messages[0]
    assert "J is a fixed parameter" in message and "before initialization" in message
    _assert_still_answers(runner, fmu_path)


def test_tunable_parameter_after_initialization_is_accepted(runner):
    runner.start({})
    runner.set("M_w0", 2.0)
    assert runner.advance(0.0, 0.1, 1e-2)["alpha"].size == 11


@pytest.fixture(scope="module")
def pythonfmu_binary_fmu(tmp_path_factory, monkeypatch_module):
    """The FMU as built where the bridge cannot be compiled: pythonfmu's own Linux binary."""
    from conftest import MODEL_DIR

    monkeypatch_module.setenv("CC", "no-such-compiler-here")
    with pytest.warns(UserWarning, match="Python hosts only"):
        return build.build(tmp_path_factory.mktemp("pythonfmu_binary"), MODEL_DIR)


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as patch:
        yield patch


@pytest.mark.parametrize("binary", ["bridge", "pythonfmu"])
def test_process_survives_errors_resets_and_exit(request, fmu_path, binary):
    """With the project's bridge, and with pythonfmu's binary, whose reference counting on errors the
    binding balances (fmi2slave.py)."""
    if binary == "pythonfmu":
        fmu_path = request.getfixturevalue("pythonfmu_binary_fmu")
    # pythonfmu releases Python references on every exception it catches;
    # a miscount shows only later (at a reset, a garbage collection or the
    # interpreter's exit), so the whole life cycle runs in a process of its own.
    script = """
import gc, math, sys
from phaseplane.fmi.driver import FmuError, FmuRunner
for _ in range(3):
    with FmuRunner(sys.argv[1]) as runner:
        for bad in ({"J": -1.0}, {"solver": 2}, {"k": math.nan}):
            try:
                runner.start(bad)
            except FmuError:
                pass
            gc.collect()
        runner.run({}, 0.1, 1e-2)
        try:
            runner.step(0.1, -1.0)
        except FmuError:
            pass
    gc.collect()
print("survived")
"""
    done = subprocess.run([sys.executable, "-c", script, str(fmu_path)], cwd=REPO, capture_output=True, text=True)
    assert (done.returncode, done.stdout.strip()) == (0, "survived"), done.stderr


def test_errors_reach_the_host_logger_with_logging_off(fmu_path):
    """fmpy.simulate_fmu instantiates with loggingOn = false: the refusal's message still arrives."""
    logged = []
    with pytest.raises(FMICallException) as error:
        fmpy.simulate_fmu(str(fmu_path), start_values={"J": 0.0}, debug_logging=False,
                          logger=lambda *args: logged.append(args))
    assert error.value.status == ERROR
    assert [(status, message.decode()) for _, _, status, _, message in logged] == [
        (ERROR, f"J = 0.0 is not allowed: J (moment of inertia of the wheel about the steering axis, kg.m2) "
                f"must be {PARAMETERS['J'].allowed()}")]


def test_unknown_debug_log_category_is_refused(runner):
    with pytest.raises(FMICallException) as error:
        runner.fmu.setDebugLogging(True, ["logStatusError", "logNoSuchThing"])
    assert error.value.status == ERROR and "unknown log category 'logNoSuchThing'" in runner.log[-1][1]
    runner.fmu.setDebugLogging(True, ["logStatusError", "logAll"])


def test_do_step_after_terminate_is_refused(runner):
    runner.start({})
    runner.fmu.doStep(0.0, 1e-3)
    runner.fmu.terminate()
    with pytest.raises(FMICallException) as error:
        runner.fmu.doStep(1e-3, 1e-3)
    assert error.value.status == ERROR and "after fmi2Terminate" in runner.log[-1][1]


def test_overflow_is_refused_and_the_fmu_stays_where_it_was(runner):
    """M_ext = -1e308 N.m mid-run: the motion would not be finite at once, so the value is refused
    (fmi2Error) and nothing changes. M_ext = -1e300 N.m: the step overflows and is discarded; the FMU
    stays where the step began (its last successful time, its outputs)."""
    names, h = ("alpha", "alpha_dot", "E_input", "M_w"), 2.0 ** -6
    runner.start({})
    runner.advance(0.0, 10 * h, h)
    vrs = [runner.variables[name].valueReference for name in names]
    before = runner.fmu.getReal(vrs)
    with pytest.raises(FmuError) as error:
        runner.set("M_ext", -1e308)
    assert error.value.status == ERROR
    assert error.value.messages[0].startswith("M_ext = -1e+308 is not allowed now: ") and "nan" in error.value.messages[0]
    assert runner.fmu.getReal(vrs) == before
    runner.set("M_ext", -1e300)
    at_step = runner.fmu.getReal(vrs)
    assert at_step[3] == before[3] - 1e300  # M_w
    with pytest.raises(FmuError) as error:
        runner.step(10 * h, h)
    assert error.value.status == DISCARD and "leaves the range of floating point" in error.value.messages[0]
    assert runner.fmu.getRealStatus(fmi2LastSuccessfulTime) == 10 * h
    assert runner.fmu.getReal(vrs) == at_step
