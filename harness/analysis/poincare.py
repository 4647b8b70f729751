"""Poincaré (stroboscopic) maps of a periodically forced record and what they say about the motion.

Sampled once per forcing period T = 2 pi / omega, a period-N response gives N
points, a quasi-periodic one points on a closed curve, a chaotic one a
fractal cloud (paper, section 2); measurement noise turns each point into a
cloud of the noise's spread. :func:`poincare_map` samples a record at the
stroboscopic instants (by interpolation, whatever the sampling step);
:func:`strobe_periods` samples it at P phases of every period, the state of
the motion over that period; :func:`read_map` reads such a sequence:

- ``period-N``: every return after N periods lands in the same cloud, N
  distinct clouds, within what the noise (no return beyond its Gaussian
  extreme, their sum of squares within its chi-square bound, no cloud
  creeping along its returns) and the interpolation error allow
  (:func:`period_test`), and the noise small enough for departures of a
  quarter of the motion's amplitude to show (:func:`resolution`);
- ``quasi-periodic``: not periodic, deterministic (:func:`phaseplane.analysis.chaos.determinism`)
  and regular (0-1 test K ~ 0): the points fill a closed curve;
- ``chaotic``: not periodic, deterministic and sensitive (0-1 test K ~ 1);
- ``undetermined``, with the reason: too few periods, still settling, noise
  too large, a period above ``max_period``, or an inconclusive 0-1 test.

The thresholds are statistical (a false alarm of 1e-6 for noise alone) or
physical (RESOLUTION, RTOL), not fitted to particular records.
"""

import numpy as np
from scipy.special import ndtri
from scipy.stats import chi2, spearmanr

from .. import _validate
from ..defaults import MAX_PERIOD
from .chaos import _determinism, _random_c, _zero_one_test
from .artefacts import spans_gap
from .sampling import _interpolate

# Tolerance of exact data, relative to a column's largest |value| and
# absolute: a return closer than this is the same point. Far above the exact
# solver's rounding (~1e-12); what a transient leaves below it is settled.
RTOL, ATOL = 1e-5, 1e-12
# Probability that noise alone fails a test of a truly periodic sequence: the
# threshold of each sum-of-squares test and, shared over all the returns, of
# the largest one.
FALSE_ALARM = 1e-6
# An estimated noise variance may be off by its standard error: the sums of squares of the period test may
# exceed their thresholds by this many of them.
NOISE_ERROR_SIGMAS = 5.0
# Map points the 0-1 test and the determinism test need (Gottwald and
# Melbourne advise about a thousand for a firm answer).
MIN_POINTS_CHAOS = 100
# Nearest-neighbour prediction error relative to that of random neighbours:
# below this the sequence follows a deterministic rule (noise alone gives ~1,
# and above 0.75 in 99 % of 100-point samples).
DETERMINISM_MAX = 0.6
# 0-1 test: K at most REGULAR_MAX reads regular, at least CHAOTIC_MIN chaotic.
REGULAR_MAX, CHAOTIC_MIN = 0.3, 0.7
# Rank correlation of the return distance with time below which the sequence
# is still settling (a decaying approach to an orbit: ~ -1).
SETTLING_CORRELATION = -0.7
# A periodic reading with noise must resolve departures between periods of
# this share of the motion's amplitude (else: noise too large).
RESOLUTION = 0.25
# Periods tried beyond max_period, as a multiple of it, to tell a long period from no period.
LONGEST_PERIOD_FACTOR = 4
# Principal components kept for the tests (a low-dimensional map).
MAX_COMPONENTS = 3
# A component is signal when its variance is this many times what the noise and the error bounds make.
SIGNAL_TO_NOISE = 4.0


def poincare_map(t, x, y, omega, t_transient=0.0, phases=(0.0,), t0=0.0):
    """Stroboscopic samples of (x, y) once per forcing period, at one or more phases.

    The instants are t_n = t0 + (2*pi*n + phase) / omega for integer n, kept
    when t_n >= t_transient and t_n lies inside the record. The values are
    interpolated linearly between samples (:func:`phaseplane.analysis.sampling.interpolate`):
    no overshoot at the kinks of stick-slip or freeplay motion, error <=
    dt**2/8 * max|x''| on smooth stretches; none at all when the record has
    samples at the t_n.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing (any step, uneven allowed).
    x, y : array_like, shape (N,)
        The two signals of the map, e.g. (alpha [rad], alpha_dot [rad/s]).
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
    omega, t0, t_transient = _strobe_clock(omega, t0, t_transient)
    phases = _validate.signal(np.atleast_1d(phases), "phases", 1)
    times = _instants(t, omega, t0, t_transient, phases)
    return np.stack([np.interp(times, t, x), np.interp(times, t, y)], axis=-1)


def _strobe_clock(omega, t0, t_transient):
    """(omega, t0, t_transient) checked: rad/s > 0, s finite, s finite."""
    return (_validate.positive(omega, "omega"), _validate.finite(t0, "t0"),
            _validate.finite(t_transient, "t_transient"))


def _instants(t, omega, t0, t_transient, phases):
    """Instants t0 + (2 pi n + phase)/omega, shape (phases, periods), of the periods wholly inside the record."""
    start = max(t_transient, t[0])
    # counted from the period nearest the record's start, so that a clock far
    # from zero loses no digits
    n_ref = np.floor((start - t0) * omega / (2 * np.pi))
    base = t0 + 2 * np.pi * n_ref / omega
    first = np.ceil(np.max(((start - base) * omega - phases) / (2 * np.pi)) - _validate.PERIOD_SLACK)
    last = np.floor(np.min(((t[-1] - base) * omega - phases) / (2 * np.pi)) + _validate.PERIOD_SLACK)
    if last < first:
        raise ValueError(
            f"no forcing period with all phases between t = {start:g} s and t = {t[-1]:g} s"
        )
    n = np.arange(first, last + 1)
    # an instant the slack puts a rounding error outside the record gets the
    # end value: interpolation holds the end samples
    return base + (2 * np.pi * n[None, :] + phases[:, None]) / omega


def strobe_periods(t, x, omega, t0=0.0, t_transient=0.0, per_period=16, noise=None, omega_stderr=0.0, gaps=()):
    """x at ``per_period`` equally spaced phases of every whole forcing period: the map's state vectors.

    Row n holds x at t0 + (n + j/P) T, j = 0..P-1, T = 2 pi/omega: the motion
    over period n, a delay embedding of the stroboscopic map. A period-N
    response repeats its rows every N periods, whatever its phase. A period
    that overlaps a gap of the record has no row (:func:`period_numbers`
    tells which periods the rows are).

    Parameters
    ----------
    t, x : array_like, shape (N,)
        The record (any sampling, uneven allowed).
    omega : float
        Forcing angular frequency, rad/s.
    t0 : float
        A time of forcing phase zero, s.
    t_transient : float
        No period starting before this time, s.
    per_period : int
        P, phases per period.
    noise : NoiseModel, optional
        The noise of x (:func:`phaseplane.analysis.noise_model.estimate_noise`); default: exact.
    omega_stderr : float
        Standard error of omega (an estimated forcing frequency), rad/s:
        the instants far from the record's middle, where the phase reference
        is fitted, carry its drift, which goes into ``error``.
    gaps : sequence of Gap
        Where the record has no data (:func:`phaseplane.analysis.artefacts.find_gaps`).

    Returns
    -------
    times : ndarray, shape (M, P)
        The instants, s.
    values : ndarray, shape (M, P)
        x there.
    noise : ndarray, shape (M, P)
        Standard deviation of each value's Gaussian noise.
    error : ndarray, shape (M, P)
        Bound of each value's deterministic error (interpolation, the
        noise's bounded part, and the strobe's drift by 3 standard errors
        of omega).
    """
    t, x = _validate.record(t, x=x)
    omega, t0, t_transient = _strobe_clock(omega, t0, t_transient)
    per_period = _validate.count(per_period, "per_period")
    omega_stderr = _validate.nonnegative(omega_stderr, "omega_stderr")
    return _strobe_periods(t, x, omega, t0, t_transient, per_period, noise, omega_stderr, gaps)


def _strobe_periods(t, x, omega, t0, t_transient, per_period, noise, omega_stderr, gaps):
    """:func:`strobe_periods` of checked values."""
    times = _instants(t, omega, t0, t_transient, np.arange(per_period) * 2 * np.pi / per_period).T
    if gaps:
        times = times[~spans_gap(gaps, times[:, 0], times[:, -1] + 2 * np.pi / omega / per_period)]
        if not times.size:
            raise ValueError("no whole forcing period of the record is free of gaps")
    values, deviation, error = _interpolate(t, x, times, noise)
    if omega_stderr > 0:
        slope = np.interp(times, 0.5 * (t[1:] + t[:-1]), np.diff(x) / np.diff(t))
        # the phase reference is fitted over the record: the drift grows from its middle
        centre = 0.5 * (t[0] + t[-1])
        error = error + np.abs(slope) * np.abs(times - centre) * 3.0 * omega_stderr / omega
    return times, values, deviation, error


def period_numbers(times, omega):
    """The forcing periods (counted from the first row) of the rows of :func:`strobe_periods`' ``times``."""
    return np.rint((times[:, 0] - times[0, 0]) * omega / (2 * np.pi)).astype(int)


def _per_axis(value, name, dims=2):
    """Array of shape (dims,) from a scalar or a sequence of dims, each finite and >= 0."""
    v = np.asarray(value, dtype=float)
    _validate.require(v.shape in ((), (dims,)) and np.all(np.isfinite(v) & (v >= 0)), name,
                      f"a number or {dims} numbers, finite and >= 0", value)
    return np.broadcast_to(v, (dims,))


def distinct_points(points, tol):
    """Cluster map points by single linkage: centres and member counts.

    Two points are neighbours when they differ by at most tol[j] along each
    axis j (a box, i.e. Chebyshev distance after dividing each axis by its
    tolerance, so axes in different units -- rad and rad/s -- are each judged on
    their own scale). Clusters are the connected groups of neighbours: a noisy
    cloud stays one cluster however many points it has, a closed curve sampled
    more densely than the tolerance is one cluster too, and the result does
    not depend on the order of the points. The cost grows as N**2, fine for
    maps of a few thousand points.

    Parameters
    ----------
    points : array_like, shape (N, D)
        Map points, e.g. one phase of :func:`poincare_map` (D = 2).
    tol : float or array_like, shape (D,)
        Neighbour tolerance per axis, in the axes' units; a scalar applies to
        all. 0 means exact equality.

    Returns
    -------
    centres : ndarray, shape (C, D)
        Mean of each cluster, clusters ordered by their first point in `points`.
    counts : ndarray of int, shape (C,)
        Number of points in each cluster.
    """
    p = _validate.points(points, dims=None)
    return _distinct_points(p, _per_axis(tol, "tol", p.shape[1]))


def _distinct_points(p, tol):
    """:func:`distinct_points` of checked values."""
    labels = np.arange(len(p))
    for i in range(len(p)):
        linked = np.unique(labels[np.all(np.abs(p - p[i]) <= tol, axis=1)])
        if linked.size > 1:
            labels[np.isin(labels, linked)] = linked[0]
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))  # cluster number in order of first appearance
    cluster = rank[inverse]
    counts = np.bincount(cluster)
    centres = np.column_stack([np.bincount(cluster, weights=p[:, j]) for j in range(p.shape[1])])
    return centres / counts[:, None], counts


def cloud_tolerance(points, noise=0.0, error=0.0, rtol=RTOL, atol=ATOL):
    """How far apart (per column) two points of one cloud may lie: noise, interpolation error, rounding.

    The Gaussian extreme (at FALSE_ALARM over all the elements) of the noise
    of a difference, plus twice the largest interpolation error, plus the
    rounding floor max(rtol * max|column|, atol).

    Parameters
    ----------
    points : array_like, shape (M, D)
    noise, error : float or array_like, shape (M, D)
        Noise standard deviation and error bound of each element.
    rtol, atol : float
        Rounding floor of exact data.

    Returns
    -------
    ndarray, shape (D,)
    """
    p = _validate.points(points, dims=None)
    return _cloud_tolerance(p, *_bounds(noise, error, p.shape), _validate.nonnegative(rtol, "rtol"),
                            _per_axis(atol, "atol", p.shape[1]))


def _bounds(noise, error, shape):
    """Noise standard deviations and error bounds broadcast to ``shape``, checked finite and >= 0."""
    noise = np.broadcast_to(np.asarray(noise, dtype=float), shape)
    error = np.broadcast_to(np.asarray(error, dtype=float), shape)
    if not (np.all(np.isfinite(noise)) and np.all(noise >= 0) and np.all(np.isfinite(error)) and np.all(error >= 0)):
        raise ValueError("noise and error must be finite and >= 0")
    return noise, error


def _cloud_tolerance(p, noise, error, rtol, atol):
    """:func:`cloud_tolerance` of checked arrays of one shape."""
    z = ndtri(1.0 - FALSE_ALARM / (2.0 * p.size))
    return (z * np.sqrt(2.0) * np.max(noise, axis=0) + 2.0 * np.max(error, axis=0)
            + np.maximum(rtol * np.max(np.abs(p), axis=0), atol))


def _return_threshold(pairs, chains, columns):
    """Threshold of the sum of squared normalised return differences, and its expectation.

    Along a chain of m returns the m - 1 differences of white noise are
    correlated (neighbours share a point): their normalised sum of squares
    has mean m - 1 and variance 3 m - 4. Summed over the chains (``chains``
    per column; a gap in the record breaks a chain) it is matched to a
    scaled chi-square g chi2(h) (Satterthwaite), g = var / (2 mean), h = 2
    mean**2 / var; the threshold is its FALSE_ALARM quantile.
    """
    mean = float(pairs)
    variance = max(3.0 * pairs - chains * columns, 1.0)
    g, h = variance / (2.0 * mean), 2.0 * mean**2 / variance
    return g * chi2.isf(FALSE_ALARM, h), mean


def _return_pairs(index, period):
    """Rows (i, j) with index[j] = index[i] + period, and the number of unbroken chains of such returns."""
    j = np.searchsorted(index, index + period)
    found = j < index.size
    found[found] = index[j[found]] == index[found] + period
    i, j = np.flatnonzero(found), j[found]
    follows = np.zeros(index.size, dtype=bool)
    follows[j] = True
    return i, j, int(np.count_nonzero(found & ~follows))


def _drifts(p, noise, error, floor, period, index, allowance=1.0):
    """Whether some cloud drifts along its returns: the regression slope of each chain of returns.

    A quasi-periodic orbit comes close to itself after some periods but
    its returns creep along the curve, each by the same small step; a
    transient creeps towards its orbit. Over a chain spanning m - 1 returns
    the creep adds up to (m - 1) slope, which is tested against its noise
    (standard deviation sigma (m - 1) / sqrt(sum (n - mean n)**2), n the
    return numbers) in a chi-square test over the chains and columns (at
    FALSE_ALARM), beyond what bounded interpolation errors can mimic (3
    max(error)) and what the rounding floor allows each return ((m - 1)
    floor). Chains of fewer than 3 returns are not tested. ``allowance``
    scales the threshold (an estimated noise level).
    """
    statistic, dof = 0.0, 0
    for k in range(period):
        rows = np.flatnonzero(index % period == k)
        if rows.size < 3:
            continue
        chain = p[rows]
        n = (index[rows] - index[rows].mean()) / period
        span = (index[rows[-1]] - index[rows[0]]) / period
        creep = np.abs(n @ (chain - chain.mean(axis=0))) / (n @ n) * span
        excess = np.maximum(creep - (3.0 * np.max(error[rows], axis=0) + span * floor), 0.0)
        sd = np.sqrt(np.mean(noise[rows] ** 2, axis=0) / (n @ n)) * span
        if np.any(excess[sd == 0] > 0):
            return True
        statistic += float(np.sum((excess[sd > 0] / sd[sd > 0]) ** 2))
        dof += int(np.sum(sd > 0))
    return dof > 0 and statistic > chi2.isf(FALSE_ALARM, dof) * allowance


def _distinct_clouds(p, noise, error, floor, group, mean):
    """Whether every two of the clouds differ beyond what their means' noise, errors and rounding allow.

    Two clouds of one orbit in the same state would make its period shorter:
    a period whose clouds are not all distinct is a shorter one that drifts
    (e.g. a transient spiralling in at about k turns a period, below the
    rounding floor of a single return).
    """
    period = len(mean)
    sd = np.stack([np.sqrt(np.sum(noise[group == k] ** 2, axis=0)) / np.sum(group == k) for k in range(period)])
    err = np.stack([error[group == k].mean(axis=0) for k in range(period)])
    z = ndtri(1.0 - FALSE_ALARM / (period * (period - 1) * p.shape[1]))
    for k in range(period):
        for j in range(k):
            allowed = z * np.sqrt(sd[k] ** 2 + sd[j] ** 2) + err[k] + err[j] + floor
            if np.all(np.abs(mean[k] - mean[j]) <= allowed):
                return False
    return True


def period_test(points, noise, error, period, rtol=RTOL, atol=ATOL, index=None, noise_error=0.0):
    """Whether a sequence returns to the same cloud every ``period`` rows, and its spread about the clouds.

    Every return is compared with the point it returns to, d_n = x[n +
    period] - x[n] (no cloud means fitted, so a transient or a drift cannot
    hide in them). The differences must pass (i) none beyond its
    Gaussian extreme for the number of differences (at FALSE_ALARM), after
    the deterministic allowance (the two points' error bounds and the
    rounding floor), (ii) where there is noise, a test of their sum of
    squares (at FALSE_ALARM, :func:`_return_threshold`), and (iii) no cloud
    drifts along its returns (:func:`_drifts`): (i) catches one stray
    point, (ii) a small regular departure in every return, e.g. the two
    clouds of a period-2 map closer together than the noise, (iii) the
    creep of a quasi-periodic orbit's near-returns or of a transient; and
    the clouds of a period above 1 must all be distinct (:func:`_distinct_clouds`).

    Parameters
    ----------
    points : ndarray, shape (M, D)
    noise, error : ndarray, shape (M, D)
        Noise standard deviation and error bound of each element.
    period : int
    rtol, atol : float
        Rounding floor of exact data, max(rtol * max|column|, atol).
    index : ndarray of int, shape (M,), optional
        The forcing period of each row, increasing (rows missing where the
        record has a gap: :func:`period_numbers`); default 0..M-1.
    noise_error : float
        Relative standard error of the noise variance (an estimated noise):
        the sums of squares may exceed their thresholds by NOISE_ERROR_SIGMAS
        times it.

    Returns
    -------
    passed : bool
    spread : ndarray, shape (D,)
        Per column, the standard deviation of the points about their cloud's
        mean (M - period degrees of freedom): an estimate of the noise when passed.
    """
    p = points
    index = np.arange(len(p)) if index is None else np.asarray(index)
    group = index % period
    if np.unique(group).size < period:
        return False, np.full(p.shape[1], np.nan)
    floor = np.maximum(rtol * np.max(np.abs(p), axis=0), atol)
    i, j, chains = _return_pairs(index, period)
    difference = p[j] - p[i]
    variance = noise[j] ** 2 + noise[i] ** 2
    excess = np.maximum(np.abs(difference) - (error[j] + error[i] + floor), 0.0)
    z = ndtri(1.0 - FALSE_ALARM / (2.0 * max(difference.size, 1)))
    noisy = variance > 0
    passed = i.size > 0 and np.all(excess[~noisy] == 0) and np.all(excess[noisy] <= z * np.sqrt(variance[noisy]))
    allowance = 1.0 + NOISE_ERROR_SIGMAS * noise_error
    if passed and np.any(noisy):
        threshold, _ = _return_threshold(np.sum(noisy), chains, p.shape[1])
        passed = np.sum(excess[noisy] ** 2 / variance[noisy]) <= threshold * allowance
    passed = passed and not _drifts(p, noise, error, floor, period, index, allowance)
    mean = np.stack([p[group == k].mean(axis=0) for k in range(period)])
    if passed and period > 1:
        passed = _distinct_clouds(p, noise, error, floor, group, mean)
    spread = np.sqrt(np.sum((p - mean[group]) ** 2, axis=0) / max(len(p) - period, 1))
    return bool(passed), spread


def find_period(points, noise, error, longest, rtol=RTOL, atol=ATOL, index=None, noise_error=0.0):
    """The smallest period <= ``longest`` (and <= M/2) that :func:`period_test` passes, or None."""
    for period in range(1, min(len(points) // 2, longest) + 1):
        if period_test(points, noise, error, period, rtol, atol, index, noise_error)[0]:
            return period
    return None


def settling(p, scale):
    """The most negative rank correlation with time of two distances that a settling sequence shrinks.

    (i) From each row to its nearest return 1..16 rows on (an approach to a
    periodic orbit), and (ii) from each row to the centroid of the last
    half (a spiral into a point or onto a curve). A stationary
    sequence, periodic, quasi-periodic or chaotic, gives ~0 for both.
    """
    n = len(p)
    horizon = min(16, n // 2)
    if n < 8:
        return 0.0
    returns = np.min([np.max(np.abs(p[q : n - horizon + q] - p[: n - horizon]) / scale, axis=1)
                      for q in range(1, horizon + 1)], axis=0)
    centre = np.sqrt(np.mean(((p - p[n // 2 :].mean(axis=0)) / scale) ** 2, axis=1))
    trends = [spearmanr(np.arange(d.size), d)[0] for d in (returns, centre) if np.ptp(d) > 0]
    return float(min(trends, default=0.0))


def _components(p, noise, error):
    """Scores on the principal components above the noise (at most MAX_COMPONENTS), their noise variances, and
    their variances against what the noise and the bounded errors make (an error within +-b: up to b**2 / 3)."""
    centred = p - p.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    noise_var = np.array([np.mean(noise**2 @ (v**2)) for v in vt[:MAX_COMPONENTS]])
    spread_var = noise_var + np.array([np.mean(error**2 @ (v**2)) / 3.0 for v in vt[:MAX_COMPONENTS]])
    variance = s[:MAX_COMPONENTS] ** 2 / len(p)
    keep = max(1, int(np.sum(variance > SIGNAL_TO_NOISE * spread_var)))
    return centred @ vt[:keep].T, noise_var[:keep], variance[:keep] / np.maximum(spread_var[:keep], 1e-300)


def resolution(noise, period, index=None, noise_error=0.0, error=None):
    """RMS departure between returns that the tests of :func:`period_test` just detect.

    A departure of RMS delta in every return difference raises the expected
    normalised sum of squares by delta**2 / (2 sigma**2) per difference: the
    test sees it when that reaches its threshold (with its allowance for an
    estimated noise). A departure within the deterministic allowance of
    each return (the two points' error bounds: interpolation, quantisation)
    does not show at all: the RMS of those allowances adds to it.
    """
    noise = np.asarray(noise, dtype=float)
    index = np.arange(noise.shape[0]) if index is None else np.asarray(index)
    i, j, chains = _return_pairs(index, period)
    hidden = 0.0 if error is None or not i.size else float(np.sqrt(np.mean((error[i] + error[j]) ** 2)))
    threshold, mean = _return_threshold(max(i.size, 1) * noise.shape[1], chains, noise.shape[1])
    threshold *= 1.0 + NOISE_ERROR_SIGMAS * noise_error
    sigma = np.sqrt(np.mean(noise**2))
    return float(sigma * np.sqrt(2.0 * max(threshold / mean - 1.0, 0.0))) + hidden


def read_map(points, noise=0.0, error=0.0, max_period=MAX_PERIOD, rtol=RTOL, atol=ATOL, amplitude=None, index=None,
             noise_error=0.0):
    """What a stroboscopic sequence says: period-N, quasi-periodic, chaotic or undetermined (why).

    Parameters
    ----------
    points : array_like, shape (M, D)
        One row per forcing period in time order: map points (D = 2) or the
        state vectors of :func:`strobe_periods` (D = P phases).
    noise : float or array_like, shape (M, D)
        Standard deviation of the white noise on each element (0: exact data).
    error : float or array_like, shape (M, D)
        Bound of each element's deterministic error (interpolation).
    max_period : int
        Largest period N reported as ``period-N``.
    rtol, atol : float
        Relative (to the largest |value| of each column) and absolute
        tolerance of exact data: rounding of the solver and of the clock.
    amplitude : float, optional
        Size of the motion, in the points' unit (half its peak-to-peak over
        a period). A periodic reading then needs the test to resolve
        departures between periods of RESOLUTION times it, through the
        noise and the error bounds (:func:`resolution`); otherwise the
        reading is undetermined (noise too large).
    index : ndarray of int, shape (M,), optional
        The forcing period of each row (:func:`period_numbers`: rows are
        missing where the record has a gap); default 0..M-1.
    noise_error : float
        Relative standard error of the noise variance, when it was
        estimated (:attr:`phaseplane.analysis.noise_model.NoiseModel.variance_error`).

    Returns
    -------
    dict
        ``classification`` ("period-N", "quasi-periodic", "chaotic" or
        "undetermined"); ``period`` (N or None); ``reason`` (why a reading
        is undetermined, "<cause>: <details>" with the cause one of "too
        few periods", "still settling", "noise too large", "period above
        max_period", "0-1 test inconclusive"; else ""); ``distinct`` (N for period-N, else the
        number of separate clouds at the noise's tolerance: 1 for a closed
        curve sampled densely); ``spread`` (per column, the standard
        deviation about the N clouds for period-N, else None);
        ``chaos_01`` (K of the 0-1 test with the noise's share removed, when
        it was run: a non-periodic sequence of at least MIN_POINTS_CHAOS
        points; else None); ``determinism`` (nearest-neighbour prediction
        error over that of random neighbours, when run; else None).
    """
    p = _validate.points(points, dims=None)
    noise, error = _bounds(noise, error, p.shape)
    max_period = _validate.count(max_period, "max_period")
    rtol = _validate.nonnegative(rtol, "rtol")
    atol = _per_axis(atol, "atol", p.shape[1])
    amplitude = None if amplitude is None else _validate.nonnegative(amplitude, "amplitude")
    index = None if index is None else np.asarray(index)
    return _read_map(p, noise, error, max_period, rtol, atol, amplitude, index,
                     _validate.nonnegative(noise_error, "noise_error"))


def _read_map(p, noise, error, max_period, rtol, atol, amplitude, index, noise_error):
    """:func:`read_map` of checked arrays: a periodic reading if one holds, else what the aperiodic tests say."""
    tolerance = _cloud_tolerance(p, noise, error, rtol, atol)
    result = {"classification": "undetermined", "period": None, "reason": "",
              "distinct": len(_distinct_points(p, tolerance)[1]), "spread": None, "chaos_01": None,
              "determinism": None}
    n = len(p)
    if n < 2:
        return _undetermined(result, "too few periods", f"{n} forcing period after the transient, a period needs 2")
    # beyond max_period only to say so (up to LONGEST_PERIOD_FACTOR times it)
    longest = min(n // 2, LONGEST_PERIOD_FACTOR * max_period)
    period = find_period(p, noise, error, longest, rtol, atol, index, noise_error)
    hidden = ""
    if period is not None:
        smallest = 0.0 if amplitude is None else resolution(noise, period, index, noise_error, error)
        # beyond max_period only N separate clouds tell a long period from a
        # quasi-periodic orbit's near-return (whose clouds line a curve)
        separate = period <= max_period or result["distinct"] == period
        if smallest <= RESOLUTION * (amplitude or 0.0) and separate:
            if period > max_period:
                return _undetermined(result, "period above max_period",
                                     f"periodic with period {period} > {max_period}")
            return result | {"classification": f"period-{period}", "period": period, "distinct": period,
                             "spread": period_test(p, noise, error, period, rtol, atol, index, noise_error)[1]}
        # a return within a noise this large proves little: read on as if not periodic
        if separate:
            share = f" ({100 * smallest / amplitude:.0f} % of the amplitude)" if amplitude else ""
            hidden = (f"consistent with period-{period}, but the noise (and the record's resolution) hides any "
                      f"departure between periods below {smallest:.3g}{share}")
    return _aperiodic_reading(result, p, noise, error, tolerance, longest, hidden)


def _undetermined(result, why, detail, hidden=""):
    """``result`` undetermined, its reason "<why>: <detail>[; <hidden>]"."""
    return result | {"reason": f"{why}: {detail}" + (f"; {hidden}" if hidden else "")}


def _aperiodic_reading(result, p, noise, error, tolerance, longest, hidden):
    """The reading of a sequence no period was read in: still settling, noise too large (``hidden``: a
    period the noise hides), too few periods, or what the determinism and 0-1 tests say."""
    trend = settling(p, tolerance)
    if trend < SETTLING_CORRELATION:
        return _undetermined(result, "still settling", "the map points keep approaching an orbit at the end of the "
                             f"record (rank correlation of their distances with time {trend:.2f})", hidden)
    if hidden:  # every return within what the record resolves: no evidence of chaos or of a quasi-period either
        return result | {"reason": f"noise too large: {hidden}"}
    n = len(p)
    if n < MIN_POINTS_CHAOS:
        return _undetermined(result, "too few periods", f"not periodic (periods up to {longest} tried), and {n} "
                             "periods after the transient are too few to tell quasi-periodic from chaotic (the 0-1 "
                             f"test needs {MIN_POINTS_CHAOS})")
    scores, noise_var, signal_to_noise = _components(p, noise, error)
    if signal_to_noise[0] <= SIGNAL_TO_NOISE:
        return _undetermined(result, "noise too large", "not periodic, and the map's spread is within the noise (and "
                             "the record's resolution)")
    rho = _determinism(scores)
    K = _zero_one_test(scores[:, 0], _random_c(), float(noise_var[0]))
    result |= {"chaos_01": K, "determinism": rho}
    if rho > DETERMINISM_MAX:
        return _undetermined(result, "noise too large", f"not periodic, and no deterministic rule shows above the "
                             f"noise (prediction error ratio {rho:.2f} > {DETERMINISM_MAX}; or the forcing is not "
                             "periodic)")
    if K >= CHAOTIC_MIN:
        return result | {"classification": "chaotic"}
    if K <= REGULAR_MAX:
        return result | {"classification": "quasi-periodic"}
    return _undetermined(result, "0-1 test inconclusive", f"not periodic and deterministic, but K = {K:.2f}")


def classify_map(points, noise_sigma=None, max_period=MAX_PERIOD, rtol=RTOL, atol=ATOL):
    """:func:`read_map` of map points whose every coordinate carries noise of ``noise_sigma`` per axis.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Map points of one phase in time order (``poincare_map(...)[i]``), N >= 2.
    noise_sigma : float or array_like, shape (2,), optional
        Standard deviation of the measurement noise on each axis, in the axes'
        units (scalar: both axes). E.g. (sigma, 0) for (alpha, alpha_dot) with
        noise on alpha only. Note that a velocity differentiated from a noisy
        angle carries far more noise than the angle.
    max_period, rtol, atol
        As for :func:`read_map`.

    Returns
    -------
    dict
        :func:`read_map`'s reading, with ``tolerance``: the per-axis
        tolerance of two points of one cloud (Gaussian extreme of the noise
        of their difference, plus the rounding floor), shape (2,).
    """
    p = _validate.points(points, min_points=2)
    sigma = _per_axis(0.0 if noise_sigma is None else noise_sigma, "noise_sigma")
    max_period = _validate.count(max_period, "max_period")
    rtol = _validate.nonnegative(rtol, "rtol")
    atol = _per_axis(atol, "atol")
    noise, error = np.broadcast_to(sigma, p.shape), np.zeros(p.shape)
    reading = _read_map(p, noise, error, max_period, rtol, atol, None, None, 0.0)
    return reading | {"tolerance": _cloud_tolerance(p, noise, error, rtol, atol)}
