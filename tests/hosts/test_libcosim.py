"""The FMU in a second, independent FMI host: libcosim (libcosimpy), against fmpy.

libcosim counts time in integer nanoseconds and applies an input set through
its override manipulator to the next step, which is fmpy's hold-over-a-step.
Every committed reference case must come out the same to 1e-12.
"""

from pathlib import Path

import numpy as np
import pytest
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from phaseplane.fmi.fresh_process import zero_order_hold
from phaseplane.studies.regress import MODEL, load_case

REFERENCE = Path(__file__).parents[1] / "reference"
CASES = sorted(path.parent.name for path in REFERENCE.glob(f"*/{MODEL}_ref.csv"))
NS = 1_000_000_000


def run_libcosim(fmu, options, parameters, M_ext, outputs):
    """Samples of ``outputs`` after every step, by libcosim; rows are steps."""
    log_output_level(CosimLogLevel.ERROR)
    step_ns = round(options["StepSize"] * NS)
    execution = CosimExecution.from_step_size(step_ns)
    slave = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="pendulum"))
    observer, override = CosimObserver.create_last_value(), CosimManipulator.create_override()
    execution.add_observer(observer)
    execution.add_manipulator(override)
    vrs = {v.name.decode(): v.reference for v in execution.slave_variables(slave)}
    for name, value in parameters.items():
        assert execution.real_initial_value(slave, vrs[name], float(value))
    n = round((options["StopTime"] - options["StartTime"]) / options["StepSize"])
    rows = []
    for i in range(n):
        if M_ext is not None:
            override.slave_real_values(slave, [vrs["M_ext"]], [M_ext(i * options["StepSize"])])
        assert execution.step(1)
        rows.append(observer.last_real_values(slave, [vrs[name] for name in outputs]))
    assert execution.status().current_time == n * step_ns
    return np.array(rows)


def test_every_reference_case_is_found():
    assert len(CASES) == 9


@pytest.mark.parametrize("case", CASES)
def test_libcosim_matches_fmpy(fmu_path, runner, case):
    options, parameters, inputs, reference = load_case(REFERENCE / case)
    M_ext = None if inputs is None else zero_order_hold(*inputs)
    outputs = [name for name in reference if name != "time"]
    by_fmpy = runner.run(parameters, t_stop=options["StopTime"], step_size=options["StepSize"], M_ext=M_ext,
                         outputs=outputs)
    by_libcosim = run_libcosim(fmu_path, options, parameters, M_ext, outputs)
    for j, name in enumerate(outputs):
        np.testing.assert_allclose(by_libcosim[:, j], by_fmpy[name][1:], rtol=0, atol=1e-12, err_msg=name)
    assert np.ptp(by_fmpy["alpha"]) > 1e-3
