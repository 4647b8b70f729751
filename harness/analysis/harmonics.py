"""Harmonic content of a periodic record: amplitudes, phase lags, THD and spectrum.

Phase convention (as in :mod:`phaseplane.analysis.lissajous`): harmonic k is written
a_k sin(k omega t - psi_k), so psi_k > 0 is a lag behind sin(k omega t), with t
the record's own time axis (origin t = 0). For a forcing M_w = M_w0 sin(omega t)
started at t = 0, psi_1 of alpha is directly its lag behind the forcing.
"""

from dataclasses import dataclass

import numpy as np

from .. import _validate
from .lissajous import _clock, _steady_window
from .sampling import gap_steps


@dataclass(frozen=True)
class Harmonics:
    """Result of :func:`harmonics`.

    Attributes
    ----------
    amplitude : ndarray, shape (n,)
        a_k >= 0, in the unit of the signal; ``amplitude[k - 1]`` is harmonic k.
    phase_lag : ndarray, shape (n,)
        psi_k [rad] in (-pi, pi]; meaningless where the amplitude is ~0.
    mean : float
        Constant component, in the unit of the signal.
    residual_rms : float
        RMS of what the mean and n harmonics leave unexplained (noise,
        higher harmonics, non-periodic motion), in the unit of the signal.
    """

    amplitude: np.ndarray
    phase_lag: np.ndarray
    mean: float
    residual_rms: float


def fourier_design(t, omega, n):
    """Columns 1, sin(k omega t), cos(k omega t), k = 1..n: shape (N, 2n + 1).

    The powers of exp(i omega t) by recurrence: one complex exponential a
    sample instead of 2n sines and cosines, to within n roundings.
    """
    powers = np.cumprod(np.broadcast_to(np.exp(1j * omega * t)[:, None], (t.size, n)), axis=1)
    design = np.empty((t.size, 2 * n + 1))
    design[:, 0] = 1.0
    design[:, 1 : n + 1] = powers.imag
    design[:, n + 1 :] = powers.real
    return design


def _trapezoid_weights(t):
    """Quadrature weights of the trapezoid rule on the samples `t`, a gap's step (rows missing) left out."""
    dt = np.where(gap_steps(t), 0.0, np.diff(t))
    return 0.5 * (np.append(dt, 0.0) + np.insert(dt, 0, 0.0))


def harmonics(t, x, omega, n=10, t_transient=0.0):
    """Mean and first n harmonics of x by weighted least squares on whole periods.

    Fits x(t) ~ mean + sum_k a_k sin(k omega t - psi_k), k = 1..n, over the
    :func:`phaseplane.analysis.lissajous.steady_window`. Each sample is weighted by its
    trapezoid quadrature weight, so the fit approximates the continuous-time
    Fourier projection on the window even when sampling is uneven (solver
    output clustered around events). The fit is exact (to rounding) for any
    sampled sum of the mean and harmonics 1..n, on any sampling that resolves
    them; on a uniform grid spanning exactly whole periods, harmonics above n
    do not leak into the result either. Where rows are missing (a gap,
    :func:`phaseplane.analysis.sampling.gap_steps`) the gap's step gets no
    weight: the fit uses the data on either side.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing.
    x : array_like, shape (N,)
        Signal, any unit (e.g. alpha [rad] or M_w [N m]).
    omega : float
        Fundamental (forcing) angular frequency [rad/s].
    n : int, default 10
        Number of harmonics.
    t_transient : float, default 0.0
        Samples before this time [s] are discarded.

    Returns
    -------
    Harmonics
        amplitude (n,), phase_lag (n,) [rad] in (-pi, pi], mean, residual_rms.

    Raises
    ------
    ValueError
        On invalid input, no whole period after `t_transient`, or too few
        samples in the window to resolve n harmonics.
    """
    t, x = _validate.record(t, x=x)
    t_transient, omega = _clock(t_transient, omega)
    return _harmonics(t, x, omega, _validate.count(n, "n"), t_transient)


def _harmonics(t, x, omega, n, t_transient):
    """:func:`harmonics` of checked values."""
    mask = _steady_window(t, t_transient, omega)
    t, x = t[mask], x[mask]
    design = fourier_design(t, omega, n)
    weights = _trapezoid_weights(t)
    root = np.sqrt(weights)
    coef, _, rank, _ = np.linalg.lstsq(design * root[:, None], x * root, rcond=None)
    if rank < 2 * n + 1:
        raise ValueError(
            f"{t.size} samples in the window cannot resolve {n} harmonics "
            f"of omega = {omega:g} rad/s"
        )
    # a sin(u - psi) = (a cos psi) sin u + (-a sin psi) cos u
    s, c = coef[1 : n + 1], coef[n + 1 :]
    lag = np.arctan2(-c, s)
    lag = np.where(lag <= -np.pi, lag + 2.0 * np.pi, lag)
    residual = x - design @ coef
    return Harmonics(
        amplitude=np.hypot(s, c),
        phase_lag=lag,
        mean=float(coef[0]),
        residual_rms=float(np.sqrt(np.sum(weights * residual**2) / np.sum(weights))),
    )


def first_harmonic(t, x, omega, t_transient=0.0):
    """Amplitude and phase lag of the fundamental: x ~ B1 sin(omega t - psi1) + ...

    :func:`harmonics` with n = 1. Other harmonics are orthogonal to the
    fundamental on whole periods, so they do not bias the result, up to an
    error of order (sample interval / period) when the sampling grid does not
    land exactly on the window start; use :func:`harmonics` with a larger n to
    remove even that.

    Parameters
    ----------
    t, x, omega, t_transient
        As for :func:`harmonics`.

    Returns
    -------
    amplitude : float
        B1, unit of `x`.
    phase_lag : float
        psi1 [rad] in (-pi, pi], > 0 when x lags sin(omega t).
    """
    h = harmonics(t, x, omega, n=1, t_transient=t_transient)
    return float(h.amplitude[0]), float(h.phase_lag[0])


def thd(amplitudes, fundamental=1):
    """Total harmonic distortion: the RMS of all components but the fundamental, over the fundamental.

    sqrt(sum_k a_k**2 - a_f**2) / a_f with a_f = ``amplitudes[fundamental - 1]``:
    sqrt(a_2**2 + ... + a_n**2) / a_1 for a period-1 response; for a
    period-N one, read at multiples of omega/N, the forcing frequency is
    component N and the sub-harmonics count as distortion.

    Parameters
    ----------
    amplitudes : array_like, shape (n,)
        Component amplitudes a_1..a_n (e.g. ``harmonics(...).amplitude``), n >= 1.
    fundamental : int, default 1
        Which component is the fundamental (1-based).

    Returns
    -------
    float
        THD, dimensionless (0 for a pure sinusoid).

    Raises
    ------
    ValueError
        If the fundamental's amplitude is <= 0, the amplitudes are not finite,
        or ``fundamental`` is not one of the components.
    """
    a = _validate.signal(amplitudes, "amplitudes", 1)
    fundamental = _validate.count(fundamental, "fundamental")
    if fundamental > a.size:
        raise ValueError(f"fundamental = {fundamental} but only {a.size} amplitudes are given")
    return _thd(a, fundamental)


def _thd(a, fundamental):
    """:func:`thd` of checked values."""
    a_f = a[fundamental - 1]
    if a_f <= 0:
        raise ValueError(f"THD needs a positive fundamental amplitude, got a_{fundamental} = {a_f!r}")
    return float(np.sqrt(max(np.sum(a**2) - a_f**2, 0.0)) / a_f)


def spectrum(t, x):
    """One-sided amplitude spectrum of x, Hann-windowed FFT.

    The mean is removed before windowing (so it cannot leak into the low
    bins) and reported as the zero-frequency amplitude. A periodic Hann window
    is used and the spectrum is scaled by its coherent gain, so a sinusoid
    whose frequency falls on a bin reads its exact amplitude there (and half of
    it in each neighbouring bin; off-bin tones read up to 15 % low).

    Non-uniform sampling (spacing varying by more than 1e-6 relative) is first
    resampled, by linear interpolation, onto N uniform points spanning the
    record; interpolation attenuates content near the Nyquist frequency.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], strictly increasing, N >= 3.
    x : array_like, shape (N,)
        Signal, any unit.

    Returns
    -------
    frequency : ndarray, shape (N // 2 + 1,)
        Angular frequencies [rad/s], spacing 2*pi / (N dt).
    amplitude : ndarray, shape (N // 2 + 1,)
        Amplitudes >= 0, unit of `x`.
    """
    t, x = _validate.record(t, x=x)
    steps = np.diff(t)
    if np.ptp(steps) > 1e-6 * np.mean(steps):
        uniform = np.linspace(t[0], t[-1], t.size)
        x = np.interp(uniform, t, x)
        steps = np.diff(uniform)
    N = x.size
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(N) / N)
    mean = np.mean(x)
    amplitude = 2.0 * np.abs(np.fft.rfft((x - mean) * window)) / np.sum(window)
    amplitude[0] = abs(mean)
    if N % 2 == 0:  # the Nyquist bin has no negative-frequency twin
        amplitude[-1] /= 2.0
    return 2.0 * np.pi * np.fft.rfftfreq(N, np.mean(steps)), amplitude

