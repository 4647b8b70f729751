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

from .. import _validate
from .poincare import cloud_tolerance, find_period


def settled_from(points, noise, error, max_period=16, rtol=1e-6, atol=1e-12):
    """Index of the first period of the settled part of a stroboscopic sequence.

    The reference is the end of the record: its last quarter, and at least
    two returns of the longest period tried. If it is periodic
    (:func:`phaseplane.analysis.poincare.find_period`), the settled part is
    the longest end of the record that is periodic too, the noise counted
    over all its points (bisection: a transient within the noise of one
    point but showing in the sum is still cut, and a period the reference
    alone is too short to resolve shows on the longer part). Otherwise a
    period is settled when it lies within the reference set's own spacing
    (its largest nearest-neighbour distance, and at least the noise's
    tolerance) of some point of the set, and the transient ends after the
    last period that does not.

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

    Returns
    -------
    int
        n0 in [0, M): periods n0.. are settled; 0 when the whole record is
        (or when it is too short to tell: M < 4).
    """
    p = np.asarray(points, dtype=float)
    max_period = _validate.count(max_period, "max_period")
    n = len(p)
    if n < 4:
        return 0
    size = min(max(n // 4, 2 * max_period), n // 2)
    ref = slice(n - size, n)
    def periodic_from(start):
        return find_period(p[start:], noise[start:], error[start:], max_period, rtol, atol) is not None

    if periodic_from(n - size):
        # smallest n0 whose end of the record is periodic (any period: more
        # points may show a period the reference alone could not resolve)
        low, high = 0, n - size
        while low < high:
            middle = (low + high) // 2
            if periodic_from(middle):
                high = middle
            else:
                low = middle + 1
        return low
    tol = cloud_tolerance(p, noise, error, rtol, atol)
    scale = np.where(tol > 0, tol, np.inf)
    nearest = np.full(n, np.inf)
    for j, point in enumerate(p[ref]):  # one reference point at a time: memory O(M D)
        distance = np.max(np.abs(p - point) / scale, axis=1)
        distance[n - size + j] = np.inf  # a reference point is not its own neighbour
        nearest = np.minimum(nearest, distance)
    threshold = max(1.0, float(nearest[ref].max()))
    outside = np.flatnonzero(nearest[: n - size] > threshold)
    return int(outside[-1] + 1) if outside.size else 0
