"""All the phase-plane readings of one forced record, as numbers.

:func:`analyze` turns a record of moment and angle (simulated or measured)
into the quantities the paper reads off its pictures by eye: the Lissajous
loop area, the harmonics of the response, the reading of the stroboscopic
Poincaré map and the 0-1 test for chaos. What a measured record leaves open
it finds from the record itself, and reports the value used: the forcing
frequency (from the input moment), the end of the transient (where the
stroboscopic sequence stops drifting) and the noise level (from the
samples: its kind, white, coloured or quantised, and size), after the
record's damage (outliers, rows that are not finite) is left out and its
gaps are found. The result is plain JSON, the output of
``phaseplane analyze --json``.
"""

import math

import numpy as np

from .. import _validate
from ..defaults import MAX_PERIOD, N_HARMONICS
from .artefacts import prepare_record
from .forcing import _forcing_frequency
from .harmonics import _harmonics, _thd
from .lissajous import _ellipse_area, _loop_area_per_cycle
from .noise_model import NoiseModel
from .poincare import ATOL, RTOL, _read_map, _strobe_periods, period_numbers
from .sampling import _derivative, _interpolate
from .transient import _settled_from

# Phases per forcing period of the map's state vectors (fewer when the record
# has fewer than two samples per phase, or its noise is correlated: then the
# phases' noise is independent).
PHASES_PER_PERIOD = 128
# Phases of the map lie at least this many correlation times of a coloured noise apart (correlation e**-3).
PHASE_DECORRELATION = 3.0
# A given omega farther than this many standard errors from the input's own is warned about.
OMEGA_WARNING_SIGMAS = 5.0


def _wrap(angle):
    """Angle wrapped to (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


def _forcing(t, M_w, omega, noise):
    """(omega used, its standard error, warnings): the given omega checked against the input's, or the input's."""
    try:
        estimate = _forcing_frequency(t, M_w, noise=noise)
    except ValueError as e:
        if omega is None:
            raise ValueError(f"omega not given and not found in the input: {e}") from None
        return omega, 0.0, []
    if omega is None:
        return estimate.omega, estimate.omega_stderr, []
    allowed = max(OMEGA_WARNING_SIGMAS * estimate.omega_stderr, 1e-9 * omega)
    if abs(omega - estimate.omega) <= allowed:
        return omega, 0.0, []
    return omega, 0.0, [f"omega = {omega:.9g} rad/s was given, but the input moment's frequency is "
                        f"{estimate.omega:.9g} +- {estimate.omega_stderr:.2g} rad/s"]


def analyze(t, M_w, alpha, omega=None, t_transient=None, noise_sigma=None, n_harmonics=N_HARMONICS,
            max_period=MAX_PERIOD, alpha_dot=None):
    """Phase-plane readings of a periodically forced record.

    The record is first checked and prepared (:func:`phaseplane.analysis.artefacts.prepare_record`):
    samples that are not finite or are outliers are left out and reported
    in ``warnings``, gaps are found, and a record that cannot be read is
    refused in one line. The readings then use the whole forcing periods
    that have data.

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing; any step, uneven allowed, any
        clock origin, gaps allowed.
    M_w : array_like
        Input moment, N.m (its first harmonic is the phase reference).
    alpha : array_like
        Response angle, rad.
    omega : float, optional
        Forcing angular frequency, rad/s. Default: estimated from M_w
        (:func:`phaseplane.analysis.forcing.forcing_frequency`); a given
        value that disagrees with M_w is kept and warned about.
    t_transient : float, optional
        Samples before this time (s) are the transient and are left out.
        Default: found where the stroboscopic sequence settles
        (:func:`phaseplane.analysis.transient.settled_from`).
    noise_sigma : float, optional
        Standard deviation of white measurement noise on ``alpha`` (rad);
        0 declares the record exact. Default: the noise's kind and size
        estimated from the record (:func:`phaseplane.analysis.noise_model.estimate_noise`:
        white, AR(1), quantised or none), which set the tolerances of the
        map reading and of the transient.
    n_harmonics : int
        Harmonics of omega reported (for a period-N response N times as
        many components, at multiples of omega/N).
    max_period : int
        Largest period the map reading reports.
    alpha_dot : array_like, optional
        Angular velocity, rad/s, for the map's points; default: estimated
        from alpha (:func:`phaseplane.analysis.sampling.derivative`).

    Returns
    -------
    dict
        ``omega`` (rad/s, used), ``omega_stderr`` (rad/s; 0 when given),
        ``t_transient`` (s, used), ``noise`` {``kind``, ``sigma`` rad,
        ``correlation_time`` s, ``quantum`` rad} and ``noise_sigma`` (its
        sigma), ``gaps`` [{``start``, ``length``} s], ``left_out``
        {column: [times, s]}, ``warnings`` (list of str); ``loop_area`` (J
        per forcing cycle, the closed integral of M_w d(alpha), over the
        complete cycles), ``loop_area_first_harmonic`` (pi*M_1*B_1*sin(lag_1),
        equal to the loop area for a sinusoidal M_w), ``first_harmonic``
        {``amplitude`` rad, ``phase`` = lag of alpha behind M_w at omega,
        rad}, ``harmonics`` {``frequency`` rad/s (k omega/N, N the map's
        period or 1), ``amplitude``, ``phase`` (lag behind the forcing's
        phase times k/N)}, ``thd`` (all components but the one at omega,
        over it: sub-harmonics count), ``mean``; ``poincare`` {``points``
        [[alpha rad, alpha_dot rad/s], ...] at forcing phase 0 of each
        steady period with data, ``t0`` (s, an instant of phase 0),
        ``classification`` ("period-N", "quasi-periodic", "chaotic" or
        "undetermined"), ``reason`` (why undetermined, else ""), ``period``
        (N or None), ``distinct`` (N for period-N, else the separate clouds
        at the noise's tolerance), ``determinism``}; ``chaos_01`` (K of the
        noise-corrected 0-1 test, run on a map that is not periodic and has
        at least 100 points; else None). A wheel that does not move reads
        undetermined with that reason, and its phases and THD are None.
    """
    n_harmonics = _validate.count(n_harmonics, "n_harmonics")
    max_period = _validate.count(max_period, "max_period")
    omega = None if omega is None else _validate.positive(omega, "omega")
    t_transient = None if t_transient is None else _validate.finite(t_transient, "t_transient")
    noise_sigma = None if noise_sigma is None else _validate.nonnegative(noise_sigma, "noise_sigma")
    columns = {"M_w": M_w, "alpha": alpha} | ({} if alpha_dot is None else {"alpha_dot": alpha_dot})
    record = prepare_record(t, columns, may_be_constant=tuple(columns))
    t, M_w, alpha = record.t, record.columns["M_w"], record.columns["alpha"]
    noise = record.noise["alpha"] if noise_sigma is None else _declared_noise(noise_sigma, t)
    omega, omega_stderr, warnings = _forcing(t, M_w, omega, record.noise["M_w"])
    t0 = _harmonics(t, M_w, omega, 1, t[0]).phase_lag[0] / omega
    still = np.ptp(alpha) <= noise.quantum  # within one step of the encoder, or constant
    if still and t_transient is None:  # nothing settles: no transient
        t_transient = t[0]
    strobe = _strobe(t, alpha, omega, t0, t_transient, noise, omega_stderr, record.gaps, max_period)
    reading = _map_reading(t, alpha, omega, noise, strobe, max_period, still)
    if alpha_dot is None:
        velocity = _derivative(t, alpha, strobe["times"][:, 0], noise, 1.0 / omega)[0]
    else:
        velocity = _interpolate(t, record.columns["alpha_dot"], strobe["times"][:, 0], None)[0]
    return {
        "omega": float(omega),
        "omega_stderr": float(omega_stderr),
        "t_transient": strobe["t_transient"],
        "noise": noise.as_dict(),
        "noise_sigma": float(noise.sigma),
        "gaps": [gap.as_dict() for gap in record.gaps],
        "left_out": {name: times.tolist() for name, times in record.left_out.items()},
        "warnings": list(record.warnings) + warnings,
        **_cycle_readings(t, M_w, alpha, omega, strobe["t_transient"], reading["period"] or 1, n_harmonics, still),
        "poincare": {"points": np.column_stack([strobe["values"][:, 0], velocity]).tolist(), "t0": float(t0),
                     "classification": reading["classification"], "reason": reading["reason"],
                     "period": reading["period"], "distinct": reading["distinct"],
                     "determinism": reading["determinism"]},
        "chaos_01": reading["chaos_01"],
    }


def _map_reading(t, alpha, omega, noise, strobe, max_period, still):
    """:func:`phaseplane.analysis.poincare.read_map` of the steady periods' state vectors; for a wheel that
    does not move, undetermined with that reason."""
    if still:
        return _NO_MOTION | {"reason": f"the wheel does not move: the angle stays at {alpha[0]:.6g} rad over the "
                                       "whole record (stuck)", "distinct": 1}
    values = strobe["values"]
    return _read_map(values, strobe["noise"], strobe["error"], max_period, RTOL,
                     np.full(values.shape[1], strobe["floor"]), _amplitude(t, alpha, omega, strobe["times"]),
                     strobe["index"], noise.variance_error)


def _cycle_readings(t, M_w, alpha, omega, t_transient, N, n_harmonics, still):
    """The readings over the steady cycles of a period-N response: loop area, harmonics, THD, mean."""
    forcing = _harmonics(t, M_w, omega, 1, t_transient)
    response = _harmonics(t, alpha, omega / N, N * n_harmonics, t_transient)
    # Phases relative to the forcing's first harmonic, so that a measured
    # record with an unknown time origin reads the same as a simulation.
    order = np.arange(1, N * n_harmonics + 1)
    lags = [None if still else _wrap(p - k / N * forcing.phase_lag[0]) for k, p in zip(order, response.phase_lag)]
    amplitudes = np.zeros(order.size) if still else response.amplitude
    B1, lag1 = float(amplitudes[N - 1]), lags[N - 1]
    return {
        "loop_area": float(_loop_area_per_cycle(t, M_w, alpha, omega / N, t_transient) / N),
        "loop_area_first_harmonic": 0.0 if still else _ellipse_area(forcing.amplitude[0], B1, lag1),
        "first_harmonic": {"amplitude": B1, "phase": lag1},
        "harmonics": {"frequency": [float(k * omega / N) for k in order],
                      "amplitude": [float(a) for a in amplitudes], "phase": lags},
        "thd": None if still else float(_thd(amplitudes, N)),
        "mean": float(response.mean),
    }


# The map reading of a wheel that does not move.
_NO_MOTION = {"classification": "undetermined", "period": None, "chaos_01": None, "determinism": None}


def _declared_noise(sigma, t):
    """The noise model of a given standard deviation: white, or none for 0 (an exact record)."""
    return NoiseModel("white" if sigma > 0 else "none", sigma, sample_time=float(np.median(np.diff(t))))


def _phases_per_period(t, period, noise):
    """Phases per forcing period of the map's state vectors: PHASES_PER_PERIOD, fewer when the record has
    fewer than two samples per phase or the noise is correlated over more than a third of a phase's spacing
    (then the phases' noise is independent)."""
    per_period = int(min(PHASES_PER_PERIOD, period / np.median(np.diff(t)) // 2))
    if per_period < 1:
        raise ValueError(f"the record has fewer than 2 samples per forcing period ({period:g} s): "
                         "it cannot be read at the forcing's phases")
    if noise.kind == "ar1":
        per_period = max(1, min(per_period, int(period / (PHASE_DECORRELATION * noise.correlation_time))))
    return per_period


def _amplitude(t, alpha, omega, times):
    """The motion's size, rad: half the range of its mean course over a period (at up to PHASES_PER_PERIOD
    phases, the steady periods ``times[:, 0]`` averaged, so that the noise averages out)."""
    phases = int(min(PHASES_PER_PERIOD, 2.0 * np.pi / omega / np.median(np.diff(t)) // 2))
    course = np.interp(times[:, :1] + 2.0 * np.pi / omega * np.arange(phases) / phases, t, alpha).mean(axis=0)
    return 0.5 * float(np.ptp(course))


def _strobe(t, alpha, omega, t0, t_transient, noise, omega_stderr, gaps, max_period):
    """The steady periods' state vectors (:func:`strobe_periods`) after the transient, found or given.

    Returns a dict: ``times``, ``values``, ``noise``, ``error`` (M, P),
    ``index`` (the periods' numbers), ``t_transient`` (s) and ``floor``.
    """
    per_period = _phases_per_period(t, 2.0 * np.pi / omega, noise)
    # exact data are judged on the motion's scale (all phases share the unit: a phase where
    # alpha passes near 0 gets the same floor)
    floor = max(RTOL * float(np.max(np.abs(alpha))), ATOL)
    start = t[0] if t_transient is None else t_transient
    times, values, deviation, error = _strobe_periods(t, alpha, omega, t0, start, per_period, noise, omega_stderr,
                                                      gaps)
    index = period_numbers(times, omega)
    if t_transient is None:
        first = _settled_from(values, deviation, error, max_period, RTOL, floor, index, noise.variance_error)
        times, values, deviation, error, index = (a[first:] for a in (times, values, deviation, error, index))
        t_transient = float(times[0, 0]) if first else float(t[0])
    return {"times": times, "values": values, "noise": deviation, "error": error, "index": index,
            "t_transient": float(t_transient), "floor": floor}


def map_summary(readings):
    """The map's reading in a few words, as figures and tables show it.

    "period-N"; "quasi-periodic, 0-1 test K = 0.02"; "chaotic, 0-1 test K =
    0.98"; "undetermined (<cause>)", the cause being the start of ``reason``.

    Parameters
    ----------
    readings : dict
        What :func:`analyze` returns.
    """
    strobe = readings["poincare"]
    kind = strobe["classification"]
    if kind == "undetermined":
        return f"undetermined ({strobe['reason'].split(':')[0]})"
    if readings["chaos_01"] is not None:
        return f"{kind}, 0-1 test K = {readings['chaos_01']:.2f}"
    return kind
