"""Chaos in a sequence: the Gottwald-Melbourne 0-1 test, with noise, and a determinism test.

G. A. Gottwald and I. Melbourne, "On the implementation of the 0-1 test for
chaos", SIAM J. Appl. Dyn. Syst. 8 (2009) 129-145 (correlation method, the
modified mean square displacement); "Testing for chaos in deterministic
systems with noise", Physica D 212 (2005) 100-110. Measurement noise
diffuses like chaos, so the test alone cannot tell them apart; as Kulp and
Smith (Phys. Rev. E 83, 2011) do for noisy series, it is paired with a test
that the sequence follows a deterministic rule (:func:`determinism`).
"""

import numpy as np

from .. import _validate

# Frequencies c the 0-1 test draws by default (their median K is the result).
N_C = 100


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


def zero_one_test(x, c=None, n_c=N_C, seed=0, noise_variance=0.0):
    """0-1 test for chaos: K ~ 0 for regular dynamics, K ~ 1 for chaotic.

    For each c, the translation variables p_c(n) + i q_c(n) = sum_{j<=n}
    x_j exp(i j c) are formed; their mean square displacement M_c(n), n = 1..N/10
    (averaged over the N - n available pairs), minus the oscillatory term
    mean(x)**2 (1 - cos(n c)) / (1 - cos c) (GM 2009's modified mean square
    displacement) and minus n * noise_variance, the expected displacement of
    the translation variables of white noise, gives D_c(n); K_c is the correlation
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
    noise_variance : float, default 0.0
        Variance of white measurement noise on x. Noise on a regular
        sequence adds a random walk of mean square displacement n *
        noise_variance to the translation variables, which alone would drive
        K towards 1; it is removed, so that a regular sequence with noise
        reads K ~ 0 while a chaotic one, whose own displacement grows
        linearly, still reads K ~ 1 (with noise up to about a third of the
        sequence's standard deviation, on a few hundred points).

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
    Measurement noise diffuses like chaos: without ``noise_variance``, noisy
    regular data drift towards K = 1. A series constant to
    rounding (the map of a period-1 orbit) has no dynamics to test; K = 0 is
    returned for it. Work and memory grow as n_c * N log N and 32 * n_c * N
    bytes (30 MB for N = 10^4).
    """
    x = _validate.signal(x, "x", 100)
    noise_variance = _validate.nonnegative(noise_variance, "noise_variance")
    if c is None:
        c = _random_c(_validate.count(n_c, "n_c"), seed)
    c = _validate.signal(np.atleast_1d(c), "c", 1)
    if np.any((c <= 0) | (c >= np.pi)):
        raise ValueError("every c must lie in (0, pi)")
    return _zero_one_test(x, c, noise_variance)


def _random_c(n_c=N_C, seed=0):
    """The default frequencies c of the 0-1 test: n_c drawn in (pi/5, 4 pi/5), away from resonances."""
    return np.random.default_rng(seed).uniform(np.pi / 5, 4 * np.pi / 5, n_c)


def _zero_one_test(x, c, noise_variance):
    """:func:`zero_one_test` of checked values (x at least 100 samples, every c in (0, pi))."""
    # no variation beyond rounding: D_c(n) has no variance and K_c would be 0/0
    if np.ptp(x) <= 8 * np.finfo(float).eps * np.max(np.abs(x)):
        return 0.0
    N = x.size
    n_cut = N // 10
    j = np.arange(1, N + 1)
    z = np.cumsum(x * np.exp(1j * np.outer(c, j)), axis=-1)
    n = np.arange(1, n_cut + 1)
    oscillation = np.mean(x) ** 2 * (1 - np.cos(np.outer(c, n))) / (1 - np.cos(c))[:, None]
    D = _mean_square_displacement(z, n_cut) - oscillation - noise_variance * n
    Dc = D - D.mean(axis=-1, keepdims=True)
    nc = n - n.mean()
    k_c = (Dc @ nc) / np.sqrt(np.sum(Dc**2, axis=-1) * np.sum(nc**2))
    return float(np.clip(np.median(k_c), 0.0, 1.0))


def _chebyshev_neighbours(points, k):
    """Indices of the k nearest other points of each point (Chebyshev distance), shape (N, k)."""
    distance = np.max(np.abs(points[:, None, :] - points[None, :, :]), axis=-1)
    np.fill_diagonal(distance, np.inf)
    return np.argsort(distance, axis=1)[:, :k]


def determinism(points, k=4, seed=0):
    """Whether a sequence follows a rule: nearest-neighbour prediction error over that of random neighbours.

    Each point's successor is predicted by the mean of the successors of its
    k nearest neighbours (a zeroth-order analogue predictor); the median
    Chebyshev error is divided by that of a prediction from k random other
    points. A deterministic map (periodic, quasi-periodic or chaotic) gives a
    ratio well below 1 -- its neighbours' successors stay close, the more so
    the denser the sample -- while white noise, or motion driven by anything
    but the state, gives ~1 (above 0.75 in 99 % of 100-point samples).
    Measurement noise raises the ratio towards 1 in proportion to its share
    of the spread.

    Parameters
    ----------
    points : array_like, shape (N, D)
        The sequence in time order (e.g. principal components of the map's
        state vectors), N >= k + 3.
    k : int, default 4
        Neighbours averaged.
    seed : int, default 0
        Seed of the random neighbours (reproducible).

    Returns
    -------
    float
        The ratio, >= 0.

    O(N**2 D) time and memory: fine for a few thousand points.
    """
    p = np.asarray(points, dtype=float)
    p = p[:, None] if p.ndim == 1 else p
    k = _validate.count(k, "k")
    if p.ndim != 2 or len(p) < k + 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"points must be a finite (N, D) array with N >= {k + 3}, got shape {p.shape}")
    return _determinism(p, k, seed)


def _determinism(p, k=4, seed=0):
    """:func:`determinism` of a checked (N, D) array, N >= k + 3."""
    current, successor = p[:-1], p[1:]
    neighbours = _chebyshev_neighbours(current, k)
    error = np.max(np.abs(successor - successor[neighbours].mean(axis=1)), axis=-1)
    rng = np.random.default_rng(seed)
    n = len(current)
    # k random others per point: an offset in 1..n-1 never picks the point itself
    others = (np.arange(n)[:, None] + rng.integers(1, n, size=(n, k))) % n
    null = np.max(np.abs(successor - successor[others].mean(axis=1)), axis=-1)
    scale = np.median(null)
    return float(np.median(error) / scale) if scale > 0 else 0.0
