"""Gottwald-Melbourne 0-1 test for chaos (correlation method).

G. A. Gottwald and I. Melbourne, "On the implementation of the 0-1 test for
chaos", SIAM J. Appl. Dyn. Syst. 8 (2009) 129-145.
"""

import numpy as np

from .. import _validate


def _mean_square_displacement(z, n_cut):
    """M(n) = mean_j |z[j+n] - z[j]|**2 for n = 1..n_cut, along the last axis.

    Uses |a - b|^2 = |a|^2 + |b|^2 - 2 Re(a conj(b)): the squares by cumulative
    sums, the cross term as an FFT autocorrelation (zero-padded, so not
    circular). O(N log N) instead of O(N n_cut).
    """
    N = z.shape[-1]
    lags = np.arange(1, n_cut + 1)
    zero = np.zeros(z.shape[:-1] + (1,))
    power = np.concatenate([zero, np.cumsum(np.abs(z) ** 2, axis=-1)], axis=-1)
    spectrum = np.fft.fft(z, 2 * N, axis=-1)
    # ifft(|Z|^2)[n] = sum_j z[j+n] conj(z[j])
    cross = np.fft.ifft(np.abs(spectrum) ** 2, axis=-1)[..., lags].real
    total = power[..., N, None] - power[..., lags] + power[..., N - lags] - 2.0 * cross
    return total / (N - lags)


def zero_one_test(x, c=None, n_c=100, seed=0):
    """0-1 test for chaos: K ~ 0 for regular dynamics, K ~ 1 for chaotic.

    For each c, the translation variables p_c(n) + i q_c(n) = sum_{j<=n}
    x_j exp(i j c) are formed; their mean square displacement M_c(n), n = 1..N/10
    (averaged over the N - n available pairs), minus the oscillatory term
    mean(x)**2 (1 - cos(n c)) / (1 - cos c), gives D_c(n); K_c is the correlation
    coefficient of D_c(n) with n. Bounded motion (regular) gives K_c ~ 0,
    diffusive growth (chaos) K_c ~ 1. K is the median of K_c over the c values,
    which discards the few c resonant with a frequency of the data.

    Parameters
    ----------
    x : array_like, shape (N,)
        Scalar observable, N >= 100 (1000 or more advised): one coordinate of
        the Poincaré-map samples (:func:`phaseplane.analysis.poincare.poincare_map`) or a
        time series subsampled so consecutive samples are not strongly
        correlated -- an oversampled continuous signal reads as regular.
    c : float or array_like, optional
        Frequencies c [rad per sample], each in (0, pi). Default: `n_c` values
        drawn uniformly in (pi/5, 4*pi/5), away from the resonances at 0 and pi,
        from ``numpy.random.default_rng(seed)`` -- so K is reproducible.
    n_c : int, default 100
        Number of random c values when `c` is None.
    seed : int, default 0
        Seed of the generator of the c values.

    Returns
    -------
    float
        K in [0, 1]. The median correlation can be slightly negative for
        regular data; it is clipped to 0, a negative value meaning nothing
        beyond "regular".

    Raises
    ------
    ValueError
        If x has fewer than 100 samples or non-finite values, or a c is outside (0, pi).

    Notes
    -----
    Measurement noise diffuses like chaos: noisy regular data drift towards
    K = 1, so the test cannot tell chaos from noise. A series constant to
    rounding (the map of a period-1 orbit) has no dynamics to test; K = 0 is
    returned for it. Work and memory grow as n_c * N log N and 32 * n_c * N
    bytes (30 MB for N = 10^4).
    """
    x = _validate.signal(x, "x", 100)
    if c is None:
        n_c = _validate.count(n_c, "n_c")
        c = np.random.default_rng(seed).uniform(np.pi / 5, 4 * np.pi / 5, n_c)
    c = _validate.signal(np.atleast_1d(c), "c", 1)
    if np.any((c <= 0) | (c >= np.pi)):
        raise ValueError("every c must lie in (0, pi)")
    # no variation beyond rounding: D_c(n) has no variance and K_c would be 0/0
    if np.ptp(x) <= 8 * np.finfo(float).eps * np.max(np.abs(x)):
        return 0.0
    N = x.size
    n_cut = N // 10
    j = np.arange(1, N + 1)
    z = np.cumsum(x * np.exp(1j * np.outer(c, j)), axis=-1)
    n = np.arange(1, n_cut + 1)
    oscillation = np.mean(x) ** 2 * (1 - np.cos(np.outer(c, n))) / (1 - np.cos(c))[:, None]
    D = _mean_square_displacement(z, n_cut) - oscillation
    Dc = D - D.mean(axis=-1, keepdims=True)
    nc = n - n.mean()
    k_c = (Dc @ nc) / np.sqrt(np.sum(Dc**2, axis=-1) * np.sum(nc**2))
    return float(np.clip(np.median(k_c), 0.0, 1.0))
