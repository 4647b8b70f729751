"""Simulating the FMU: parameters + excitation + measurement noise -> a record.

:func:`simulate` is the one call a user needs, in the manner of
``fmpy.simulate_fmu``: it returns a structured array indexable by variable
name (``r["time"]``, ``r["alpha"]``, ``r["M_w"]``, ...)::

    import phaseplane as pp
    r = pp.simulate(t_stop=20, step=0.01, M_w0=1, omega=1, Luz=0)

The pieces it is made of serve the studies too: :func:`model_parameters`
turns the names users write (FMU or Table 1 names, noise settings) into
checked start values, and :func:`run_segments` drives an open
:class:`~phaseplane.fmi.driver.FmuRunner` over a communication grid given as
segments ``[(t_end, step), ...]`` from t = 0 (the exact solver's result does
not depend on the step, so a long run may continue on a coarser grid after a
finely sampled start). Inside this module a record is a dict of equally long
1-D arrays, ``"time"`` (s) first.
"""

import math

import numpy as np

from . import _validate
from .model.parameters import check_parameters
from .noise import add_noise, noise_sigma
from .parameters import resolve

RECORD_OUTPUTS = ("M_w", "alpha", "alpha_dot", "stuck",
                  "E_input", "E_kinetic", "E_spring", "E_viscous", "E_friction")

# Start angle of a free-vibration test when none is given (rad): the paper does
# not print its value; 5 times the Table 1 freeplay alpha_0 = 0.01 rad, so the
# spring engages and stick-slip (variants 3, 4) shows before the motion stops.
FREE_ALPHA_START = 0.05


def model_parameters(values, free=False):
    """FMU start values, constant external moment and noise settings from user names.

    Parameters
    ----------
    values : dict
        ``{name: value}`` by FMU name or Table 1 name (see :mod:`phaseplane.parameters`),
        plus ``M_ext`` (a constant external moment, N.m), ``np`` (noise
        power, rad^2/Hz) or ``sigma`` (noise standard deviation, rad).
    free : bool
        Free vibration: the generator is switched off (M_w0 = 0) and, unless
        given, the start angle is :data:`FREE_ALPHA_START`.

    Returns
    -------
    parameters : dict
        Complete, checked FMU start values.
    M_ext : float
        Constant external moment, N.m (0 if not given).
    noise : dict
        ``{"np": ...}`` or ``{"sigma": ...}`` or empty; both checked >= 0.

    Raises
    ------
    ValueError
        For an unknown name, a value out of range, or a negative noise setting.
    """
    fmu, noise = resolve(values)
    M_ext = _validate.finite(fmu.pop("M_ext", 0.0), "M_ext")
    if free:
        fmu["M_w0"] = 0.0
        fmu.setdefault("alpha_start", FREE_ALPHA_START)
    for name, value in noise.items():
        _validate.nonnegative(value, "noise power np" if name == "np" else "noise sigma")
    return check_parameters(fmu), M_ext, noise


def sinusoid(amplitude, omega, phase=0.0):
    """The moment ``amplitude * sin(omega t + phase)`` (N.m), a function of t (s)."""
    amplitude = _validate.finite(amplitude, "M_ext amplitude")
    omega = _validate.nonnegative(omega, "M_ext omega")
    phase = _validate.finite(phase, "M_ext phase")
    return lambda t: amplitude * math.sin(omega * t + phase)


def measured_moment(t, M):
    """A measured moment as a function of time: linear interpolation of samples.

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing.
    M : array_like
        Moment, N.m.

    Returns
    -------
    callable
        M(t) for t inside [t[0], t[-1]] (the end values beyond).
    """
    t, M = _validate.record(t, min_samples=2, M=M)
    return lambda time: float(np.interp(time, t, M))


def run_segments(runner, parameters, segments, M_ext=None, outputs=RECORD_OUTPUTS):
    """Run the FMU from t = 0 over communication segments and record its outputs.

    Parameters
    ----------
    runner : phaseplane.fmi.driver.FmuRunner
        The FMU instance (reset and reused).
    parameters : dict
        FMU start values.
    segments : sequence of (float, float)
        ``(t_end, step)`` pairs, s: steps of ``step`` up to ``t_end``, each
        segment starting where the previous one ended.
    M_ext : callable, optional
        External moment M_ext(t), N.m, added to the FMU's generator. FMI 2.0
        holds an input over a step; it is sampled at each step's midpoint so
        that the held staircase has no net delay against M_ext(t).
    outputs : sequence of str
        FMU outputs to record.

    Returns
    -------
    dict of numpy.ndarray
        ``"time"`` (s) and each output, one sample per communication point.
    """
    runner.start(parameters)
    parts, t_start = [], 0.0
    for t_end, step in segments:
        held = None if M_ext is None else (lambda t, h=0.5 * step: M_ext(t + h))
        part = runner.advance(t_start, t_end, step, held, outputs)
        # a segment's first sample is the previous segment's last
        parts.append(part if not parts else {name: values[1:] for name, values in part.items()})
        t_start = t_end
    return {name: np.concatenate([part[name] for part in parts]) for name in parts[0]}


def add_measurement_noise(record, sigma, seed=0):
    """A copy of ``record`` whose ``alpha`` carries white Gaussian noise of ``sigma`` (rad).

    The noise acts on the measurement only, not on the model; the same seed
    gives the same bytes.
    """
    noisy = dict(record)
    noisy["alpha"] = add_noise(record["alpha"], sigma, seed)
    return noisy


def simulate(fmu=None, t_stop=None, step=None, M_ext=None, noise=None, seed=None, outputs=RECORD_OUTPUTS,
             **parameters) -> np.ndarray:
    """Simulate the SteeringPendulum FMU through fmpy and return its record.

    Parameters
    ----------
    fmu : str or path-like, optional
        The FMU file; default: the package's own, built on first use and
        cached (:func:`phaseplane.fmi.default_fmu.default_fmu` says where).
    t_stop : float, optional
        Stop time, s (default: the FMU's DefaultExperiment, 20 s). The run
        starts at t = 0 from ``alpha_start``, ``alpha_dot_start``.
    step : float, optional
        Communication step = sample time, s (default: the DefaultExperiment's,
        1e-3 s); ``t_stop`` must be a whole number of steps. The exact solver's
        answer at a sample does not depend on it.
    M_ext : float, callable or array_like, optional
        External moment added to the built-in generator, N.m: a constant, a
        function M_ext(t) of time in s (sampled at each step's midpoint and
        held over the step, as FMI 2.0 holds an input), or one value per step.
    noise : float or dict, optional
        Measurement noise added to the recorded ``alpha`` only (it does not
        act on the model): a standard deviation in rad, ``{"sigma": rad}``, or
        ``{"np": rad^2/Hz}``, the paper's noise power, sampled at ``step``
        (sigma = sqrt(np/step)). Also accepted as the keywords ``sigma=`` or
        ``np=``.
    seed : int, optional
        Seed of the noise generator (default 0): the same call gives the same
        bytes.
    outputs : sequence of str
        FMU outputs recorded (default: moment, angle, velocity, stuck flag and
        the five energies).
    **parameters
        Start values by FMU name (``J``, ``mu``, ``k``, ``alpha_0``,
        ``M_TK0``, ``M_TS0``, ``M_w0``, ``omega``, ``phi``, ``luz_gen``,
        ``alpha_start``, ...) or Table 1 name (``J``, ``Tlum``, ``K``,
        ``Luz``, ``T_kin``, ``T_stat``, ``Ampl``, ``Omega``, ``Luz_gen``,
        ``Alfa``, ``e``); the others keep Table 1's values.

    Returns
    -------
    numpy.ndarray
        Structured array with the fields ``time`` (s) and each output, one
        row per communication point from t = 0 to ``t_stop``.

    Raises
    ------
    ValueError
        For an unknown name, a value the model does not allow (the message
        names it and the allowed range), or a grid that is not whole steps.
    phaseplane.fmi.driver.FmuError
        If the FMU refuses a step (its message says why).

    Examples
    --------
    >>> import phaseplane as pp
    >>> r = pp.simulate(t_stop=20, step=0.01, M_w0=1, omega=1)
    >>> r["alpha"][-1]  # rad
    """
    from .fmi.default_fmu import resolve_fmu
    from .fmi.driver import FmuRunner

    values = dict(parameters)
    if noise is not None:
        if {"np", "sigma"} & values.keys():
            raise ValueError("noise is given twice: as noise= and as np=/sigma=; give it once")
        values.update(noise if isinstance(noise, dict) else {"sigma": noise})
    start, M_const, noise_settings = model_parameters(values)
    with FmuRunner(resolve_fmu(fmu)) as runner:
        experiment = runner.model_description.defaultExperiment
        t_stop = experiment.stopTime if t_stop is None else t_stop
        step = experiment.stepSize if step is None else step
        t_stop, step = float(t_stop), float(step)
        record = _run(runner, start, t_stop, step, _moment(M_ext, M_const), tuple(outputs))
    sigma = noise_sigma(noise_settings, step)
    if sigma and "alpha" in record:
        record = add_measurement_noise(record, sigma, 0 if seed is None else seed)
    return _structured(record)


def _moment(M_ext, constant):
    """The external moment as run_segments / FmuRunner.advance take it: None, callable or per-step values."""
    if M_ext is None:
        return (lambda t: constant) if constant else None
    if callable(M_ext):
        return (lambda t: M_ext(t) + constant) if constant else M_ext
    values = np.asarray(M_ext, dtype=float)
    if values.ndim == 0:
        return lambda t, m=float(values) + constant: m
    return values + constant


def _run(runner, start, t_stop, step, M_ext, outputs):
    if callable(M_ext) or M_ext is None:
        return run_segments(runner, start, [(t_stop, step)], M_ext, outputs)
    runner.start(start)
    return runner.advance(0.0, t_stop, step, M_ext, outputs)


def _structured(record):
    """A dict of equally long columns as one structured array (fmpy's result type)."""
    columns = {name: np.asarray(values) for name, values in record.items()}
    array = np.empty(len(columns["time"]), dtype=[(name, values.dtype) for name, values in columns.items()])
    for name, values in columns.items():
        array[name] = values
    return array
