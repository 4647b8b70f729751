"""A sampled signal between its samples: gaps, interpolation and its error, derivative, smoothing window.

What a reading of a measured record needs to know about its samples: where
rows are missing (:func:`gap_steps`), the value at any instant with what
that value may be wrong by (:func:`interpolate`), the rate of change at an
instant without amplifying the noise beyond need (:func:`derivative`), and
the window of a local polynomial fit that best balances the noise against
the bias (:func:`smoothing_window`, the one rule for every smoothing of the
package). The noise itself is :mod:`phaseplane.analysis.noise_model`'s.
All work on uneven time stamps.
"""

import math

import numpy as np
from scipy.ndimage import median_filter

from .. import _validate

# A step longer than this many times the typical step around it is a gap (rows missing).
GAP_FACTOR = 5.0
# Steps around each step that set its typical value (their median).
GAP_WINDOW = 21
# Window lengths tried by the smoothing rule (a geometric grid: the error is flat near its minimum).
WINDOWS_TRIED = 24
# Second differences within this many of their noise standard deviations are
# taken as noise when bounding the interpolation error.
CURVATURE_NOISE_SIGMAS = 3.0


def _divided_difference_weights(t, order):
    """Weights of x[i..i+order] in the divided difference of that order, shape (order + 1, N - order).

    The divided difference f[t_i, ..., t_i+order] = sum_j x_j / prod_{k != j} (t_j - t_k)
    annihilates every polynomial of degree < order, on any spacing.
    """
    n = t.size - order
    w = np.ones((order + 1, n))
    for j in range(order + 1):
        for k in range(order + 1):
            if k != j:
                w[j] /= t[j : j + n] - t[k : k + n]
    return w


def gap_steps(t):
    """Mask of the steps t[i + 1] - t[i] that are gaps: longer than GAP_FACTOR times the typical step around them.

    The typical step is the median of the GAP_WINDOW steps centred on each,
    so that a record whose step changes (a finer start, an adaptive
    solver's output) has no gap where it changes, while rows missing from
    an even sampling show.
    """
    steps = np.diff(np.asarray(t, dtype=float))
    if steps.size < 3:
        return np.zeros(steps.size, dtype=bool)
    typical = median_filter(steps, size=min(GAP_WINDOW, steps.size), mode="nearest")
    return steps > GAP_FACTOR * typical


def _curvature(t, x, sigma, bound):
    """|x''| at each sample beyond what noise of sigma and errors bounded by ``bound`` explain (the ends take
    their neighbours')."""
    w = 2.0 * _divided_difference_weights(t, 2)  # x'' = 2 f[t_i-1, t_i, t_i+1]
    second = w[0] * x[:-2] + w[1] * x[1:-1] + w[2] * x[2:]
    allowed = CURVATURE_NOISE_SIGMAS * sigma * np.sqrt(np.sum(w**2, axis=0)) + bound * np.sum(np.abs(w), axis=0)
    excess = np.maximum(np.abs(second) - allowed, 0.0)
    return np.concatenate([[excess[0]], excess, [excess[-1]]])


def interpolate(t, x, times, noise=None):
    """x at any instants by linear interpolation, with the standard deviation of its noise and a bound of its error.

    Linear interpolation does not overshoot at the kinks of stick-slip or
    freeplay motion. Its error at t_i + w dt (0 <= w <= 1) is w (1 - w)
    dt**2 |x''| / 2 on a smooth stretch and at most w (1 - w) dt |jump of
    x'| across a kink; the bound returned, 2 w (1 - w) dt**2 max|x''| over
    the two samples, from their second divided differences in excess of
    what the noise explains, covers both, plus the bound of the samples'
    own error that is not Gaussian (a quantiser's half step). Where the
    instants fall on samples the interpolation adds nothing.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s, strictly increasing, N >= 3.
    x : array_like, shape (N,)
        Signal.
    times : array_like
        Instants, s, inside [t[0], t[-1]] (outside: the end values).
    noise : NoiseModel, optional
        The noise of the samples (:func:`phaseplane.analysis.noise_model.estimate_noise`); default: exact.

    Returns
    -------
    values : ndarray, shape of ``times``
    deviation : ndarray
        Standard deviation of each value's Gaussian noise, unit of x (the
        two samples' noise weighted by 1 - w and w, correlated as the noise is).
    error : ndarray
        Bound of each value's deterministic error, unit of x.
    """
    t, x = _validate.record(t, x=x)
    return _interpolate(t, x, np.asarray(times, dtype=float), noise)


def _interpolate(t, x, times, noise):
    """:func:`interpolate` of checked values."""
    i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
    dt = t[i + 1] - t[i]
    w = np.clip((times - t[i]) / dt, 0.0, 1.0)
    gaussian = None if noise is None else noise.gaussian()
    bound = 0.0 if noise is None else noise.bound
    curvature = _curvature(t, x, 0.0 if gaussian is None else gaussian.sigma, bound)
    values = (1.0 - w) * x[i] + w * x[i + 1]
    error = 2.0 * w * (1.0 - w) * dt**2 * np.maximum(curvature[i], curvature[i + 1]) + bound
    if gaussian is None or gaussian.sigma == 0:
        return values, np.zeros_like(values), error
    deviation = np.sqrt(gaussian.variance(np.stack([1.0 - w, w], axis=-1), step=dt))
    return values, deviation, error


def smoothing_window(noise, dt, scale_time, size, derivative=1, degree=2, max_samples=None):
    """Samples in the Savitzky-Golay window that estimates a derivative with the least mean square error.

    A local polynomial least-squares fit of ``degree`` over n samples (odd)
    estimates the ``derivative``-th derivative at its centre with weights c
    (``scipy.signal.savgol_coeffs``); its error is its noise, the variance
    of c @ e for the noise model (white or AR(1) exactly), plus its bias,
    the Taylor terms of degree + 1 and degree + 2 that the weights do not
    cancel, for a motion of amplitude ``size`` changing over ``scale_time``
    (its k-th derivative taken as size / scale_time**k, a sinusoid's). The
    window minimising their sum over a geometric grid of odd lengths is
    returned: the shortest one for an exact record, longer as the noise
    grows (as its variance to the power 1 / (2 degree + 3)).

    Parameters
    ----------
    noise : NoiseModel or None
        The noise of the samples (:func:`phaseplane.analysis.noise_model.estimate_noise`); None: exact.
    dt : float
        Sample time, s.
    scale_time : float
        Time over which the motion changes by its own size, s (1/omega for a sinusoid of omega rad/s).
    size : float
        The motion's amplitude, unit of the samples.
    derivative, degree : int
        The derivative estimated (0: the smoothed value) and the fit's degree (> derivative).
    max_samples : int, optional
        Longest window (default: a half period, pi scale_time / dt).

    Returns
    -------
    int
        Odd window length, samples, at least degree + 1 (rounded up to odd).
    """
    from scipy.signal import savgol_coeffs

    shortest = degree + 1 + degree % 2
    if noise is None or noise.sigma == 0:  # the bias alone: the shortest window
        return shortest
    longest = int(math.pi * scale_time / dt) if max_samples is None else int(max_samples)
    longest = max(shortest, longest - (1 - longest % 2))
    best, best_error = shortest, math.inf
    for n in np.unique(np.geomspace(shortest, longest, WINDOWS_TRIED).astype(int) | 1):
        c = savgol_coeffs(n, degree, deriv=derivative, delta=dt, use="dot")
        offsets = (np.arange(n) - n // 2) * dt
        bias = sum(abs(c @ offsets**k) / math.factorial(k) * size / scale_time**k for k in (degree + 1, degree + 2))
        error = (0.0 if noise is None else float(noise.variance(c))) + bias**2
        if error < best_error:
            best, best_error = int(n), error
    return best


def derivative(t, x, times, noise=None, scale_time=None):
    """dx/dt at instants by local quadratic least squares, its window set by the noise.

    Around each instant the samples within +-h are fitted by a parabola in
    time; its slope at the instant is the estimate. h is the half-width of
    :func:`smoothing_window` for the noise and the motion (derivative 1,
    degree 2): with no noise the nearest samples (central differences on
    uneven steps), wider as the noise grows, at most scale_time / 2.

    Parameters
    ----------
    t, x : array_like, shape (N,)
        Samples, as for :func:`interpolate`.
    times : array_like, shape (K,)
        Instants, s.
    noise : NoiseModel, optional
        The noise of x (:func:`phaseplane.analysis.noise_model.estimate_noise`); default: none, an exact record.
    scale_time : float, optional
        Time over which x changes by its own size, s (e.g. 1/omega of the
        forcing); default: the record's length / 10.

    Returns
    -------
    slope : ndarray, shape (K,)
        dx/dt, unit of x per s.
    noise : ndarray, shape (K,)
        Standard deviation of the slope's noise (of the fit's weights on the noise).
    """
    t, x = _validate.record(t, x=x)
    tau = (t[-1] - t[0]) / 10.0 if scale_time is None else _validate.positive(scale_time, "scale_time")
    return _derivative(t, x, np.atleast_1d(np.asarray(times, dtype=float)), noise, tau)


def _derivative(t, x, times, noise, tau):
    """:func:`derivative` of checked values, ``tau`` the scale time (s)."""
    dt = float(np.median(np.diff(t)))
    size = 0.5 * np.ptp(x) or 1.0
    window = smoothing_window(noise, dt, tau, size, derivative=1, degree=2, max_samples=tau / dt)
    h = min(max(0.5 * (window - 1) * dt, 1.01 * dt), 0.5 * tau)
    slope, deviation = np.empty(times.size), np.empty(times.size)
    lo = np.searchsorted(t, times - h, side="left")
    hi = np.searchsorted(t, times + h, side="right")
    for k, (a, b) in enumerate(zip(lo, hi)):
        # at least three samples, nearest first, for a parabola
        a, b = min(a, max(0, b - 3)), max(b, min(t.size, a + 3))
        u = t[a:b] - times[k]
        design = np.stack([np.ones_like(u), u, u**2])
        weights = np.linalg.solve(design @ design.T, design)[1]  # slope = weights @ x
        slope[k] = weights @ x[a:b]
        deviation[k] = 0.0 if noise is None else math.sqrt(noise.variance(weights))
    return slope, deviation
