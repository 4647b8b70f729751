"""The steering pendulum as a host-independent object: parameters, input,
solver, outputs and state. The FMI binding (``fmi2slave.py``) maps FMI
variables onto this class and nothing else; tests can drive it alone.
"""

import math

from .exact import ExactSolver
from .karnopp import KarnoppSolver
from .parameters import DEFAULTS, INPUTS, OUTPUTS, PARAMETERS, SOLVERS, ParameterError

_SOLVER_CLASSES = {"exact": ExactSolver, "karnopp": KarnoppSolver}


class StepError(RuntimeError):
    """A communication step that cannot be taken; the message says why."""


class Pendulum:
    """J*alpha_ddot = M_w - k*luz(alpha, alpha_0) - mu*alpha_dot - M_friction.

    Life cycle (as in FMI 2.0 co-simulation): set parameters and the input
    with :meth:`set`, call :meth:`initialize`, then :meth:`do_step`
    repeatedly; read anything with :meth:`get`.
    """

    def __init__(self):
        self.parameters = dict(DEFAULTS)
        self.M_ext = INPUTS["M_ext"].start
        self.time = 0.0
        self._solver = None

    @property
    def initialized(self):
        return self._solver is not None

    def set(self, name, value):
        """Set a parameter or the input ``M_ext``; raise ParameterError if not allowed."""
        if name in INPUTS:
            self.M_ext = INPUTS[name].check(value)
        elif name in PARAMETERS:
            spec = PARAMETERS[name]
            value = spec.check(value)
            if self.initialized and spec.variability == "fixed" and value != self.parameters[name]:
                raise ParameterError(f"{name} is a fixed parameter: set it before initialization "
                                     f"(or after a reset); tunable are "
                                     f"{', '.join(n for n, s in PARAMETERS.items() if s.variability == 'tunable')}")
            self.parameters[name] = value
        else:
            raise ParameterError(f"unknown variable {name!r}")
        if self.initialized:
            self._solver.set_excitation(self.parameters, self.M_ext)

    def get(self, name):
        """Value of any parameter, input or output by its FMI name."""
        if name in PARAMETERS:
            return self.parameters[name]
        if name in INPUTS:
            return self.M_ext
        if name in OUTPUTS:
            return self._current_solver().output(name)
        raise ParameterError(f"unknown variable {name!r}")

    def initialize(self, start_time=0.0):
        """Start the solver at ``start_time`` (s) from alpha_start, alpha_dot_start."""
        self.time = float(start_time)
        self._solver = self._new_solver(self.time)

    def do_step(self, current_time, step_size):
        """Advance from ``current_time`` to ``current_time + step_size`` (s)."""
        if not self.initialized:
            raise StepError("do_step called before initialization")
        current_time, step_size = float(current_time), float(step_size)
        if not (math.isfinite(current_time) and math.isfinite(step_size)):
            raise StepError(f"communication point {current_time!r} and step size {step_size!r} must be finite")
        if step_size <= 0.0:
            raise StepError(f"step size {step_size!r} s is not allowed: it must be > 0")
        if abs(current_time - self.time) > 1e-9 * max(1.0, abs(self.time)):
            raise StepError(f"communication point {current_time!r} s does not match the FMU time "
                            f"{self.time!r} s (restore a saved FMU state to go back in time)")
        t_end = current_time + step_size
        message = self._solver.advance(t_end)
        if message:
            raise StepError(message)
        self.time = t_end

    def get_state(self):
        """Everything needed to continue bit-identically, as a JSON-able dict."""
        return {"parameters": dict(self.parameters), "M_ext": self.M_ext, "time": self.time,
                "solver": None if self._solver is None else self._solver.get_state()}

    def set_state(self, state):
        """Restore a dict made by :meth:`get_state`."""
        self.parameters = dict(state["parameters"])
        self.M_ext = state["M_ext"]
        self.time = state["time"]
        solver = state["solver"]
        self._solver = None if solver is None else self._solver_class().from_state(
            self.parameters, self.M_ext, solver)

    def _solver_class(self):
        return _SOLVER_CLASSES[SOLVERS[self.parameters["solver"]]]

    def _new_solver(self, t):
        p = self.parameters
        return self._solver_class()(p, self.M_ext, t, p["alpha_start"], p["alpha_dot_start"])

    def _current_solver(self):
        # Before initialization the outputs are those of the start values.
        return self._solver if self.initialized else self._new_solver(self.time)
