"""The noise of a measured signal: white, coloured (first-order autoregressive) or quantisation, told apart.

A measured record is x_i = s(t_i) + e_i: a motion s that is smooth between
samples (it changes over many of them) and an error e. What a reading or a
fit may conclude depends on the error's kind as much as on its size:

- ``white``: independent Gaussian errors of standard deviation sigma;
- ``ar1``: low-pass (coloured) noise, e_i = phi e_(i-1) + w_i with phi =
  exp(-dt / correlation_time): a sensor's first-order filter. Neighbouring
  samples share their error, so a record holds fewer independent samples
  (:meth:`NoiseModel.effective_size`) and its residuals must be whitened
  before they are summed as independent (:meth:`NoiseModel.whiten`);
- ``quantised``: the values lie on a lattice of step q (an encoder, a
  converter, a file written with few decimals): each error is bounded by
  q/2 and not Gaussian; its standard deviation is about q/sqrt(12), more if
  noise below the quantiser dithers it;
- ``none``: no noise shows above the motion's own course between samples
  (an exact record, e.g. a simulation); sigma is then the largest noise that
  could hide there, an upper bound.

:func:`estimate_noise` tells them apart from the record alone. Its statistic
is the variogram of fourth divided differences: at lag L (samples i, i + L,
..., i + 4L, any spacing) the difference, scaled to unit gain for white
noise, has the variance

    V(L) = sigma**2 g(rho(L dt)) + c L**8,

g(r) = (70 - 112 r + 56 r**2 - 16 r**3 + 2 r**4) / 70 the gain of the
difference for noise of correlation r between neighbours (1 for white
noise, ~ (4/7)(1 - r) for a slow one), and c L**8 the motion's own fourth
derivative (a difference-based estimator, as Hall, Kay and Titterington
1990, over lags). White noise is flat in L, AR(1) noise rises to its
plateau sigma**2 over lags of its correlation time, the motion rises as
L**8: the three are fitted, and a richer model is kept only where it fits
significantly better. Kinks of the motion (stick, impact) are left out as
outliers of the differences at each lag, and a difference spanning a gap in
the time stamps is not used. A quantised record is recognised from its
values (all differences whole multiples of one step): its fourth
differences are mostly zero, which no Gaussian noise gives.

Assumptions, stated: the error is stationary; the motion is smooth on the
scale of the noise's correlation time (a coloured noise as slow as the
motion cannot be told from it by any estimator of a single record); the
lattice of a quantised record is uniform.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls
from scipy.signal import lfilter

from .. import _validate
from .sampling import gap_steps

KINDS = ("white", "ar1", "quantised", "none")
# MAD of a Gaussian sample = 0.6745 sigma.
MAD_TO_SIGMA = 1.0 / 0.6745
# Differences beyond this many robust sigmas are kinks of the motion, not noise.
OUTLIER_SIGMAS = 5.0
# Lags (samples) of the variogram, as far as the record allows.
LAGS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)
# Differences per lag at most (a strided subset of a longer record: the cost stays bounded).
MAX_DIFFERENCES = 50_000
# Differences a lag needs to count.
MIN_DIFFERENCES = 20
# Relative scatter of a lag's variance: sampling (about sqrt(8 / n), the
# differences overlap) plus this share for the model's approximation.
MODEL_ERROR = 0.03
# A richer model is kept when it lowers the variogram's chi-square by this much (five sigmas of one parameter).
SIGNIFICANT = 25.0
# Noise's differences grow at most as lag**1, the motion's as lag**8: a rise steeper than lag**NOISE_SLOPE
# between two lags is the motion's.
NOISE_SLOPE = 1.5
# Correlation times (in samples) tried for AR(1) noise.
CORRELATION_GRID = np.geomspace(0.25, 256.0, 49)
# The least relative error of an AR(1) noise's variance: its differences overlap over the correlation time,
# so the lags' scatter is more than their count says (seen: 4-6 % on records of 10**5 samples).
AR_VARIANCE_ERROR = 2 * MODEL_ERROR
# A lattice: every nonzero difference a whole multiple of its step within this share of it.
LATTICE_TOLERANCE = 0.02
# ... for all but this share of them (outliers, a glitch).
LATTICE_EXCEPTIONS = 1e-3
# Level changes a lattice needs to be recognised.
MIN_LEVEL_CHANGES = 10


@dataclass(frozen=True)
class NoiseModel:
    """The noise of a sampled signal (see the module docstring for the kinds).

    Attributes
    ----------
    kind : str
        "white", "ar1", "quantised" or "none".
    sigma : float
        Standard deviation of the error, unit of the signal (quantised: of
        the quantisation error and the noise below it; none: an upper bound).
    correlation_time : float
        s, for ar1 (the error's autocorrelation is exp(-lag / correlation_time)); else 0.
    quantum : float
        Step of the lattice, unit of the signal, for quantised; else 0.
    sample_time : float
        The record's typical (median) step, s.
    independent_share : float
        Share of the samples that count as independent (:meth:`effective_size`).
    variance_error : float
        Relative standard error of sigma**2 as estimated (0: known): a test
        of the noise's sum of squares must allow for it.
    """

    kind: str
    sigma: float
    correlation_time: float = 0.0
    quantum: float = 0.0
    sample_time: float = 0.0
    independent_share: float = 1.0
    variance_error: float = 0.0

    def as_dict(self):
        """``{"kind", "sigma", "correlation_time", "quantum"}``: the JSON of a reading."""
        return {"kind": self.kind, "sigma": float(self.sigma), "correlation_time": float(self.correlation_time),
                "quantum": float(self.quantum)}

    @property
    def gaussian_sigma(self):
        """Standard deviation of the Gaussian part of the error (for quantised: the noise below the lattice)."""
        if self.kind != "quantised":
            return float(self.sigma)
        return math.sqrt(max(self.sigma**2 - self.quantum**2 / 12.0, 0.0))

    @property
    def bound(self):
        """Bound of the error that is not Gaussian, unit of the signal: half the quantum (0 for the other kinds)."""
        return 0.5 * self.quantum if self.kind == "quantised" else 0.0

    def gaussian(self):
        """The model of the Gaussian part of the error alone (for quantised: the noise below the lattice)."""
        if self.kind != "quantised":
            return self
        sigma = self.gaussian_sigma
        return NoiseModel("white" if sigma > 0 else "none", sigma, sample_time=self.sample_time,
                          variance_error=self.variance_error)

    def correlation(self, lag):
        """Correlation of the errors of two samples ``lag`` seconds apart (array_like)."""
        lag = np.abs(np.asarray(lag, dtype=float))
        if self.kind == "ar1":
            return np.exp(-lag / self.correlation_time)
        return (lag == 0).astype(float)

    def variance(self, weights, step=None):
        """Variance of sum_j weights[..., j] e_j, the e_j at samples ``step`` seconds apart (default: the sample time).

        Exact for white and AR(1) noise, with the quantisation error counted
        as white; O(size) for AR(1) (two passes of its recursion). ``step``
        may be an array broadcasting with ``weights[..., 0]`` (uneven steps).
        """
        w = np.asarray(weights, dtype=float)
        s2 = self.sigma**2
        if self.kind != "ar1":
            return s2 * np.sum(w**2, axis=-1)
        rho = np.exp(-(self.sample_time if step is None else np.asarray(step, dtype=float)) / self.correlation_time)
        if np.ndim(rho) == 0:
            forward = lfilter([1.0], [1.0, -float(rho)], w, axis=-1)
            backward = lfilter([1.0], [1.0, -float(rho)], w[..., ::-1], axis=-1)[..., ::-1]
        else:  # one correlation per row: the recursion written out
            rho = np.broadcast_to(rho, w.shape[:-1])[..., None]
            forward, backward = w.copy(), w.copy()
            for j in range(1, w.shape[-1]):
                forward[..., j] += rho[..., 0] * forward[..., j - 1]
                backward[..., -j - 1] += rho[..., 0] * backward[..., -j]
        return s2 * np.sum(w * (forward + backward - w), axis=-1)

    def whiten(self, residuals, t=None):
        """Residuals made independent: for AR(1) the innovations (r_i - phi_i r_(i-1)) / sqrt(1 - phi_i**2).

        Each element then has variance sigma**2 and the elements are
        independent, so that sum(whiten(r)**2) / sigma**2 is chi-square
        with len(r) degrees of freedom; phi_i = exp(-(t_i - t_(i-1)) /
        correlation_time), from ``t`` (s) or the sample time. For the other
        kinds the residuals are returned as they are.
        """
        r = np.asarray(residuals, dtype=float)
        if self.kind != "ar1" or r.size < 2:
            return r.copy()
        step = np.diff(np.asarray(t, dtype=float)) if t is not None else self.sample_time
        phi = np.exp(-np.asarray(step) / self.correlation_time)
        out = r.copy()
        out[1:] = (r[1:] - phi * r[:-1]) / np.sqrt(1.0 - phi**2)
        return out

    def effective_size(self, n):
        """Independent samples that ``n`` samples are worth: n (1 - phi) / (1 + phi) for AR(1), the
        count whose mean has the same variance; the level changes for a quantised record; n otherwise."""
        return max(1.0, float(n) * self.independent_share)


def estimate_noise(t, x):
    """The noise of a sampled signal, its kind and size, from the record alone.

    See the module docstring for the model and the estimator.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s, strictly increasing (uneven allowed, gaps allowed), N >= 5.
    x : array_like, shape (N,)
        The signal, any unit.

    Returns
    -------
    NoiseModel
    """
    return _estimate_noise(*_validate.record(t, min_samples=5, x=x))


def _estimate_noise(t, x):
    """:func:`estimate_noise` of a checked record of at least 5 samples."""
    dt = float(np.median(np.diff(t)))
    if np.ptp(x) == 0:
        return NoiseModel("none", 0.0, sample_time=dt)
    variogram = _variogram(t, x, dt)
    quantum = lattice_step(x)
    if quantum:
        return _quantised(x, quantum, variogram, dt)
    return _fitted(variogram, dt)


def _unit_weights(t, nodes, even):
    """Weights of the fourth divided difference on the samples ``nodes`` (shape (5, n)), scaled to unit noise gain."""
    if even:  # the binomial stencil, whatever the step
        return (np.array([1.0, -4.0, 6.0, -4.0, 1.0]) / math.sqrt(70.0))[:, None]
    w = np.ones(nodes.shape)
    for j in range(5):
        for k in range(5):
            if k != j:
                w[j] /= t[nodes[j]] - t[nodes[k]]
    return w / np.sqrt(np.sum(w**2, axis=0))


def _variogram(t, x, dt):
    """(lags, variance of the unit-gain fourth divided differences at each lag, their count), gaps left out."""
    gap = np.concatenate([[0], np.cumsum(gap_steps(t))])  # gaps before each sample
    steps = np.diff(t)
    even = not np.any(gap) and np.ptp(steps) <= 1e-6 * dt
    lags, variances, counts = [], [], []
    for L in LAGS:
        n = t.size - 4 * L
        if n < MIN_DIFFERENCES:
            break
        start = np.arange(0, n, max(1, n // MAX_DIFFERENCES))
        start = start[gap[start + 4 * L] == gap[start]]  # no gap inside the stencil
        if start.size < MIN_DIFFERENCES:
            continue
        nodes = start[None, :] + L * np.arange(5)[:, None]
        e = np.abs(np.sum(_unit_weights(t, nodes, even) * x[nodes], axis=0))
        robust = MAD_TO_SIGMA * np.median(e)
        inside = e[e <= OUTLIER_SIGMAS * robust]
        lags.append(L)
        variances.append(float(np.mean(inside**2)) if inside.size else 0.0)
        counts.append(inside.size)
        if len(lags) > 1 and not variances[-1] <= variances[-2] * (lags[-1] / lags[-2]) ** NOISE_SLOPE:
            break  # the motion has taken over: no further lag is fitted (_noise_lags)
    return np.array(lags, dtype=float), np.array(variances), np.array(counts)


def _gain(r):
    """Variance of the unit-gain fourth difference of noise whose neighbours (in the stencil) correlate by r."""
    return (70.0 - 112.0 * r + 56.0 * r**2 - 16.0 * r**3 + 2.0 * r**4) / 70.0


def _noise_lags(lags, V, counts):
    """The variogram's first lags, up to where the motion takes over: V rising faster than lag**NOISE_SLOPE.

    Noise rises at most as lag**1 (AR(1) below its correlation time; white
    noise is flat), the motion as lag**8 at first, then slower once a lag
    spans a good part of its period, where it would pass for the plateau of
    a coloured noise: only the lags before its rise are fitted.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.diff(np.log(V)) / np.diff(np.log(lags))
    steep = np.flatnonzero(~(slope <= NOISE_SLOPE))
    end = steep[0] + 1 if steep.size else lags.size
    return lags[:end], V[:end], counts[:end]


def _fit(lags, V, scatter, noise_shape):
    """Weighted least squares V ~ a noise_shape + c lags**8, a, c >= 0: (a, chi-square, standard error of a)."""
    weight = 1.0 / (scatter * V)
    columns = [noise_shape, lags**8] if noise_shape is not None else [lags**8]
    design = np.column_stack(columns) * weight[:, None]
    scale = np.max(np.abs(design), axis=0)
    coef, norm = nnls(design / scale, V * weight)
    if noise_shape is None:
        return 0.0, float(norm**2), 0.0
    active = design[:, coef > 0] if coef[0] > 0 else design[:, :1]
    stderr = math.sqrt(np.linalg.inv(active.T @ active)[0, 0])
    return float(coef[0] / scale[0]), float(norm**2), stderr


def _fitted(variogram, dt):
    """White, AR(1) or no visible noise: the model the variogram's first lags support (module docstring)."""
    lags, V, counts = _noise_lags(*variogram)
    if lags.size == 0 or V[0] == 0:
        return NoiseModel("none", 0.0, sample_time=dt)
    scatter = np.sqrt(8.0 / counts) + MODEL_ERROR
    if lags.size == 1:  # the motion's rise from the first lag on: no noise shows, sigma at most this
        return NoiseModel("none", math.sqrt(V[0]), sample_time=dt)
    if lags.size == 2:  # too few lags to tell white from coloured: the larger level, as white
        return NoiseModel("white", math.sqrt(V[1]), sample_time=dt, variance_error=float(scatter[1]))
    white, chi2_white, white_error = _fit(lags, V, scatter, np.ones_like(lags))
    # a correlation time beyond twice the last lag fitted would put the plateau where nothing shows it
    grid = CORRELATION_GRID[CORRELATION_GRID <= 2.0 * lags[-1]]
    fits = [_fit(lags, V, scatter, _gain(np.exp(-lags / tau))) + (tau,) for tau in grid]
    level, chi2_ar, level_error, tau = min(fits, key=lambda fit: fit[1])
    if level > 0 and chi2_white - chi2_ar > SIGNIFICANT:
        phi = math.exp(-1.0 / tau)
        # the level's uncertainty: at the best correlation time, and over the times that fit as well (chi2 + 1)
        near = [fit[0] for fit in fits if fit[1] <= chi2_ar + 1.0]
        error = max(math.hypot(level_error, 0.5 * (max(near) - min(near))) / level, AR_VARIANCE_ERROR)
        return NoiseModel("ar1", math.sqrt(level), correlation_time=float(tau * dt), sample_time=dt,
                          independent_share=(1.0 - phi) / (1.0 + phi), variance_error=error)
    if white <= 0:
        return NoiseModel("white", math.sqrt(V[0]), sample_time=dt, variance_error=float(scatter[0]))
    return NoiseModel("white", math.sqrt(white), sample_time=dt, variance_error=white_error / white)


def _quantised(x, quantum, variogram, dt):
    """A record on a lattice: quantised if the noise below the lattice is smaller than its own error, else noise."""
    lags, V, counts = variogram
    below = _fitted(variogram, dt)
    level = below.sigma**2 if below.kind != "none" else 0.0
    if level >= quantum**2 / 6.0:  # the noise dithers the lattice: as Gaussian, its error included
        return below
    changes = np.count_nonzero(np.diff(x)) / max(x.size - 1, 1)
    return NoiseModel("quantised", math.sqrt(max(level, quantum**2 / 12.0)), quantum=quantum, sample_time=dt,
                      independent_share=min(1.0, changes), variance_error=below.variance_error)


def lattice_step(x):
    """The step q of the lattice the values of x lie on (every difference a whole multiple of q), or 0.

    The smallest nonzero difference is the candidate; it is a lattice when
    all but LATTICE_EXCEPTIONS of the differences are whole multiples of it
    within LATTICE_TOLERANCE (of a continuous signal, a share of 2
    LATTICE_TOLERANCE each), with at least MIN_LEVEL_CHANGES changes of
    level; q is then refined by least squares over the differences.
    """
    x = np.asarray(x, dtype=float)
    d = np.abs(np.diff(x))
    d = d[d > 1e-12 * np.max(np.abs(x))]
    if d.size < MIN_LEVEL_CHANGES:
        return 0.0
    q = float(np.min(d))
    m = d / q
    whole = np.abs(m - np.round(m)) <= LATTICE_TOLERANCE
    if np.count_nonzero(~whole) > LATTICE_EXCEPTIONS * d.size:
        return 0.0
    steps = np.round(m[whole])
    return float(np.sum(d[whole] * steps) / np.sum(steps**2))
