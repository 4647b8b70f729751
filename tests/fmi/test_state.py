"""FMU state save/restore, serialisation, reset and independent instances: all bit-identical."""

import numpy as np
import pytest

from phaseplane.fmi.driver import FmuRunner
from phaseplane.model.parameters import OUTPUTS

# A power of two: every communication point t0 + i*H is exact, so chunked and
# uninterrupted runs step through the very same times.
H = 2.0 ** -6
T_END = 6.0
ALL_OUTPUTS = tuple(OUTPUTS)
# Variant 4, forced, with a start angle so that stick and slip phases alternate.
PARAMETERS = {"alpha_start": 0.05, "M_TS0": 0.3}


def assert_identical(a, b):
    assert a.keys() == b.keys()
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def _save_time(runner, parameters, stuck):
    """A communication point after 1 s at which the wheel is (not) stuck."""
    record = runner.run(parameters, T_END, H, outputs=("stuck",))
    index = np.flatnonzero((record["stuck"] == stuck) & (record["time"] > 1.0))[0]
    return index * H


@pytest.fixture(params=[0, 1], ids=["exact", "karnopp"])
def parameters(request):
    return {**PARAMETERS, "solver": request.param}


@pytest.mark.parametrize("stuck", [True, False], ids=["stuck", "slipping"])
def test_restored_state_continues_bit_identically(runner, parameters, stuck):
    t_save = _save_time(runner, parameters, stuck)
    uninterrupted = runner.run(parameters, T_END, H, outputs=ALL_OUTPUTS)
    runner.start(parameters)
    runner.advance(0.0, t_save, H)
    state = runner.fmu.getFMUstate()
    continued = runner.advance(t_save, T_END, H, outputs=ALL_OUTPUTS)
    for _ in range(2):  # restoring the same state twice: it must not be consumed
        runner.fmu.setFMUstate(state)
        assert_identical(runner.advance(t_save, T_END, H, outputs=ALL_OUTPUTS), continued)
    runner.fmu.freeFMUstate(state)
    tail = {name: values[-continued["time"].size:] for name, values in uninterrupted.items()}
    assert_identical(continued, tail)


def test_serialized_state_continues_in_another_instance(runner, fmu_path, parameters):
    t_save = _save_time(runner, parameters, stuck=True)
    runner.start(parameters)
    runner.advance(0.0, t_save, H)
    state = runner.fmu.getFMUstate()
    serialized = runner.fmu.serializeFMUstate(state)
    runner.fmu.freeFMUstate(state)
    continued = runner.advance(t_save, T_END, H, outputs=ALL_OUTPUTS)
    with FmuRunner(fmu_path) as other:
        other.start({})  # default parameters: the state brings its own
        restored = other.fmu.deSerializeFMUstate(serialized)
        other.fmu.setFMUstate(restored)
        other.fmu.freeFMUstate(restored)
        assert_identical(other.advance(t_save, T_END, H, outputs=ALL_OUTPUTS), continued)


def test_reset_gives_the_run_of_a_new_instance(runner, fmu_path):
    first = runner.run(PARAMETERS, T_END, H, outputs=ALL_OUTPUTS)
    runner.run({"alpha_0": 0.0, "k": 50.0, "M_w0": 3.0}, T_END, H)
    again = runner.run(PARAMETERS, T_END, H, outputs=ALL_OUTPUTS)
    with FmuRunner(fmu_path) as new:
        fresh = new.run(PARAMETERS, T_END, H, outputs=ALL_OUTPUTS)
    assert_identical(first, again)
    assert_identical(first, fresh)


def test_two_instances_in_one_process_do_not_interfere(runner, fmu_path):
    other_parameters = {"alpha_0": 0.0, "M_TS0": 0.1, "M_TK0": 0.1, "omega": 3.0}
    alone_a = runner.run(PARAMETERS, T_END, H, outputs=ALL_OUTPUTS)
    alone_b = runner.run(other_parameters, T_END, H, outputs=ALL_OUTPUTS)
    with FmuRunner(fmu_path) as other:
        runner.start(PARAMETERS)
        other.start(other_parameters)
        chunks_a, chunks_b = [], []
        for t0 in np.arange(0.0, T_END, 1.0):  # interleaved 1 s chunks
            chunks_a.append(runner.advance(t0, t0 + 1.0, H, outputs=ALL_OUTPUTS))
            chunks_b.append(other.advance(t0, t0 + 1.0, H, outputs=ALL_OUTPUTS))
    for alone, chunks in ((alone_a, chunks_a), (alone_b, chunks_b)):
        for name in ALL_OUTPUTS:
            joined = np.concatenate([chunks[0][name][:1]] + [c[name][1:] for c in chunks])
            assert np.array_equal(joined, alone[name]), name
