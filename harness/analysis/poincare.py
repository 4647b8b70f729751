"""Poincaré (stroboscopic) maps of a sinusoidally forced record and their classification.

A period-1 response gives one map point, a period-p response p points, a
quasi-periodic or chaotic one a curve or a cloud (paper, section 2); measurement
noise turns each point into a cloud of the noise's spread.
"""

import numpy as np

from .. import _validate

# Tolerance on the difference of two noisy map points, in standard deviations of
# that difference (sqrt(2)*sigma for independent noise of sigma on each point).
# At 6 a pure-noise period-1 map of 10^4 points is misread with probability
# ~4e-5 (two-sided Gaussian tail 2e-9 per comparison and axis).
K_SIGMA = 6.0


def poincare_map(t, x, y, omega, t_transient=0.0, phases=(0.0,), t0=0.0):
    """Stroboscopic samples of (x, y) once per forcing period, at one or more phases.

    The instants are t_n = t0 + (2*pi*n + phase) / omega for integer n, kept
    when t_n >= t_transient and t_n lies inside the record. The values are
    interpolated linearly between samples: no overshoot at the kinks of
    stick-slip or freeplay motion, error <= dt**2/8 * max|x''| on smooth
    stretches; none at all when the record has samples at the t_n.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing.
    x, y : array_like, shape (N,)
        The two signals of the map, e.g. (M_w [N m], alpha [rad]) or
        (alpha [rad], alpha_dot [rad/s]).
    omega : float
        Forcing angular frequency [rad/s].
    t_transient : float, default 0.0
        No instant before this time [s].
    phases : sequence of float, default (0.0,)
        Forcing phases [rad] of the strobe within the period.
    t0 : float, default 0.0
        Time [s] of forcing phase zero (M_w = M_w0 sin(omega (t - t0))).

    Returns
    -------
    ndarray, shape (len(phases), M, 2)
        ``points[i, n] = (x, y)`` at the n-th kept instant of ``phases[i]``;
        the same periods n are kept for every phase (those where all the
        phases fall inside the record), so the array is rectangular.

    Raises
    ------
    ValueError
        On invalid input, or if no period has all its instants in the record.
    """
    t, x, y = _validate.record(t, x=x, y=y)
    omega = _validate.positive(omega, "omega")
    t_transient = _validate.finite(t_transient, "t_transient")
    t0 = _validate.finite(t0, "t0")
    phases = _validate.signal(np.atleast_1d(phases), "phases", 1)
    start = max(t_transient, t[0])
    first = np.ceil(np.max(((start - t0) * omega - phases) / (2 * np.pi)) - _validate.PERIOD_SLACK)
    last = np.floor(np.min(((t[-1] - t0) * omega - phases) / (2 * np.pi)) + _validate.PERIOD_SLACK)
    if last < first:
        raise ValueError(
            f"no forcing period with all phases between t = {start:g} s and t = {t[-1]:g} s"
        )
    n = np.arange(first, last + 1)
    # an instant the slack puts a rounding error outside the record gets the end
    # value: np.interp holds the end samples
    times = t0 + (2 * np.pi * n[None, :] + phases[:, None]) / omega
    return np.stack([np.interp(times, t, x), np.interp(times, t, y)], axis=-1)


def _per_axis(value, name):
    """Array of shape (2,) from a scalar or a pair, each finite and >= 0."""
    v = np.asarray(value, dtype=float)
    if v.shape not in ((), (2,)) or not np.all(np.isfinite(v) & (v >= 0)):
        raise ValueError(f"{name} must be a scalar or a pair, finite and >= 0, got {value!r}")
    return np.broadcast_to(v, (2,))


def distinct_points(points, tol):
    """Cluster map points by single linkage: centres and member counts.

    Two points are neighbours when they differ by at most tol[j] along each
    axis j (a box, i.e. Chebyshev distance after dividing each axis by its
    tolerance, so axes in different units -- N m and rad -- are each judged on
    their own scale). Clusters are the connected groups of neighbours: a noisy
    cloud stays one cluster however many points it has, and the result does
    not depend on the order of the points. The cost grows as N**2, fine for
    maps of a few thousand points.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Map points, e.g. one phase of :func:`poincare_map`.
    tol : float or array_like, shape (2,)
        Neighbour tolerance per axis, in the axes' units; a scalar applies to
        both. 0 means exact equality.

    Returns
    -------
    centres : ndarray, shape (C, 2)
        Mean of each cluster, clusters ordered by their first point in `points`.
    counts : ndarray of int, shape (C,)
        Number of points in each cluster.
    """
    p = _validate.points(points)
    tol = _per_axis(tol, "tol")
    labels = np.arange(len(p))
    for i in range(len(p)):
        linked = np.unique(labels[np.all(np.abs(p - p[i]) <= tol, axis=1)])
        if linked.size > 1:
            labels[np.isin(labels, linked)] = linked[0]
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))  # cluster number in order of first appearance
    cluster = rank[inverse]
    counts = np.bincount(cluster)
    centres = np.column_stack([np.bincount(cluster, weights=p[:, j]) for j in range(2)])
    return centres / counts[:, None], counts


def classify_map(points, noise_sigma=None, max_period=16, rtol=1e-6, atol=1e-12):
    """Period of a Poincaré map: the smallest p with points[n + p] ~ points[n] for all n.

    Two points match when they differ by at most the tolerance along each
    axis j,

        tol[j] = max(rtol * max|points[:, j]|, atol[j], K_SIGMA * sqrt(2) * noise_sigma[j]),

    K_SIGMA = 6: six standard deviations of the difference of two points that
    each carry independent noise of sigma. Periods p are tried up to
    min(max_period, N // 2), so each of the p points of the orbit is seen at
    least twice.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Map points of one phase in time order (``poincare_map(...)[i]``), N >= 2.
    noise_sigma : float or array_like, shape (2,), optional
        Standard deviation of the measurement noise on each axis, in the axes'
        units (scalar: both axes). E.g. (0, sigma) for (M_w, alpha) with noise
        on alpha only. Note that a velocity differentiated from a noisy angle
        carries far more noise than the angle.
    max_period : int, default 16
        Largest period tried.
    rtol : float, default 1e-6
        Relative tolerance for noise-free data (simulation accuracy).
    atol : float or array_like, shape (2,), default 1e-12
        Absolute tolerance per axis, in the axes' units: the floor for a
        coordinate that is zero up to rounding, where rtol alone would demand
        exact equality (M_w = M_w0 sin(2 pi n) at phase 0 is ~1e-16, not 0).

    Returns
    -------
    dict
        ``classification``: "period-1", "period-p" or "not periodic";
        ``period``: p or None; ``distinct``: number of clusters found by
        :func:`distinct_points` with the same tolerance; ``tolerance``: the
        per-axis tolerance, shape (2,); ``spread``: per-axis standard deviation
        of the points about their orbit point (p means of points n mod p,
        N - p degrees of freedom), an estimate of noise_sigma, or None when
        not periodic.
    """
    p = _validate.points(points, min_points=2)
    max_period = _validate.count(max_period, "max_period")
    rtol = _validate.nonnegative(rtol, "rtol")
    sigma = _per_axis(0.0 if noise_sigma is None else noise_sigma, "noise_sigma")
    tol = np.maximum.reduce(
        [rtol * np.max(np.abs(p), axis=0), _per_axis(atol, "atol"), K_SIGMA * np.sqrt(2.0) * sigma]
    )
    n = len(p)
    period = next(
        (q for q in range(1, min(max_period, n // 2) + 1) if np.all(np.abs(p[q:] - p[:-q]) <= tol)),
        None,
    )
    spread = None
    if period is not None:
        phase = np.arange(n) % period
        orbit = np.array([p[phase == k].mean(axis=0) for k in range(period)])
        spread = np.sqrt(np.sum((p - orbit[phase]) ** 2, axis=0) / (n - period))
    return {
        "classification": "not periodic" if period is None else f"period-{period}",
        "period": period,
        "distinct": len(distinct_points(p, tol)[1]),
        "tolerance": tol,
        "spread": spread,
    }
