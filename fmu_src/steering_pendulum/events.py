"""Locating events in time: the first zero of a smooth function after a point.

The event functions of the pendulum (velocity, distance to a freeplay edge,
static-friction margin) are sums of exponentials and sinusoids known in closed
form, so they are sampled on a grid finer than their fastest mode and each
bracket is bisected to the last floating-point digit. A pair of zeros between
two samples (the function dipping through zero and back) is caught by
bisecting the derivative for the dip's bottom.
"""

import math


def bisect(pred, lo, hi):
    """Smallest float ``t`` in ``(lo, hi]`` where ``pred`` holds, given
    ``pred(lo)`` false and ``pred(hi)`` true (to rounding)."""
    while True:
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            return hi
        if pred(mid):
            hi = mid
        else:
            lo = mid


def first_zero(f, t0, t1, sign, spacing, origin, strict=False):
    """First time in ``(t0, t1]`` where ``sign*g`` reaches zero or below
    (below only, if ``strict``).

    Parameters
    ----------
    f : callable
        ``f(t) -> (g, dg/dt)``.
    t0, t1 : float
        Search interval (s). ``sign*g(t0) > 0`` is assumed, not evaluated,
        so that an anchor sitting on a zero (a velocity that has just left
        zero) is not found again.
    sign : float
        +1 or -1.
    spacing : float
        Sampling interval (s), a fraction of the shortest period of ``g``;
        ``math.inf`` for a function with no oscillating mode.
    origin : float
        Time the sampling grid is anchored to, so that the samples, and hence
        the events found, do not depend on the communication steps.
    strict : bool
        Whether ``g == 0`` itself does not count as reached.

    Returns
    -------
    float or None
        The event time, or None if there is none in the interval.
    """
    def below(t):
        g = sign * f(t)[0]
        return g < 0.0 if strict else g <= 0.0

    a, slope_a = t0, sign * f(t0)[1]
    for b in _grid(t0, t1, spacing, origin):
        if below(b):
            return bisect(below, a, b)
        slope_b = sign * f(b)[1]
        if slope_a < 0.0 < slope_b:  # a dip inside: is its bottom below zero?
            bottom = bisect(lambda t: sign * f(t)[1] >= 0.0, a, b)
            if below(bottom):
                return bisect(below, a, bottom)
        a, slope_a = b, slope_b
    return None


def _grid(t0, t1, spacing, origin):
    """Grid points ``origin + i*spacing`` inside ``(t0, t1)``, then ``t1``."""
    if spacing < math.inf:
        i = math.floor((t0 - origin) / spacing) + 1
        t = origin + i * spacing
        while t < t1:
            if t > t0:
                yield t
            i += 1
            t = origin + i * spacing
    yield t1
