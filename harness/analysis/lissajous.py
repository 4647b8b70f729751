"""Lissajous figure (M_w, alpha) of a sinusoidally forced record and its loop area.

Sign convention, used by the whole harness: a phase lag psi >= 0 means the
response is behind the forcing,

    M_w = A sin(omega t),    alpha = B sin(omega t - psi).

The paper writes y = B sin(omega t + phi) (its eqs. 3-4), i.e. phi = -psi. Its
eq. (13) contains phi only through sin(phi)**2 and cos(phi), so the ellipse is
the same curve for either sign; what the sign fixes is the sense of travel. With
alpha lagging, the point (M_w, alpha) turns counter-clockwise in the plane with
M_w on the horizontal axis, and the closed integral of M_w d(alpha) -- the work
done by the forcing per cycle, i.e. the energy dissipated -- is positive.
"""

import numpy as np

from .. import _validate
from .sampling import gap_steps


def _whole_periods(t, t_transient, omega):
    """Start time and number of the last whole forcing periods of `t` after `t_transient`."""
    period = 2.0 * np.pi / omega
    span = t[-1] - max(t_transient, t[0])
    n = int(np.floor(span / period + _validate.PERIOD_SLACK))
    if n < 1:
        raise ValueError(
            f"no whole forcing period (2*pi/omega = {period:g} s) between "
            f"t_transient = {t_transient:g} s and the end of the record t = {t[-1]:g} s"
        )
    return t[-1] - n * period, n


def steady_window(t, t_transient, omega):
    """Mask of the samples in the last whole number of forcing periods after a transient.

    The window ends at the last sample and reaches back n = floor((t[-1] -
    max(t_transient, t[0])) / T) periods T = 2*pi/omega, so the newest (most
    settled) data are used. Whole periods are what make a Lissajous figure a closed loop and
    harmonic projections free of leakage, whatever the phase at which the window
    starts.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing (uneven spacing allowed).
    t_transient : float
        Time [s] before which the record is discarded (settling of the transient).
    omega : float
        Forcing angular frequency [rad/s], > 0.

    Returns
    -------
    mask : ndarray of bool, shape (N,)
        True for samples with t >= t[-1] - n*T. If the sampling grid does not
        fall on t[-1] - n*T, the window is shorter than n*T by less than one
        sample interval.

    Raises
    ------
    ValueError
        If `t` is invalid, `omega` is not positive, or not one whole period
        fits between `t_transient` and the end of the record.
    """
    t = _validate.record(t)[0]
    return _steady_window(t, *_clock(t_transient, omega))


def _clock(t_transient, omega):
    """(t_transient, omega) checked: s finite, rad/s > 0."""
    return _validate.finite(t_transient, "t_transient"), _validate.positive(omega, "omega")


def _steady_window(t, t_transient, omega):
    """:func:`steady_window` of checked values."""
    start, _ = _whole_periods(t, t_transient, omega)
    return t >= start - _validate.PERIOD_SLACK * 2.0 * np.pi / omega


def lissajous(t, M_w, alpha, omega, t_transient=0.0):
    """Lissajous figure: the forcing and the response on whole forcing periods.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing.
    M_w : array_like, shape (N,)
        Forcing moment [N m] (horizontal axis of the figure).
    alpha : array_like, shape (N,)
        Response angle [rad] (vertical axis).
    omega : float
        Forcing angular frequency [rad/s].
    t_transient : float, default 0.0
        Samples before this time [s] are discarded.

    Returns
    -------
    M_w, alpha : ndarray
        The samples inside :func:`steady_window`.

    Raises
    ------
    ValueError
        On invalid input (see :func:`steady_window`), or arrays of unequal length.
    """
    t, M_w, alpha = _validate.record(t, M_w=M_w, alpha=alpha)
    mask = _steady_window(t, *_clock(t_transient, omega))
    return M_w[mask], alpha[mask]


def loop_area(M_w, alpha):
    """Signed closed integral of M_w d(alpha) along a sampled curve [J].

    Computed with the trapezoid rule on d(alpha), the curve being closed by the
    straight segment from the last sample back to the first; this is exactly
    the signed area of the polygon through the samples (shoelace formula).

    Parameters
    ----------
    M_w : array_like, shape (N,)
        Moment [N m], N >= 3.
    alpha : array_like, shape (N,)
        Angle [rad].

    Returns
    -------
    float
        The loop integral [J = N m rad]. Positive when the loop turns
        counter-clockwise with M_w horizontal, i.e. for a dissipating system
        whose alpha lags M_w. Over exactly one forcing period it is the work
        of the forcing per cycle; over n whole periods it is n times that
        (see :func:`loop_area_per_cycle`).

    Raises
    ------
    ValueError
        If the arrays differ in length, have fewer than 3 samples or are not finite.
    """
    return _loop_area(*_validate.same_length(3, M_w=M_w, alpha=alpha))


def _loop_area(M_w, alpha):
    """:func:`loop_area` of checked arrays."""
    m = np.append(M_w, M_w[0])
    a = np.append(alpha, alpha[0])
    return float(np.sum(0.5 * (m[1:] + m[:-1]) * np.diff(a)))


def loop_area_per_cycle(t, M_w, alpha, omega, t_transient=0.0):
    """Work of the forcing per cycle [J]: loop area on whole periods / number of periods.

    Only complete cycles count: where the record has gaps (rows missing:
    :func:`phaseplane.analysis.sampling.gap_steps`), the closed integral of
    M_w d(alpha) is taken over each whole period of the window that has
    all its data (trapezoid rule, the ends interpolated on the period's
    bounds) and averaged over those; a chord across a gap would cut the
    missing part of the loop away.

    Parameters
    ----------
    t, M_w, alpha, omega, t_transient
        As for :func:`lissajous`.

    Returns
    -------
    float
        :func:`loop_area` over the :func:`steady_window` divided by its number
        of whole periods. For a steady periodic response it equals the energy
        dissipated per cycle, and pi*M_w0*B1*sin(psi1) when M_w = M_w0 sin(omega t)
        (see :func:`ellipse_area`).

    Raises
    ------
    ValueError
        As :func:`lissajous`, or if no whole period of the window is free of gaps.
    """
    t, M_w, alpha = _validate.record(t, M_w=M_w, alpha=alpha)
    t_transient, omega = _clock(t_transient, omega)
    return _loop_area_per_cycle(t, M_w, alpha, omega, t_transient)


def _loop_area_per_cycle(t, M_w, alpha, omega, t_transient):
    """:func:`loop_area_per_cycle` of checked values."""
    mask = _steady_window(t, t_transient, omega)
    start, n = _whole_periods(t, t_transient, omega)
    gap = gap_steps(t)
    if not np.any(gap[mask[1:] & mask[:-1]]):
        return _loop_area(M_w[mask], alpha[mask]) / n
    # the work up to each sample, and up to each bound of the whole periods
    work = np.concatenate([[0.0], np.cumsum(0.5 * (M_w[1:] + M_w[:-1]) * np.diff(alpha))])
    bounds = start + 2.0 * np.pi / omega * np.arange(n + 1)
    i = np.clip(np.searchsorted(t, bounds, side="right") - 1, 0, t.size - 2)
    w = np.clip((bounds - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
    M_b, alpha_b = (1 - w) * M_w[i] + w * M_w[i + 1], (1 - w) * alpha[i] + w * alpha[i + 1]
    work_b = work[i] + 0.5 * (M_w[i] + M_b) * (alpha_b - alpha[i])
    # a cycle is complete when no gap step lies within it
    gaps_before = np.concatenate([[0], np.cumsum(gap)])
    complete = gaps_before[np.searchsorted(t, bounds[1:], side="left").clip(max=t.size - 1)] == gaps_before[i[:-1]]
    if not np.any(complete):
        raise ValueError("no whole forcing period of the steady part is free of gaps: no loop area")
    return float(np.mean(np.diff(work_b)[complete]))


def ellipse_eq13(A, B, lag, n=400):
    """Points of the linear-model Lissajous ellipse (paper eq. 13).

    w = A sin(theta), y = B sin(theta - lag), theta = linspace(0, 2*pi, n):
    the figure of a linear system whose response of amplitude B lags the
    forcing of amplitude A by `lag`. The last point repeats the first, so the
    curve plots closed.

    Parameters
    ----------
    A : float
        Forcing amplitude [N m].
    B : float
        Response amplitude [rad].
    lag : float
        Phase lag psi [rad] of y behind w (psi = -phi of the paper).
    n : int, default 400
        Number of points, >= 3.

    Returns
    -------
    w, y : ndarray, shape (n,)
        Forcing [N m] and response [rad] along the ellipse, traversed
        counter-clockwise (w horizontal) for 0 < lag < pi.
    """
    A = _validate.finite(A, "A")
    B = _validate.finite(B, "B")
    lag = _validate.finite(lag, "lag")
    theta = np.linspace(0.0, 2.0 * np.pi, _validate.count(n, "n", 3))
    return A * np.sin(theta), B * np.sin(theta - lag)


def ellipse_eq13_residual(w, y, A, B, lag):
    """Left side of paper eq. (13) minus 1: zero on the ellipse of (A, B, lag).

    (y/(B s))**2 - 2 y w cos(lag)/(B A s**2) + (w/(A s))**2 - 1, s = sin(lag).
    Negative inside the ellipse, positive outside. Unchanged by lag -> -lag, so
    it cannot tell a lag from a lead (the loop's sense of travel can, see
    :func:`loop_area`).

    Parameters
    ----------
    w : array_like
        Forcing [N m].
    y : array_like
        Response [rad], broadcastable with `w`.
    A, B : float
        Amplitudes [N m], [rad], > 0.
    lag : float
        Phase lag [rad]; sin(lag) must not vanish.

    Returns
    -------
    ndarray
        The residual, dimensionless.

    Raises
    ------
    ValueError
        If A or B is not positive, or sin(lag) = 0 (the ellipse degenerates to
        the segment y = +-(B/A) w of paper eq. 12 and eq. 13 divides by zero).
    """
    A = _validate.positive(A, "A")
    B = _validate.positive(B, "B")
    s = np.sin(_validate.finite(lag, "lag"))
    if abs(s) < 1e-12:
        raise ValueError(
            f"sin(lag) = 0 for lag = {lag!r}: eq. (13) is undefined, the ellipse is a line"
        )
    w = np.asarray(w, dtype=float)
    y = np.asarray(y, dtype=float)
    cross = 2.0 * y * w * np.cos(lag) / (B * A * s**2)
    return (y / (B * s)) ** 2 - cross + (w / (A * s)) ** 2 - 1.0


def ellipse_area(A, B, lag):
    """Signed area pi*A*B*sin(lag) of the eq. (13) ellipse [J].

    Equals the loop integral of w dy around :func:`ellipse_eq13`; positive for a
    lagging response (0 < lag < pi), the energy a linear system dissipates per
    cycle. With A = M_w0 and (B, lag) the first harmonic (B1, psi1) of any
    periodic alpha it is also the loop area of a response to M_w0 sin(omega t),
    linear or not: over a period only the first harmonic of alpha does work
    against the sinusoid (orthogonality), so freeplay and stick-slip responses
    obey it too.

    Parameters
    ----------
    A, B, lag : float
        Forcing amplitude [N m], response amplitude [rad] and phase lag
        [rad], as for :func:`ellipse_eq13`.

    Returns
    -------
    float
        Signed area [J].
    """
    return _ellipse_area(_validate.finite(A, "A"), _validate.finite(B, "B"), _validate.finite(lag, "lag"))


def _ellipse_area(A, B, lag):
    """:func:`ellipse_area` of checked values."""
    return float(np.pi * A * B * np.sin(lag))
