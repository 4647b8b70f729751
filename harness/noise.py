"""Measurement noise on the recorded angle (it does not act on the model).

The paper gives the noise as Simulink's Band-Limited White Noise "power"
``np`` (rad^2/Hz, the height of the power spectral density); sampled at
``Ts`` its standard deviation is ``sqrt(np / Ts)`` (fmu_src/README.md, Table 1):
np = 5e-10 rad^2/Hz at Ts = 1e-3 s gives sigma = 7.07e-4 rad.
"""

import math

import numpy as np

from . import _validate


def sigma_from_power(power, sample_time):
    """Standard deviation (rad) of white noise of PSD height ``power`` (rad^2/Hz) sampled at ``sample_time`` (s)."""
    power = _validate.nonnegative(power, "noise power")
    return math.sqrt(power / _validate.positive(sample_time, "sample time"))


def add_noise(alpha, sigma, seed=0):
    """``alpha`` plus white Gaussian noise of standard deviation ``sigma`` (rad).

    The noise comes from ``numpy.random.default_rng(seed)``: the same seed
    gives the same bytes.
    """
    alpha = _validate.signal(alpha, "alpha")
    sigma = _validate.nonnegative(sigma, "noise sigma")
    return alpha + np.random.default_rng(seed).normal(0.0, sigma, alpha.size) if sigma else alpha.copy()


def noise_sigma(noise, sample_time):
    """Standard deviation (rad) of noise settings ``{"np": power}`` or ``{"sigma": sigma}`` (or none: 0).

    A power np (rad^2/Hz) is sampled at ``sample_time`` (s), Simulink's convention.
    """
    if "np" in noise:
        return sigma_from_power(noise["np"], sample_time)
    return float(noise.get("sigma", 0.0))
