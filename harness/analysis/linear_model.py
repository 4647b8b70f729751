"""The linear model (variant 1) in the frequency domain: eq. (17) of the paper.

    G(j omega) = G0 / ((j omega/omega_0)^2 + 2 xi j omega/omega_0 + 1),
    G0 = 1/k,  omega_0 = sqrt(k/J),  xi = mu / (2 sqrt(J k)),

i.e. 1 / (k - J omega^2 + j mu omega): the steady response of
J a'' + mu a' + k a = M_w0 sin(omega t) is M_w0 |G| sin(omega t - lag),
lag = -arg G. Its Lissajous figure is the eq. (13) ellipse with these
amplitude and lag; freeplay and friction show as departures from it.
"""

import numpy as np


def linear_response(omega, J, mu, k):
    """Gain and phase lag of the linear transfer function G(j omega) of eq. (17).

    Parameters
    ----------
    omega : float or array_like
        Forcing angular frequency, rad/s, >= 0.
    J : float
        Moment of inertia, kg.m2, > 0.
    mu : float
        Viscous damping coefficient, N.m.s/rad, >= 0.
    k : float
        Stiffness, N.m/rad, >= 0.

    Returns
    -------
    gain : float or ndarray
        |G(j omega)|, rad/N.m (inf at an undamped resonance).
    lag : float or ndarray
        -arg G(j omega) in [0, pi], rad: the lag of alpha behind M_w.
    """
    omega = np.asarray(omega, dtype=float)
    h = (k - J * omega**2) + 1j * mu * omega
    with np.errstate(divide="ignore"):
        gain = 1.0 / np.abs(h)
    lag = np.angle(h)
    return (float(gain), float(lag)) if omega.ndim == 0 else (gain, lag)


def natural_frequency(J, k):
    """omega_0 = sqrt(k/J), rad/s."""
    return float(np.sqrt(k / J))


def damping_ratio(J, mu, k):
    """xi = mu / (2 sqrt(J k)), dimensionless."""
    return float(0.5 * mu / np.sqrt(J * k))
