"""The forcing frequency of a record, read from its input moment.

A measured record holds the moment it was forced with; its angular frequency
omega is estimated the classic way: the peak of a Hann-windowed, zero-padded
FFT, refined by a least-squares fit of a periodic signal (mean and the first
harmonics of omega, omega itself fitted, Gauss-Newton). The fit is the
maximum-likelihood estimate for white noise on the input and reaches the
Cramér-Rao bound: on a few dozen periods omega comes to ~1e-5 relative at a
signal-to-noise ratio of 1, to rounding on a clean input.
"""

from dataclasses import dataclass

import numpy as np
import scipy.fft

from .. import _validate
from .harmonics import fourier_design
from .noise_model import _estimate_noise
from .sampling import gap_steps

# Harmonics of omega fitted with the fundamental: an input clipped by the
# generator's freeplay (luz_gen) or distorted by the drive is periodic, not
# sinusoidal, and its overtones would otherwise count as noise.
N_HARMONICS = 10
# Gauss-Newton iterations of the frequency fit at most (a few suffice).
MAX_ITERATIONS = 30
# Zero padding of the FFT: the coarse peak lies within 1/8 of a Rayleigh
# bin 2 pi / span, well inside the fit's basin of convergence.
PADDING = 4
# A forced input repeats itself one period later within this share of its
# standard deviation (or within its noise).
REPEAT_TOLERANCE = 0.1
# A forced input: the periodic fit explains at least this share of its variance
# (a sinusoid of amplitude A in white noise of sigma explains A^2 / (A^2 + 2 sigma^2)).
MIN_EXPLAINED = 0.2


@dataclass(frozen=True)
class Forcing:
    """Result of :func:`forcing_frequency`.

    Attributes
    ----------
    omega : float
        Forcing angular frequency, rad/s.
    omega_stderr : float
        Its standard error, rad/s (from the fit's residual, taken as white noise).
    amplitude : float
        Amplitude of the input's first harmonic, unit of the input.
    t0 : float
        A time (s) of forcing phase zero, the one nearest the record's middle:
        the first harmonic is ``amplitude * sin(omega * (t - t0))``.
    explained : float
        Share of the input's variance (about its mean) the periodic fit explains.
    """

    omega: float
    omega_stderr: float
    amplitude: float
    t0: float
    explained: float


def _coarse_peak(t, x):
    """Angular frequency of the largest FFT peak of x (mean removed, Hann window), rad/s."""
    steps = np.diff(t)
    if np.ptp(steps) > 1e-6 * np.mean(steps):
        uniform = np.linspace(t[0], t[-1], t.size)
        x = np.interp(uniform, t, x)
    n = x.size
    size = scipy.fft.next_fast_len(PADDING * n, real=True)
    power = np.abs(scipy.fft.rfft((x - x.mean()) * np.hanning(n), size)) ** 2
    frequency = 2.0 * np.pi * scipy.fft.rfftfreq(size, (t[-1] - t[0]) / (n - 1))
    # below two periods in the record there is no frequency to speak of
    lowest = 2.0 * 2.0 * np.pi / (t[-1] - t[0])
    power[frequency < lowest] = 0.0
    k = int(np.argmax(power))
    if 0 < k < power.size - 1:  # parabola through the log power of the peak and its neighbours
        a, b, c = np.log(power[k - 1 : k + 2] + 1e-300)
        shift = 0.5 * (a - c) / (a - 2.0 * b + c) if a - 2.0 * b + c < 0 else 0.0
        return frequency[k] + shift * (frequency[1] - frequency[0])
    return frequency[k]


def _solve(design, y):
    """Least-squares coefficients of y on the design's columns (normal equations: the
    sine and cosine columns are near orthogonal on a record of several periods)."""
    return np.linalg.solve(design.T @ design, design.T @ y)


def _fit(tau, M, omega, n):
    """Periodic least-squares fit at omega: design, coefficients, residual, d(model)/d(omega)."""
    k = np.arange(1, n + 1)
    design = fourier_design(tau, omega, n)
    s, c = design[:, 1 : n + 1], design[:, n + 1 :]
    coef = _solve(design, M)
    d_omega = tau * ((c * k) @ coef[1 : n + 1] - (s * k) @ coef[n + 1 :])
    return design, coef, M - design @ coef, d_omega


def _check_repeats(t, M, period, noise):
    """ValueError unless M(t + period) repeats M(t): within REPEAT_TOLERANCE of its spread, or within its noise.

    A decay or a drift over a couple of "periods" can be fitted by a periodic
    function too; a forcing repeats itself. Samples whose t + period falls
    in a gap of the record are not compared.
    """
    gap = gap_steps(t)
    j = np.searchsorted(t, t + period, side="right") - 1
    early = (t <= t[-1] - period) & ~gap[np.clip(j, 0, gap.size - 1)]
    difference = np.interp(t[early] + period, t, M) - M[early]
    allowed = REPEAT_TOLERANCE * np.std(M) + 3.0 * np.sqrt(2.0) * noise.sigma + 2.0 * noise.bound
    rms = float(np.sqrt(np.mean(difference**2))) if difference.size else 0.0
    if rms > allowed:
        raise ValueError(f"the input moment is not periodic: one period ({period:.4g} s) later it differs by "
                         f"{rms:.3g} RMS, {rms / np.std(M):.0%} of its spread (give omega)")


def forcing_frequency(t, M, n_harmonics=N_HARMONICS, max_iterations=MAX_ITERATIONS, noise=None):
    """Angular frequency of a periodic input: FFT peak refined by a periodic least-squares fit.

    Fits M(t) ~ m + sum_k a_k sin(k omega tau) + b_k cos(k omega tau),
    k = 1..n_harmonics (those below the Nyquist frequency), tau = t - t_mid,
    with omega a parameter (Gauss-Newton from the FFT peak, to convergence).
    Works on uneven sampling; the time origin does not matter (the fit is
    centred on the record).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s, strictly increasing.
    M : array_like, shape (N,)
        Input moment, N.m (any unit): periodic, at least two periods.
    n_harmonics : int, default 10
        Harmonics of omega fitted with the fundamental.
    max_iterations : int, default 30
        Gauss-Newton iterations at most (a few suffice).
    noise : NoiseModel, optional
        The noise of M (default: :func:`phaseplane.analysis.noise_model.estimate_noise`
        of it), for the test that the input repeats itself.

    Returns
    -------
    Forcing

    Raises
    ------
    ValueError
        If the input is constant, the fit explains less than MIN_EXPLAINED
        of its variance, or the input does not repeat itself one period
        later (not a periodic forcing: give omega instead).
    """
    t, M = _validate.record(t, M=M)
    n_harmonics = _validate.count(n_harmonics, "n_harmonics")
    return _forcing_frequency(t, M, n_harmonics, _validate.count(max_iterations, "max_iterations"), noise)


def _forcing_frequency(t, M, n_harmonics=N_HARMONICS, max_iterations=MAX_ITERATIONS, noise=None):
    """:func:`forcing_frequency` of checked values."""
    if np.ptp(M) <= 8 * np.finfo(float).eps * np.max(np.abs(M)) or np.ptp(M) == 0:
        raise ValueError("the input moment is constant: it carries no forcing frequency (give omega)")
    nyquist = np.pi / np.median(np.diff(t))
    omega = _coarse_peak(t, M)
    n = max(1, min(n_harmonics, int(nyquist / omega)))
    tau = t - 0.5 * (t[0] + t[-1])
    rayleigh = np.pi / (t[-1] - t[0])
    for _ in range(max_iterations):
        design, coef, residual, d_omega = _fit(tau, M, omega, n)
        # Gauss-Newton step in omega with the linear coefficients projected out
        # (variable projection): d_omega orthogonal to the design's columns
        d_perp = d_omega - design @ _solve(design, d_omega)
        curvature = d_perp @ d_perp
        step = float(d_perp @ residual / curvature)
        # converged: the step is far below rounding or below a thousandth of the standard error
        stderr = np.sqrt(np.sum(residual**2) / max(1, t.size - design.shape[1] - 1) / curvature)
        if abs(step) <= max(1e-14 * omega, 1e-3 * stderr):
            break
        omega += float(np.clip(step, -rayleigh, rayleigh))  # never leave the FFT peak's bin
    else:
        raise ValueError(f"the forcing frequency fit did not converge in {max_iterations} iterations")
    explained = 1.0 - float(np.sum(residual**2) / np.sum((M - M.mean()) ** 2))
    if explained < MIN_EXPLAINED:
        raise ValueError(f"the input moment is not periodic: a periodic fit explains {100 * explained:.0f} % "
                         "of its variance (give omega)")
    _check_repeats(t, M, 2.0 * np.pi / omega, _estimate_noise(t, M) if noise is None else noise)
    a, b = coef[1], coef[n + 1]  # a sin + b cos = A sin(omega tau + theta)
    theta = np.arctan2(b, a)
    return Forcing(
        omega=float(omega),
        omega_stderr=float(stderr),  # residual variance / |d_omega projected out of the design|^2
        amplitude=float(np.hypot(a, b)),
        t0=float(0.5 * (t[0] + t[-1]) - theta / omega),
        explained=explained,
    )
