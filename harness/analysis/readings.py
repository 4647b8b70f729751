"""All the phase-plane readings of one forced record, as numbers.

:func:`analyze` turns a record of moment and angle (simulated or measured)
into the quantities the paper reads off its pictures by eye: the Lissajous
loop area, the harmonics of the response, the reading of the stroboscopic
Poincaré map and the 0-1 test for chaos. The result is plain JSON, the
output of ``phaseplane analyze --json``.
"""

import math


from .. import _validate
from .chaos import zero_one_test
from .harmonics import harmonics, thd
from .lissajous import ellipse_area, loop_area_per_cycle
from .poincare import classify_map, poincare_map

# The 0-1 test needs this many map points to say anything (Gottwald and
# Melbourne advise about a thousand for a firm answer).
MIN_POINTS_CHAOS = 100


def _wrap(angle):
    """Angle wrapped to (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


def analyze(t, M_w, alpha, omega, t_transient=0.0, noise_sigma=None, n_harmonics=10, max_period=16):
    """Phase-plane readings of a record forced at ``omega``.

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing.
    M_w : array_like
        Input moment, N.m (its first harmonic is the phase reference).
    alpha : array_like
        Response angle, rad.
    omega : float
        Forcing angular frequency, rad/s.
    t_transient : float
        Samples before this time (s) are the transient and are left out.
    noise_sigma : float, optional
        Standard deviation of the measurement noise on ``alpha`` (rad); it
        sets the tolerance of the Poincaré-map reading.
    n_harmonics : int
        Number of harmonics reported.
    max_period : int
        Largest period the map reading tries.

    Returns
    -------
    dict
        ``loop_area`` (J per cycle, the closed integral of M_w d(alpha)),
        ``loop_area_first_harmonic`` (pi*M_1*B_1*sin(lag_1), equal to the loop
        area for a sinusoidal M_w), ``first_harmonic`` {``amplitude`` rad,
        ``phase`` = lag of alpha behind M_w, rad}, ``harmonics`` {``amplitude``,
        ``phase``} lists for harmonics 1..n, ``thd``, ``mean``, ``poincare``
        {``points`` [[M_w, alpha], ...], ``distinct``, ``classification``,
        ``period``}, ``chaos_01`` (K in [0, 1], or None with fewer than
        MIN_POINTS_CHAOS map points).
    """
    t, M_w, alpha = _validate.record(t, M_w=M_w, alpha=alpha)
    omega = _validate.positive(omega, "omega")
    forcing = harmonics(t, M_w, omega, n=1, t_transient=t_transient)
    response = harmonics(t, alpha, omega, n=n_harmonics, t_transient=t_transient)
    # Phases relative to the forcing's first harmonic, so that a measured
    # record with an unknown time origin reads the same as a simulation.
    lag_M = forcing.phase_lag[0]
    B1, lag1 = response.amplitude[0], _wrap(response.phase_lag[0] - lag_M)
    lags = [_wrap(p - (k + 1) * lag_M) for k, p in enumerate(response.phase_lag)]
    strobe = poincare_map(t, M_w, alpha, omega, t_transient=t_transient, t0=lag_M / omega)[0]
    reading = classify_map(strobe, noise_sigma=(0.0, noise_sigma or 0.0), max_period=max_period)
    return {
        "loop_area": float(loop_area_per_cycle(t, M_w, alpha, omega, t_transient)),
        "loop_area_first_harmonic": ellipse_area(forcing.amplitude[0], B1, lag1),
        "first_harmonic": {"amplitude": float(B1), "phase": lag1},
        "harmonics": {"amplitude": [float(a) for a in response.amplitude], "phase": lags},
        "thd": float(thd(response.amplitude)),
        "mean": float(response.mean),
        "poincare": {"points": strobe.tolist(), "distinct": reading["distinct"],
                     "classification": reading["classification"], "period": reading["period"]},
        "chaos_01": (float(zero_one_test(strobe[:, 1])) if len(strobe) >= MIN_POINTS_CHAOS else None),
    }

