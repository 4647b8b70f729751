"""The steering pendulum as a host-independent object: parameters, input,
solver, outputs and state. The FMI binding (``fmi2slave.py``) maps FMI
variables onto this class and nothing else; tests can drive it alone.

A communication step either returns outputs the solver resolves (finite, the
energy balance closed to rounding) or is refused with a StepError that says
why, and leaves the pendulum where it was. What one step may ask is bounded
so that no step runs much longer than a second of wall time: deterministic
bounds, the same on every machine, rather than a clock.
"""

import math

from .exact import ExactSolver
from .karnopp import KarnoppSolver
from .luz_tar import luz
from .parameters import DEFAULTS, INPUTS, OUTPUTS, PARAMETERS, PHASE_LIMIT, SOLVERS, ParameterError

_SOLVER_CLASSES = {"exact": ExactSolver, "karnopp": KarnoppSolver}
_REAL_OUTPUTS = tuple(name for name, spec in OUTPUTS.items() if spec.type == "Real")
# Checked finite when a tunable parameter or the input changes mid-run.
_MOTION_AND_MOMENTS = ("M_w", "M_friction", "alpha", "alpha_dot", "M_spring", "E_kinetic", "E_spring")

# Radians of the fastest mode one step of the exact solver may span: it
# samples every mode several times per radian to find its events, at about
# 0.1 ms per radian and 0.5 ms per event, so that 2000 rad (some 300
# periods; 141 s of Table 1's system) take well under a second.
MAX_RADIANS_PER_STEP = 2000.0
# Largest |E_input - (E_kinetic + E_spring - their start) - E_viscous -
# E_friction| of the exact solver, per joule of its energy scale (see
# _unbalanced): it closes the balance to rounding, below 1e-14 of it, and to
# some 1e-9 with phases near PHASE_LIMIT. (The karnopp solver closes it only
# to its integration error, 1e-8 to 1e-3 as h_karnopp goes from 1e-4 to
# 1e-2 s: that is the scheme's error, the thing it is kept to measure, and
# not checked.)
BALANCE_TOLERANCE = 1e-8


class StepError(RuntimeError):
    """A communication step that cannot be taken; the message says why."""


def _out_of_range(error):
    """What an ArithmeticError or ValueError of the solver's math means for the motion."""
    return f"the motion leaves the range of floating point ({type(error).__name__} {error})"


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
        self._solver_state = None  # the solver's get_state() as the last step left it, if still so
        self._bounds = None  # (fastest rate 1/s, forced, exact solver) of the parameters, if known

    @property
    def initialized(self):
        return self._solver is not None

    def set(self, name, value):
        """Set a parameter or the input ``M_ext``; raise ParameterError if not allowed."""
        if name in INPUTS:
            value = INPUTS[name].check(value)
        elif name in PARAMETERS:
            spec = PARAMETERS[name]
            value = spec.check(value)
            if self.initialized and spec.variability == "fixed" and value != self.parameters[name]:
                raise ParameterError(f"{name} is a fixed parameter: set it before initialization "
                                     f"(or after a reset); tunable are "
                                     f"{', '.join(n for n, s in PARAMETERS.items() if s.variability == 'tunable')}")
        else:
            raise ParameterError(f"unknown variable {name!r}")
        self._bounds = None
        if self.initialized:
            self._set_excitation(name, value)
        elif name in INPUTS:
            self.M_ext = value
        else:
            self.parameters[name] = value

    def _set_excitation(self, name, value):
        """A tunable parameter or the input mid-run: the solver takes it from now on, or nothing changes."""
        before = (dict(self.parameters), self.M_ext, self._solver.get_state())
        if name in INPUTS:
            self.M_ext = value
        else:
            self.parameters[name] = value
        self._solver_state = None
        try:
            self._solver.set_excitation(self.parameters, self.M_ext)
            message = self._not_finite(self._solver, self.time, _MOTION_AND_MOMENTS)
        except (ArithmeticError, ValueError) as e:
            message = _out_of_range(e)
        if message:
            self.parameters, self.M_ext, state = before
            self._restore(state)
            raise ParameterError(f"{name} = {value!r} is not allowed now: {message}")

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
        time = float(start_time)
        try:
            solver = self._new_solver(time)
            message = self._not_finite(solver, time, _REAL_OUTPUTS)
        except (ArithmeticError, ValueError) as e:
            message = _out_of_range(e)
        if message:
            raise ParameterError(f"the start values cannot be simulated: {message}")
        self.time, self._solver, self._solver_state = time, solver, None

    def do_step(self, current_time, step_size):
        """Advance from ``current_time`` to ``current_time + step_size`` (s).

        A step that is refused (StepError) leaves the pendulum as it was.
        """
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
        message = self._too_much(step_size, t_end)
        if message:
            raise StepError(message)
        before = self._solver_state or self._solver.get_state()
        try:
            message = self._solver.advance(t_end)
            after = self._solver.get_state()
            message = message or self._unresolved(before, after, t_end)
        except (ArithmeticError, ValueError) as e:
            message = f"in the step to t = {t_end!r} s {_out_of_range(e)}"
        if message:
            self._restore(before)
            raise StepError(message)
        self.time, self._solver_state = t_end, after

    def _restore(self, solver_state):
        self._solver = self._solver_class().from_state(self.parameters, self.M_ext, solver_state)
        self._solver_state = solver_state

    # --- what a step may ask, and what it must give --------------------------

    def _step_bounds(self):
        """(rate 1/s, forced, exact): the fastest rate of the motion, max(omega of a forcing, sqrt(k/J),
        mu/J), whether the generator acts, whether the solver is the exact one."""
        if self._bounds is None:
            p = self.parameters
            forced = p["omega"] > 0.0 and p["M_w0"] != 0.0 and p["luz_gen"] < abs(p["M_w0"])
            rate = max(p["omega"] if forced else 0.0, math.sqrt(p["k"] / p["J"]), p["mu"] / p["J"])
            self._bounds = rate, forced, SOLVERS[p["solver"]] == "exact"
        return self._bounds

    def _too_much(self, step_size, t_end):
        """Why the step to ``t_end`` is more than the solver can answer right or in time; None if it is not."""
        p = self.parameters
        rate, forced, exact = self._step_bounds()
        if exact and rate * step_size > MAX_RADIANS_PER_STEP:
            return (f"a step of {step_size!r} s spans {rate * step_size:.6g} rad of the fastest mode "
                    f"(max(omega, sqrt(k/J), mu/J) = {rate:.6g} 1/s), more than the {MAX_RADIANS_PER_STEP:g} rad "
                    f"one step can follow: take communication steps <= {MAX_RADIANS_PER_STEP / rate:.6g} s")
        # Time itself is resolved to its ulp: the modes' phases rate*t and the
        # generator's omega*t + phi must stay below PHASE_LIMIT.
        turned = rate * abs(t_end)
        phase = p["omega"] * t_end + p["phi"] if forced else 0.0
        if turned <= PHASE_LIMIT and abs(phase) <= PHASE_LIMIT:
            return None
        beyond, last = [], [PHASE_LIMIT / rate]
        if turned > PHASE_LIMIT:
            beyond.append(f"the fastest mode (rate max(omega, sqrt(k/J), mu/J) = {rate:.6g} 1/s) has turned "
                          f"{turned:.6g} rad")
        if forced:
            last.append((PHASE_LIMIT - abs(p["phi"])) / p["omega"])
            if abs(phase) > PHASE_LIMIT:
                beyond.append(f"the generator phase omega*t + phi = {phase:.6g} rad")
        return (f"at t = {t_end!r} s {' and '.join(beyond)}, beyond 2**20 rad, where time and phase are no "
                f"longer resolved to 1e-10 rad: this case can be simulated up to t = {min(last):.6g} s")

    def _unresolved(self, before, after, t):
        """Why the step from solver state ``before`` to ``after``, at time ``t``, is not an answer; None if it is.

        The motion must be finite at ``t``, and the energy balance close to
        rounding where the exact solver last integrated the energies: at the
        anchor of its current segment, the step's last event (an event-free
        step continues a segment already checked at its start, and the
        balance is cumulative, so a break shows at the segment's end). This
        costs no quadrature beyond the solver's own.
        """
        message = self._motion_not_finite(t)
        if message or not self._step_bounds()[2] or after["t_a"] == before["t_a"]:
            return message
        return self._unbalanced(after["t_a"], after["alpha_a"], after["alpha_dot_a"], *after["E_a"])

    def _motion_not_finite(self, t):
        """Why the motion at time ``t`` is not finite; None if it is.

        alpha, alpha_dot and the kinetic and spring energies (those need no
        quadrature; with k >= 0 a finite k*luz**2 makes the spring moment
        k*luz finite too), after every step: checked in place, it costs two
        output lookups.
        """
        p, solver = self.parameters, self._solver
        alpha, alpha_dot = solver.output("alpha"), solver.output("alpha_dot")
        spring = luz(alpha, p["alpha_0"])
        if math.isfinite(alpha) and math.isfinite(p["J"] * alpha_dot * alpha_dot) \
                and math.isfinite(p["k"] * spring * spring):
            return None
        return self._not_finite(solver, t, ("alpha", "alpha_dot", "E_kinetic", "E_spring"))

    @staticmethod
    def _not_finite(solver, t, names):
        """Which of the outputs ``names`` of ``solver`` at time ``t`` are not finite; None if all are."""
        values = [solver.output(name) for name in names]
        if all(map(math.isfinite, values)):
            return None
        return (f"at t = {t!r} s the motion leaves the range of floating point ("
                + ", ".join(f"{name} = {value!r}" for name, value in zip(names, values) if not math.isfinite(value))
                + ")")

    def _unbalanced(self, t, alpha, alpha_dot, E_input, E_viscous, E_friction):
        """Why the energies at time ``t`` in state (alpha, alpha_dot) break the balance; None if they do not."""
        p = self.parameters
        stored = 0.5 * p["J"] * alpha_dot ** 2 + 0.5 * p["k"] * luz(alpha, p["alpha_0"]) ** 2
        residual = E_input - (stored - self._stored_start()) - E_viscous - E_friction
        # The energies are differences of moment x angle products: their
        # rounding is relative to those products, not to the differences.
        moments = abs(p["M_w0"]) + abs(self.M_ext) + p["M_TK0"] + p["M_TS0"] + p["k"] * abs(alpha)
        scale = abs(E_input) + stored + self._stored_start() + E_viscous + E_friction \
            + moments * (abs(alpha) + p["alpha_0"])
        if abs(residual) <= BALANCE_TOLERANCE * scale:
            return None
        return (f"at t = {t!r} s the energy balance does not close: input work {E_input!r} J, stored and "
                f"dissipated {E_input - residual!r} J (residual {residual:.3g} J, more than {BALANCE_TOLERANCE:g} "
                f"of the energy scale {scale:.6g} J): the solver cannot resolve this case")

    def _stored_start(self):
        """Kinetic and spring energy of the start state, J."""
        p = self.parameters
        return 0.5 * p["J"] * p["alpha_dot_start"] ** 2 + 0.5 * p["k"] * luz(p["alpha_start"], p["alpha_0"]) ** 2

    # --- state ---------------------------------------------------------------

    def get_state(self):
        """Everything needed to continue bit-identically, as a JSON-able dict."""
        return {"parameters": dict(self.parameters), "M_ext": self.M_ext, "time": self.time,
                "solver": None if self._solver is None else self._solver.get_state()}

    def set_state(self, state):
        """Restore a dict made by :meth:`get_state`."""
        self.parameters = dict(state["parameters"])
        self.M_ext = state["M_ext"]
        self.time = state["time"]
        self._bounds = None
        solver = state["solver"]
        if solver is None:
            self._solver = self._solver_state = None
        else:
            self._restore(solver)

    def _solver_class(self):
        return _SOLVER_CLASSES[SOLVERS[self.parameters["solver"]]]

    def _new_solver(self, t):
        p = self.parameters
        return self._solver_class()(p, self.M_ext, t, p["alpha_start"], p["alpha_dot_start"])

    def _current_solver(self):
        # Before initialization the outputs are those of the start values.
        return self._solver if self.initialized else self._new_solver(self.time)
