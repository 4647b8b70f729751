"""forcing_frequency: omega of the input to rounding when clean, at the Cramér-Rao bound with noise."""

import math

import numpy as np
import pytest

from phaseplane.analysis.forcing import forcing_frequency


def sampled(omega, periods, dt, clock=0.0, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, periods * 2 * math.pi / omega, dt)
    return clock + t + (rng.uniform(-jitter, jitter, t.size) * dt if jitter else 0.0)


@pytest.mark.parametrize("omega, dt, clock, jitter", [(1.0, 0.0137, 0.0, 0.0), (2.3, 0.01, 1e5, 0.0),
                                                      (13.0, 0.004, -40.0, 0.4)])
def test_clean_sine_to_rounding_any_clock_and_sampling(omega, dt, clock, jitter):
    t = sampled(omega, 20, dt, clock, jitter)
    f = forcing_frequency(t, 0.7 * np.sin(omega * t + 1.1) + 0.2)
    assert f.omega == pytest.approx(omega, rel=1e-11)
    assert f.amplitude == pytest.approx(0.7, rel=1e-9)
    assert f.explained == pytest.approx(1.0, abs=1e-12)
    # t0 is an instant of phase zero near the record's middle
    assert math.sin(omega * f.t0 + 1.1) == pytest.approx(0.0, abs=1e-6)
    assert math.cos(omega * f.t0 + 1.1) > 0
    assert abs(f.t0 - 0.5 * (t[0] + t[-1])) <= math.pi / omega


@pytest.mark.slow
def test_noisy_input_error_at_the_cramer_rao_bound():
    # omega of a sinusoid of amplitude A in white noise sigma, N uniform samples over a span S:
    # var = 24 sigma^2 / (A^2 N S^2) for a real sinusoid (Rife and Boorstyn 1974)
    omega, A, sigma, dt, periods = 1.3, 1.0, 0.2, 0.01, 30
    t = sampled(omega, periods, dt)
    bound = math.sqrt(24 * sigma**2 / (A**2 * t.size * (t[-1] - t[0]) ** 2))
    errors, stderrs = [], []
    for seed in range(20):
        M = A * np.sin(omega * t + 0.3) + np.random.default_rng(seed).normal(0.0, sigma, t.size)
        f = forcing_frequency(t, M)
        errors.append(f.omega - omega)
        stderrs.append(f.omega_stderr)
    assert np.median(stderrs) == pytest.approx(bound, rel=0.1)
    assert np.std(errors) == pytest.approx(bound, rel=0.4)  # 20 draws
    assert np.max(np.abs(errors)) < 4 * bound


def test_a_few_dozen_periods_give_1e5_relative_at_5_percent_noise():
    omega = 1.0
    t = sampled(omega, 30, 0.01)
    M = np.sin(omega * t) + np.random.default_rng(3).normal(0.0, 0.05, t.size)
    assert forcing_frequency(t, M).omega == pytest.approx(omega, rel=1e-5)


def test_clipped_generator_and_a_square_wave():
    # luz_gen: the generator's dead zone makes the input periodic but not sinusoidal
    t = sampled(2.0, 25, 0.01)
    s = np.sin(2.0 * t)
    dead = np.where(np.abs(s) > 0.4, s - 0.4 * np.sign(s), 0.0)
    assert forcing_frequency(t, dead).omega == pytest.approx(2.0, rel=1e-6)
    # a square wave's overtones fall off as 1/k only: what the fit leaves is in its error
    f = forcing_frequency(t, np.sign(np.sin(0.9 * t)))
    assert abs(f.omega - 0.9) < 3 * f.omega_stderr < 1e-3


@pytest.mark.parametrize("M, message", [(np.full(2000, 0.3), "constant"),
                                        (np.random.default_rng(1).normal(size=2000), "not periodic")])
def test_no_forcing_frequency_is_an_error(M, message):
    with pytest.raises(ValueError, match=message):
        forcing_frequency(np.arange(2000) * 0.01, M)


def test_a_decay_is_no_forcing_though_a_periodic_fit_matches_it():
    t = np.linspace(0.0, 10.0, 1001)
    with pytest.raises(ValueError, match="not periodic: one period"):
        forcing_frequency(t, 0.5 * np.exp(-t))
