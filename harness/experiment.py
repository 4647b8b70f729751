"""One experiment on the FMU: parameters + excitation + measurement noise -> a record.

A record is a dict of equally long 1-D arrays, ``"time"`` (s) first, then the
FMU outputs of :data:`RECORD_OUTPUTS`; it is written and read in fmpy's CSV
format (``fmpy.util.write_csv``: a header of quoted names, ``"time"`` first,
one row per sample)::

    with FmuRunner(fmu) as runner:
        record = simulate(runner, {"alpha_0": 0.0}, [(20.0, 1e-3)])
    write_record("run.csv", add_measurement_noise(record, sigma=7e-4, seed=1))

The communication grid is given as segments ``[(t_end, step), ...]`` from
t = 0: the exact solver's result does not depend on the step, so a long run
may continue on a coarser grid after a finely sampled start.
"""

import math

import numpy as np

from steering_pendulum.parameters import check_parameters

from . import _validate
from .analysis import analyze, energy_residual
from .harmonics import first_harmonic
from .lissajous import ellipse_eq13_residual, lissajous
from .noise import add_noise, sigma_from_power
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
        ``{name: value}`` by FMU name or Table 1 name (see :mod:`harness.parameters`),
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


def noise_sigma(noise, sample_time):
    """Standard deviation (rad) of the noise settings of :func:`model_parameters`.

    ``np`` is a power spectral density height: sampled every ``sample_time``
    (s) it has sigma = sqrt(np / sample_time) (SPEC.md section 1).
    """
    if "np" in noise:
        return sigma_from_power(noise["np"], sample_time)
    return float(noise.get("sigma", 0.0))


def linear_response(J, mu, k, M_w0, omega):
    """Steady response of J a'' + mu a' + k a = M_w0 sin(omega t): amplitude (rad) and lag (rad).

    From the transfer function 1 / (k - J omega^2 + i mu omega); the lag
    psi >= 0 means alpha = B sin(omega t - psi) is behind the moment. The
    eq.-13 ellipse of the linear model has these B and psi.
    """
    h = complex(k - J * omega**2, mu * omega)
    return abs(M_w0) / abs(h), math.atan2(h.imag, h.real)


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


def simulate(runner, parameters, segments, M_ext=None, outputs=RECORD_OUTPUTS):
    """Run the FMU from t = 0 over communication segments and record its outputs.

    Parameters
    ----------
    runner : harness.driver.FmuRunner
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


def write_record(path, record):
    """Write a record in fmpy's CSV format (``fmpy.util.write_csv``, readable by ``read_csv``).

    Every column is written as float with the shortest repr that round-trips,
    Booleans as 0.0/1.0 (fmpy's reader parses floats only).
    """
    names = list(record)
    columns = [np.asarray(record[name], dtype=float).tolist() for name in names]
    with open(path, "w") as f:
        f.write(",".join(f'"{name}"' for name in names) + "\n")
        f.writelines(",".join(map(repr, row)) + "\n" for row in zip(*columns))


def read_record(path, columns=None):
    """Read chosen columns of a CSV record (fmpy's format, or any comma-separated table with a header).

    Parameters
    ----------
    path : str or path-like
        The CSV file; its first line names the columns (quoted or not).
    columns : sequence of str, optional
        The columns to read, the first being time (default: all, as in the file).

    Returns
    -------
    dict of numpy.ndarray
        Column name -> float samples, in the order of ``columns``.

    Raises
    ------
    ValueError
        For a missing column (the message lists those present), a value that
        is not a number, fewer than 2 rows, or a time column that is not
        strictly increasing (the message gives the row).
    OSError
        If the file cannot be read.
    """
    with open(path) as f:
        header = [name.strip().strip('"') for name in f.readline().rstrip("\n").split(",")]
    columns = list(header if columns is None else columns)
    missing = [name for name in columns if name not in header]
    if missing:
        raise ValueError(f"{path}: no column {', '.join(map(repr, missing))}; "
                         f"the columns are {', '.join(map(repr, header))}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2,
                      usecols=[header.index(name) for name in columns])
    if data.shape[0] < 2:
        raise ValueError(f"{path}: needs at least 2 rows of data, has {data.shape[0]}")
    record = {name: data[:, j] for j, name in enumerate(columns)}
    t = record[columns[0]]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        row = bad[0] + 2  # the row of the offending value, counting data rows from 1
        raise ValueError(f"{path}: time column {columns[0]!r} is not strictly increasing at data row {row} "
                         f"({float(t[bad[0] + 1])!r} after {float(t[bad[0]])!r})")
    return record


def forced_readings(record, parameters, omega, t_transient, noise_sigma=None):
    """Readings of a forced record: :func:`harness.analysis.analyze`, the linear model, the energy balance.

    Parameters
    ----------
    record : dict of numpy.ndarray
        ``time``, ``M_w``, ``alpha`` and the FMU's ``E_*`` outputs.
    parameters : dict
        FMU start values (J, mu, k of the linear model).
    omega : float
        Forcing angular frequency, rad/s.
    t_transient : float
        Start of the steady part, s.
    noise_sigma : float, optional
        Measurement noise on alpha, rad.

    Returns
    -------
    dict
        ``noise_sigma``; ``readings`` (analyze's JSON); ``linear_model``
        {``forcing_amplitude`` N.m (first harmonic of M_w), ``amplitude`` rad,
        ``phase`` rad, ``loop_area`` J}; ``ellipse_eq13_residual_rms``, the RMS of the eq.-13
        residual of the steady Lissajous points against the linear model's
        ellipse (0 for a linear response, large where freeplay and friction
        deform it; a thin ellipse, small lag, makes it sensitive to noise);
        ``energy_residual``.
    """
    t, M_w, alpha = record["time"], record["M_w"], record["alpha"]
    A = first_harmonic(t, M_w, omega, t_transient)[0]
    B, lag = linear_response(parameters["J"], parameters["mu"], parameters["k"], A, omega)
    residual = ellipse_eq13_residual(*lissajous(t, M_w, alpha, omega, t_transient), A, B, lag)
    return {
        "noise_sigma": noise_sigma,
        "readings": analyze(t, M_w, alpha, omega, t_transient=t_transient, noise_sigma=noise_sigma),
        "linear_model": {"forcing_amplitude": A, "amplitude": B,
                         "phase": lag, "loop_area": math.pi * A * B * math.sin(lag)},
        "ellipse_eq13_residual_rms": float(np.sqrt(np.mean(residual**2))),
        "energy_residual": energy_residual(record),
    }


def free_readings(record, parameters):
    """Where a free motion ends, against its resting band, and the energy balance residual.

    The resting band |alpha| <= alpha_0 + M_TS0/k is where the spring moment
    cannot overcome static friction (SPEC.md section 3).

    Returns
    -------
    dict
        ``rest`` {``alpha_end`` rad, ``stuck_end``, ``t_stop`` (s, start of
        the final stuck phase, or None), ``resting_band`` rad,
        ``inside_band``}; ``energy_residual``.
    """
    stuck = np.asarray(record["stuck"], dtype=bool)
    moving = np.flatnonzero(~stuck)
    t_stop = None
    if stuck[-1]:
        t_stop = float(record["time"][moving[-1] + 1] if moving.size else record["time"][0])
    band = parameters["alpha_0"] + parameters["M_TS0"] / parameters["k"]
    alpha_end = float(record["alpha"][-1])
    rest = {"alpha_end": alpha_end, "stuck_end": bool(stuck[-1]), "t_stop": t_stop,
            "resting_band": band, "inside_band": abs(alpha_end) <= band}
    return {"rest": rest, "energy_residual": energy_residual(record)}
