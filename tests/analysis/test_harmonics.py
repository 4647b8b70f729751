import numpy as np
import pytest

from phaseplane.analysis.harmonics import (
    first_harmonic,
    harmonics,
    spectrum,
    thd,
)
from phaseplane.analysis.lissajous import ellipse_area, loop_area_per_cycle

OMEGA = 2.0
T = 2 * np.pi / OMEGA
# harmonic k: (amplitude, lag) with x = mean + sum a_k sin(k omega t - psi_k)
COMPONENTS = {1: (1.5, 0.4), 2: (0.3, -2.0), 3: (0.2, 3.0), 5: (0.05, -0.1)}
MEAN = 0.25


def build(t, components=COMPONENTS, mean=MEAN):
    return mean + sum(a * np.sin(k * OMEGA * t - psi) for k, (a, psi) in components.items())


def expected(n):
    amplitude, lag = np.zeros(n), np.zeros(n)
    for k, (a, psi) in COMPONENTS.items():
        amplitude[k - 1], lag[k - 1] = a, psi
    return amplitude, lag


def assert_matches(h, n):
    amplitude, lag = expected(n)
    np.testing.assert_allclose(h.amplitude, amplitude, atol=1e-10)
    present = amplitude > 0
    np.testing.assert_allclose(h.phase_lag[present], lag[present], atol=1e-10)
    assert h.mean == pytest.approx(MEAN, abs=1e-10)


def test_sum_of_harmonics_on_a_uniform_grid():
    t = np.linspace(0.0, 6 * T, 6 * 64 + 1)
    h = harmonics(t, build(t), OMEGA, n=8)
    assert_matches(h, 8)
    assert h.residual_rms < 1e-12


def test_sum_of_harmonics_on_random_uneven_samples():
    rng = np.random.default_rng(7)
    t = np.sort(rng.uniform(0.0, 5 * T, 3000))
    h = harmonics(t, build(t), OMEGA, n=6)
    assert_matches(h, 6)


def test_transient_is_discarded():
    t = np.linspace(0.0, 8 * T, 8 * 64 + 1)
    x = build(t) + np.where(t < 2 * T, 5.0 * np.exp(-t), 0.0)
    assert_matches(harmonics(t, x, OMEGA, n=5, t_transient=2 * T), 5)


def test_first_harmonic_ignores_other_harmonics_on_whole_periods():
    t = np.linspace(0.0, 4 * T, 4 * 64 + 1)
    a, psi = first_harmonic(t, build(t), OMEGA)
    assert a == pytest.approx(1.5, rel=1e-12)
    assert psi == pytest.approx(0.4, abs=1e-12)


@pytest.mark.parametrize("psi", np.linspace(-np.pi + 0.05, np.pi, 9))
def test_phase_lag_is_wrapped_to_the_half_open_interval(psi):
    # lags given modulo 2 pi come back in (-pi, pi]
    t = np.linspace(0.0, 2 * T, 129)
    _, lag = first_harmonic(t, 0.7 * np.sin(OMEGA * t - psi - 4 * np.pi), OMEGA)
    assert -np.pi < lag <= np.pi
    assert np.cos(lag - psi) == pytest.approx(1.0, abs=1e-12)


def test_inverted_sine_lags_by_pi():
    t = np.linspace(0.0, 2 * T, 129)
    a, lag = first_harmonic(t, -np.sin(OMEGA * t), OMEGA)
    assert a == pytest.approx(1.0)
    assert abs(lag) == pytest.approx(np.pi, abs=1e-12)
    assert -np.pi < lag <= np.pi


def test_linear_pendulum_amplitude_and_lag():
    J, mu, k, M_w0, omega = 0.5, 0.5, 100.0, 1.0, 12.0
    omega_0 = np.sqrt(k / J)
    xi = 0.5 * mu / np.sqrt(J * k)
    r = omega / omega_0
    B = (M_w0 / k) / np.sqrt((1 - r**2) ** 2 + (2 * xi * r) ** 2)
    lag = np.arctan2(2 * xi * r, 1 - r**2)
    t = np.linspace(0.0, 10 * 2 * np.pi / omega, 1001)
    a, psi = first_harmonic(t, B * np.sin(omega * t - lag), omega)
    assert a == pytest.approx(B, rel=1e-12)
    assert psi == pytest.approx(lag, abs=1e-12)


def test_residual_rms_estimates_white_noise():
    sigma = 7.1e-4
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 20 * T, 20001)
    h = harmonics(t, build(t) + rng.normal(0.0, sigma, t.size), OMEGA, n=10)
    assert h.residual_rms == pytest.approx(sigma, rel=0.05)
    np.testing.assert_allclose(h.amplitude[0], 1.5, atol=5 * sigma * np.sqrt(2 / 20000))


def test_thd_of_known_amplitudes():
    assert thd([2.0, 0.2, 0.0, 0.1]) == pytest.approx(np.sqrt(0.05) / 2.0, rel=1e-14)
    assert thd([3.0]) == 0.0
    t = np.linspace(0.0, 4 * T, 4 * 64 + 1)
    a = [c[0] for c in COMPONENTS.values()]
    assert thd(harmonics(t, build(t), OMEGA, n=8).amplitude) == pytest.approx(
        np.sqrt(sum(x**2 for x in a[1:])) / a[0], rel=1e-10
    )


def test_spectrum_reads_an_on_bin_tone_exactly():
    N, periods = 1024, 16
    dt = periods * T / N
    t = np.arange(N) * dt
    x = 0.3 + 2.0 * np.sin(OMEGA * t + 0.7)
    f, a = spectrum(t, x)
    assert f.shape == a.shape == (N // 2 + 1,)
    np.testing.assert_allclose(np.diff(f), OMEGA / periods, rtol=1e-9)
    peak = np.argmax(a)
    assert peak == periods
    assert f[peak] == pytest.approx(OMEGA, rel=1e-12)
    assert a[peak] == pytest.approx(2.0, rel=1e-12)
    # periodic Hann: half the amplitude in each neighbour, nothing further out
    np.testing.assert_allclose(a[[peak - 1, peak + 1]], 1.0, rtol=1e-12)
    assert np.max(np.delete(a, [0, peak - 1, peak, peak + 1])) < 1e-12
    assert a[0] == pytest.approx(0.3, rel=1e-12)


def test_spectrum_of_uneven_samples_is_resampled():
    rng = np.random.default_rng(5)
    N, periods = 2048, 16
    t = np.sort(rng.uniform(0.0, periods * T, N))
    f, a = spectrum(t, 2.0 * np.sin(3 * OMEGA * t))
    peak = np.argmax(a)
    assert f[peak] == pytest.approx(3 * OMEGA, rel=0.5 / (3 * periods))
    # off-bin by less than a bin (Hann scalloping <= 15 %), interpolation loss small
    assert 0.84 * 2.0 < a[peak] <= 2.0


def test_spectrum_nyquist_bin():
    # (-1)^n is a unit cosine at the Nyquist frequency: a single FFT bin with
    # no negative-frequency twin, so it must not be doubled
    t = np.arange(8) * 0.5
    f, a = spectrum(t, np.cos(np.pi * t / 0.5))
    assert f[-1] == pytest.approx(np.pi / 0.5)
    assert a[-1] == pytest.approx(1.0, rel=1e-12)


def test_loop_area_identity_for_a_polyharmonic_response():
    M_w0, B1, psi1 = 1.0, 0.01, 0.6
    t = np.linspace(0.0, 3 * T, 3 * 2000 + 1)
    alpha = (
        B1 * np.sin(OMEGA * t - psi1)
        + 0.004 * np.sin(3 * OMEGA * t - 1.1)
        + 0.002 * np.cos(2 * OMEGA * t)
        + 0.001
    )
    area = loop_area_per_cycle(t, M_w0 * np.sin(OMEGA * t), alpha, OMEGA)
    closed_form = np.pi * M_w0 * B1 * np.sin(psi1)
    assert area == pytest.approx(closed_form, rel=1e-5)
    assert ellipse_area(M_w0, B1, psi1) == pytest.approx(closed_form, rel=1e-14)
    from_fit = ellipse_area(M_w0, *first_harmonic(t, alpha, OMEGA))
    assert from_fit == pytest.approx(closed_form, rel=1e-10)


def describing_gain(rho):
    """First-harmonic gain of a unit sinusoid saturated at rho (0 < rho < 1)."""
    return 2 / np.pi * (np.arcsin(rho) + rho * np.sqrt(1 - rho**2))


@pytest.mark.parametrize("shape", ["saturation", "dead zone"])
def test_loop_area_identity_for_kinked_responses(shape):
    # alpha = sat(B sin(omega t - psi)) or its dead-zone complement; the first
    # harmonic keeps the lag psi and has the classic describing-function gain
    M_w0, B, psi, level = 1.0, 0.02, 0.9, 0.012
    t = np.linspace(0.0, 2 * T, 2 * 4000 + 1)
    linear = B * np.sin(OMEGA * t - psi)
    saturated = np.clip(linear, -level, level)
    alpha = saturated if shape == "saturation" else linear - saturated
    gain = describing_gain(level / B)
    B1 = B * (gain if shape == "saturation" else 1 - gain)
    area = loop_area_per_cycle(t, M_w0 * np.sin(OMEGA * t), alpha, OMEGA)
    assert area == pytest.approx(np.pi * M_w0 * B1 * np.sin(psi), rel=1e-5)
    a, lag = first_harmonic(t, alpha, OMEGA)
    assert a == pytest.approx(B1, rel=1e-6)
    assert lag == pytest.approx(psi, abs=1e-6)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(n=10, t=np.linspace(0.0, 4 * T, 4 * 8 + 1)), "cannot resolve 10 harmonics"),
        (dict(n=0), "n = .* is not allowed: it must be an integer >= 1"),
        (dict(n=2.5), "n = .* is not allowed: it must be an integer >= 1"),
        (dict(omega=0.0), "omega = .* is not allowed: it must be a finite number > 0"),
        (dict(t_transient=3.9 * T), "no whole forcing period"),
        (dict(x=np.zeros(10)), "x has 10 samples"),
    ],
)
def test_harmonics_errors(kwargs, message):
    t = kwargs.pop("t", np.linspace(0.0, 4 * T, 4 * 64 + 1))
    args = dict(t=t, x=np.sin(OMEGA * t), omega=OMEGA) | kwargs
    with pytest.raises(ValueError, match=message):
        harmonics(**args)


def test_thd_errors():
    with pytest.raises(ValueError, match="positive fundamental"):
        thd([0.0, 1.0])
    with pytest.raises(ValueError, match="at least 1"):
        thd([])


def test_spectrum_errors():
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        spectrum([0.0, 2.0, 1.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="x contains non-finite"):
        spectrum([0.0, 1.0, 2.0], [1.0, np.nan, 3.0])


def test_thd_of_a_period_two_response_counts_its_sub_harmonic():
    # components at omega/2 (0.004) and omega (0.01): read at multiples of omega/2, the fundamental is the 2nd
    assert thd([0.004, 0.01, 0.0, 0.003], fundamental=2) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="only 2 amplitudes"):
        thd([0.1, 0.2], fundamental=3)
