"""Hypothesis state machine of random FMI call sequences (run by test_fmi_calls.py).

Not collected by the suite itself: test_fmi_calls.py runs it with pytest in a
child process, so that a crash of the FMU fails that test cleanly instead of
killing the test session. The FMU comes from $FMU_UNDER_TEST.

Every call must return a valid fmi2Status (OK .. fatal; pythonfmu reports a
bad value as fatal and the binding keeps the instance usable) and never
crash the process, whatever the order and the values.
"""

import math
import os

from fmpy.fmi1 import FMICallException
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, precondition, rule

from phaseplane.fmi.driver import FmuRunner

VALID_STATUSES = {0, 1, 2, 3, 4}  # fmi2OK, Warning, Discard, Error, Fatal (Pending: asynchronous only)
RUNNER = FmuRunner(os.environ["FMU_UNDER_TEST"])
REALS = sorted(name for name, v in RUNNER.variables.items() if v.type == "Real" and v.causality != "output")
OUTPUTS = [v.valueReference for v in RUNNER.variables.values() if v.causality == "output" and v.type == "Real"]
values = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, 0.5, 100.0]))
step_sizes = st.one_of(st.floats(min_value=-1.0, max_value=2.0), st.sampled_from([0.0, math.nan, math.inf, 1e-9]))


def status_of(call, *args):
    """The fmi2Status of ``call(*args)`` (fmpy raises for discard and worse); the value if any."""
    try:
        return 0, call(*args)
    except FMICallException as e:
        return e.status, None


class FmiCalls(RuleBasedStateMachine):
    """One instance, reset for every example, driven through random calls."""

    def __init__(self):
        super().__init__()
        self.fmu = RUNNER.fmu
        self.time = 0.0
        self.states = []

    def check(self, call, *args):
        status, value = status_of(call, *args)
        assert status in VALID_STATUSES, f"{call.__name__} returned {status}"
        return status, value

    @initialize()
    def start(self):
        self.check(self.fmu.reset)
        self.check(self.fmu.setupExperiment, None, 0.0)
        self.check(self.fmu.enterInitializationMode)

    @rule(name=st.sampled_from(REALS), value=values)
    def set_real(self, name, value):
        self.check(self.fmu.setReal, [RUNNER.variables[name].valueReference], [value])

    @rule(value=st.integers(-3, 3))
    def set_solver(self, value):
        self.check(self.fmu.setInteger, [RUNNER.variables["solver"].valueReference], [value])

    @rule()
    def exit_initialization(self):
        self.check(self.fmu.exitInitializationMode)

    @rule(h=step_sizes, on_time=st.booleans())
    def step(self, h, on_time):
        status, _ = self.check(self.fmu.doStep, self.time if on_time else self.time + 0.5, h)
        if status <= 1:
            self.time += h

    @rule()
    def read_outputs(self):
        status, outputs = self.check(self.fmu.getReal, OUTPUTS)
        assert status > 1 or len(outputs) == len(OUTPUTS)

    @rule()
    def get_state(self):
        status, state = self.check(self.fmu.getFMUstate)
        if status <= 1:
            self.states.append((state, self.time))

    @precondition(lambda self: self.states)
    @rule(data=st.data())
    def set_state(self, data):
        state, time = data.draw(st.sampled_from(self.states))
        if self.check(self.fmu.setFMUstate, state)[0] <= 1:
            self.time = time

    @precondition(lambda self: self.states)
    @rule(data=st.data())
    def serialize_round_trip(self, data):
        state, _ = data.draw(st.sampled_from(self.states))
        status, blob = self.check(self.fmu.serializeFMUstate, state)
        if status <= 1:
            restored = self.check(self.fmu.deSerializeFMUstate, blob)[1]
            if restored is not None:
                self.states.append((restored, self.time))

    @rule()
    def reset(self):
        self.start()
        self.time = 0.0

    def teardown(self):
        for state, _ in self.states:
            self.check(self.fmu.freeFMUstate, state)


FmiCalls.TestCase.settings = settings(max_examples=int(os.environ.get("FMI_CALL_EXAMPLES", "200")),
                                      stateful_step_count=30, deadline=None,
                                      suppress_health_check=[HealthCheck.too_slow])
test_fmi_calls = FmiCalls.TestCase
