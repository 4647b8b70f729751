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

import numpy as np
import pytest

from phaseplane.fmi.driver import FmuError, FmuRunner
from phaseplane.model.parameters import INPUTS, PARAMETERS

ERROR, DISCARD = 3, 2
NAN, INF = math.nan, math.inf
REPO = Path(__file__).resolve().parents[2]

BAD_PARAMETERS = [("J", 0.0), ("J", -0.5), ("k", -1.0), ("mu", -0.1), ("alpha_0", -0.01), ("M_TK0", -0.2),
                  ("M_TS0", -0.2), ("luz_gen", -0.1), ("J", NAN), ("k", INF), ("M_w0", -INF), ("phi", NAN),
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


def test_process_survives_errors_resets_and_exit(fmu_path):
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
