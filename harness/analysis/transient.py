"""Where a forced response settles: the end of its transient, found from the stroboscopic sequence.

A record from rest (or from any state) first drifts towards its attractor:
the state vectors of the periods (:func:`phaseplane.analysis.poincare.strobe_periods`)
move from far away into the set the record ends in. The end of the record,
its last quarter (and at least two returns of the longest period read), is
taken as that set; a period belongs to the transient when it lies farther
from every period of the set than the set's own points lie from each other
(their noise, for a periodic attractor; their spacing, for a curve or a
cloud). The transient ends after the last such period.

Whether the end itself has settled is for the reading to say
(:func:`phaseplane.analysis.poincare.read_map` reports a sequence that still
approaches its orbit).
"""

import numpy as np
from scipy.stats import f as f_dist

from .. import _validate
from ..defaults import MAX_PERIOD
from .poincare import (ATOL, FALSE_ALARM, RTOL, SETTLING_CORRELATION, _bounds, _cloud_tolerance, find_period,
                       settling)


# Significance at which the earlier half of a long cut must depart more than
# its later half (a transient dies away; a stationary motion does not).
DECAY_SIGNIFICANCE = 1e-3
# Returns to each cloud a cut must leave for the period it finds.
MIN_RETURNS = 4


def _first(passes, low, high):
    """Smallest n in [low, high] with passes(n), for passes monotone in n and passes(high) true (bisection)."""
    while low < high:
        middle = (low + high) // 2
        if passes(middle):
            high = middle
        else:
            low = middle + 1
    return low


def _near_the_end(p, noise, error, rtol, atol):
    """First index after the last period farther from every point of the record's last half than the
    half's own points lie from each other (and than the noise's tolerance)."""
    n = len(p)
    reference = slice(n // 2, n)
    scale = _cloud_tolerance(p, noise, error, rtol, atol)
    nearest = np.full(n, np.inf)
    for j, point in enumerate(p[reference]):  # one reference point at a time: memory O(M D)
        distance = np.max(np.abs(p - point) / scale, axis=1)
        distance[n // 2 + j] = np.inf  # a reference point is not its own neighbour
        nearest = np.minimum(nearest, distance)
    threshold = max(1.0, float(nearest[reference].max()))
    outside = np.flatnonzero(nearest[: n // 2] > threshold)
    return int(outside[-1] + 1) if outside.size else 0


def _departs(p, noise, error, floor, first, start, period, index):
    """Whether periods first..start-1 are a transient before the periodic clouds of periods start..

    Departures from the clouds are counted beyond the deterministic allowance
    (error bounds and rounding floor), as in :func:`phaseplane.analysis.poincare.period_test`.
    Exact data (no noise) depart by any excess; with noise, the mean square excess per period (in units of the
    noise) of the two parts is compared by an F test (at FALSE_ALARM), and
    over a cut of 8 periods or more its earlier half must depart more than
    its later half (at DECAY_SIGNIFICANCE): a transient dies away, while a
    stationary motion whose tail merely passes a period test (its spread
    hidden in the noise over a few periods) departs all along.
    """
    group = index % period
    steady = np.arange(len(p)) >= start
    mean = np.stack([p[steady & (group == k)].mean(axis=0) for k in range(period)])
    allowance = np.stack([error[steady & (group == k)].mean(axis=0) for k in range(period)])[group] + error + floor
    excess = np.maximum(np.abs(p - mean[group]) - allowance, 0.0)[first:start]
    if not np.any(noise > 0):
        return bool(np.any(excess > 0))
    q = excess**2 / np.maximum(noise[first:start], np.min(noise[noise > 0])) ** 2
    steady_q = np.maximum(np.abs(p - mean[group]) - allowance, 0.0)[start:] ** 2 / np.maximum(
        noise[start:], np.min(noise[noise > 0])) ** 2
    dof_steady = steady_q.size - period * p.shape[1]
    if dof_steady < 1:
        return True
    ratio = np.mean(q) / max(np.sum(steady_q) / dof_steady, 1e-300)
    if f_dist.sf(ratio, q.size, dof_steady) >= FALSE_ALARM:
        return False
    # and a transient dies away: over a long cut its earlier half departs more
    half = len(q) // 2
    if half < 4:
        return True
    early, late = np.mean(q[:half]), np.mean(q[half:])
    return bool(late == 0 or f_dist.sf(early / late, q[:half].size, q[half:].size) < DECAY_SIGNIFICANCE)


def settled_from(points, noise, error, max_period=MAX_PERIOD, rtol=RTOL, atol=ATOL, index=None, noise_error=0.0):
    """Index of the first period of the settled part of a stroboscopic sequence.

    First, a period belongs to the transient when it lies farther from every
    period of the record's last half than the half's own points lie from
    each other (their noise, for a periodic attractor; their spacing, for a
    curve or a cloud): the transient ends after the last such period. Then,
    if the end of the record is periodic (its last half, or else its last
    quarter, at least 4 periods: :func:`phaseplane.analysis.poincare.find_period`),
    the longest periodic end is found by bisection, the noise counted over
    all its points, so that a transient within the noise of one point but
    showing in the sum is cut too, and a period the reference alone is too
    short to resolve shows on the longer part. That cut stands only if the
    periods it removes depart from the periodic clouds more than the rest
    do (:func:`_departs`): a stationary motion is not cut down to a tail
    that happens to pass. A multiple kN of the period also passes, a few
    periods earlier when the transient spirals in at about k turns a
    period, or a ringing transient returns in phase after kN periods: a
    shorter period holding over at least half of that settled part is preferred.

    Parameters
    ----------
    points : ndarray, shape (M, D)
        One state vector per forcing period, in time order.
    noise, error : ndarray, shape (M, D)
        Noise standard deviation and interpolation error bound of each element.
    max_period : int
        Longest period tried.
    rtol, atol : float
        Rounding floor of exact data.
    index : ndarray of int, shape (M,), optional
        The forcing period of each row (rows are missing where the record
        has a gap: :func:`phaseplane.analysis.poincare.period_numbers`);
        default 0..M-1.
    noise_error : float
        Relative standard error of an estimated noise variance (for the period tests).

    Returns
    -------
    int
        n0 in [0, M): rows n0.. are settled; 0 when the whole record is
        (or when it is too short to tell: M < 4).
    """
    p = _validate.points(points, dims=None)
    noise, error = _bounds(noise, error, p.shape)
    max_period = _validate.count(max_period, "max_period")
    index = np.arange(len(p)) if index is None else np.asarray(index)
    return _settled_from(p, noise, error, max_period, rtol, atol, index, noise_error)


def _settled_from(p, noise, error, max_period, rtol, atol, index, noise_error):
    """:func:`settled_from` of checked values."""
    n = len(p)
    if n < 4:
        return 0

    def period_from(start, longest=max_period):
        return find_period(p[start:], noise[start:], error[start:], longest, rtol, atol, index[start:], noise_error)

    first = _near_the_end(p, noise, error, rtol, atol)
    ends = [n - size for size in (n // 2, n // 4) if size >= 4 and n - size >= first]
    end = next((start for start in ends if period_from(start) is not None), None)
    if end is None:
        # a sequence still drifting at its end has no settled part to find: the reading says so
        drifting = settling(p[n // 2 :], _cloud_tolerance(p, noise, error, rtol, atol)) < SETTLING_CORRELATION
        return 0 if drifting else first
    start = _first(lambda k: period_from(k) is not None, first, end)
    period = period_from(start)
    for shorter in range(1, period):
        # a shorter period holding over at least half of what the longer one keeps is the period
        latest = start + (n - start) // 2
        if period_from(latest, shorter) == shorter:
            start, period = _first(lambda k: period_from(k, shorter) == shorter, start, latest), shorter
            break
    if start == first:
        return first
    # a period-N claim on what the cut leaves needs MIN_RETURNS returns to each cloud (a
    # quasi-periodic orbit's near-return holds over a few), and what it cuts must be a transient
    floor = np.maximum(rtol * np.max(np.abs(p), axis=0), atol)
    if n - start < (MIN_RETURNS + 1) * period or not _departs(p, noise, error, floor, first, start, period, index):
        return first
    return start
