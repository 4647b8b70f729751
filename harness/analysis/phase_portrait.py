"""Phase portrait (alpha, alpha_dot) of a recorded or simulated motion."""

import numpy as np

from .. import _validate


def phase_portrait(t, alpha, alpha_dot=None):
    """Phase-plane coordinates of a motion: angle and angular velocity.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing; uneven spacing is allowed
        (e.g. event-located solver output). N >= 3.
    alpha : array_like, shape (N,)
        Angle of the wheel [rad].
    alpha_dot : array_like, shape (N,), optional
        Angular velocity [rad/s]. When omitted it is estimated from `alpha`
        with :func:`numpy.gradient` on the actual sample times (second-order
        central differences inside, first-order at the two ends).

    Returns
    -------
    alpha : ndarray, shape (N,)
        Angle [rad], as a float array (not copied if it already is one).
    alpha_dot : ndarray, shape (N,)
        Angular velocity [rad/s], given or estimated.

    Raises
    ------
    ValueError
        If the arrays differ in length, have fewer than 3 samples, contain
        NaN/inf, or `t` is not strictly increasing.

    Notes
    -----
    Differentiation amplifies measurement noise: white noise of standard
    deviation sigma on `alpha` sampled every dt gives roughly sigma/(sqrt(2) dt)
    on the estimated velocity. Pass a measured or simulated `alpha_dot` when
    one exists.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> a, ad = phase_portrait(t, 2.0 * t)
    >>> bool(np.allclose(ad, 2.0))
    True
    """
    if alpha_dot is None:
        t, alpha = _validate.record(t, alpha=alpha)
        return alpha, np.gradient(alpha, t)
    t, alpha, alpha_dot = _validate.record(t, alpha=alpha, alpha_dot=alpha_dot)
    return alpha, alpha_dot
