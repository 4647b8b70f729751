"""The model's angle for a record's moment: the simulator the identification fits.

The record's moment ``M_w(t)`` is applied to the model as the external
moment ``M_ext`` (built-in generator off, ``M_w0 = 0``), as the input model
says it acts between the samples (:mod:`.input_model`): continuous, one piece
``A sin(omega t + phi) + C`` per step (:func:`simulate_input`), or each sample
held over the step that follows it, the FMI 2.0 co-simulation rule
(:func:`simulate_record`), so that the answer equals the FMU's through fmpy
driven by the same samples. The solver is the FMU's own exact solver
(:func:`phaseplane.model.exact.run_pieces` and ``run_held``), compiled with
numba (:mod:`.compiled`): about 50 times faster per sample than stepping
:class:`phaseplane.model.model.Pendulum` in process
(``benchmarks/fast_simulator.py``).
"""

import numpy as np

from ..model.model import StepError
from ..model.parameters import DEFAULTS, PARAMETERS
from .compiled import solver

PARAMETER_NAMES = ("J", "mu", "k", "alpha_0", "M_TK0", "M_TS0")


def _checked(params, alpha_start, alpha_dot_start):
    """(the six parameter values, the start state), each checked against its allowed range."""
    values = [PARAMETERS[name].check(params.get(name, DEFAULTS[name])) for name in PARAMETER_NAMES]
    state = [PARAMETERS[name].check(value) for name, value in
             (("alpha_start", alpha_start), ("alpha_dot_start", alpha_dot_start))]
    return values, state


def _done(done, times, exact):
    if done < len(times):
        raise StepError(f"more than {exact.MAX_EVENTS} stick-slip events in the step to t = {times[done]!r} s "
                        f"(chattering); the record's sample time is too long for these parameters")


def simulate_record(params, t, M, alpha_start=0.0, alpha_dot_start=0.0):
    """The model's angle at the record times, driven by the sampled moment held over each step (the FMI rule).

    Parameters
    ----------
    params : dict
        J (kg.m2), mu (N.m.s/rad), k (N.m/rad), alpha_0 (rad), M_TK0 and
        M_TS0 (N.m); missing ones keep their Table 1 values.
    t : numpy.ndarray
        Sample times, s, strictly increasing.
    M : numpy.ndarray
        Moment M_w at the sample times, N.m; ``M[i]`` acts from ``t[i]`` to
        ``t[i+1]``.
    alpha_start, alpha_dot_start : float
        State at ``t[0]``, rad and rad/s.

    Returns
    -------
    numpy.ndarray
        alpha (rad) at every sample time.

    Raises
    ------
    phaseplane.model.parameters.ParameterError
        A parameter outside its allowed range.
    phaseplane.model.model.StepError
        A step with more stick-slip events than the solver resolves (chatter).
    """
    values, state = _checked(params, alpha_start, alpha_dot_start)
    t = np.ascontiguousarray(t, dtype=float)
    M = np.ascontiguousarray(M, dtype=float)
    if t.shape != M.shape or t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(M)):
        raise ValueError(f"t and M must be 1-D, of one length and finite (got shapes {t.shape}, {M.shape})")
    exact = solver()
    alpha = np.empty(t.size)
    generator = (0.0, DEFAULTS["omega"], DEFAULTS["phi"], DEFAULTS["luz_gen"])
    _done(exact.run_held(exact.model(*values), generator, *state, t, M, alpha), t, exact)
    return alpha


def simulate_input(params, model, alpha_start=0.0, alpha_dot_start=0.0):
    """The model's angle at the record's samples, driven by an :class:`~.input_model.InputModel`.

    Parameters
    ----------
    params : dict
        As for :func:`simulate_record`.
    model : phaseplane.identification.input_model.InputModel
        The moment between the samples (its times include any it puts in the record's gaps).
    alpha_start, alpha_dot_start : float
        State at the first sample, rad and rad/s.

    Returns
    -------
    numpy.ndarray
        alpha (rad) at the record's samples (``model.observed``).

    Raises
    ------
    As :func:`simulate_record`.
    """
    values, state = _checked(params, alpha_start, alpha_dot_start)
    exact = solver()
    alpha = np.empty(model.times.size)
    if model.kind == "held":
        generator = (0.0, DEFAULTS["omega"], DEFAULTS["phi"], DEFAULTS["luz_gen"])
        done = exact.run_held(exact.model(*values), generator, *state, model.times, model.offsets, alpha)
    else:
        done = exact.run_pieces(exact.model(*values), model.omega, *state, model.times, model.amplitudes,
                                model.phases, model.offsets, alpha)
    _done(done, model.times, exact)
    return alpha[model.observed]
