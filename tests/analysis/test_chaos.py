import numpy as np
import pytest

from phaseplane.analysis.chaos import determinism, zero_one_test


def logistic(r, n, x0=0.3, skip=500):
    """Orbit x_{j+1} = r x_j (1 - x_j) after `skip` transient iterations."""
    x = np.empty(n + skip)
    x[0] = x0
    for j in range(1, n + skip):
        x[j] = r * x[j - 1] * (1 - x[j - 1])
    return x[skip:]


def test_logistic_map_at_r4_is_chaotic():
    assert zero_one_test(logistic(4.0, 2000)) > 0.95


def test_chaos_is_found_under_a_large_mean():
    # the mean's bounded oscillation V_osc must be removed from M_c(n) (GM 2009)
    assert zero_one_test(logistic(4.0, 1000) + 10.0) > 0.95


@pytest.mark.parametrize("r", [3.2, 3.5, 3.83])  # attracting orbits of period 2, 4, 3
def test_periodic_logistic_orbits_are_regular(r):
    x = logistic(r, 2000)
    assert zero_one_test(x) < 0.05


def test_quasi_periodic_series_is_regular():
    n = np.arange(3000)
    x = np.cos(2 * np.pi * n * (np.sqrt(5) - 1) / 2) + 0.5 * np.cos(2 * np.pi * n * np.sqrt(2))
    assert zero_one_test(x) < 0.05


def test_white_noise_reads_as_chaos():
    # documented limitation: noise diffuses like chaos
    assert zero_one_test(np.random.default_rng(0).normal(size=2000)) > 0.9


def test_constant_series_is_regular():
    assert zero_one_test(np.full(500, 0.7)) == 0.0
    assert zero_one_test(np.zeros(500)) == 0.0


def test_seeded_and_reproducible():
    x = logistic(4.0, 1000)
    assert zero_one_test(x, seed=3) == zero_one_test(x, seed=3)
    assert zero_one_test(x, seed=3) != zero_one_test(x, seed=4)


def test_given_c_values_are_used():
    x = logistic(4.0, 1000)
    assert zero_one_test(x, c=1.3) > 0.9
    assert zero_one_test(x, c=[1.0, 1.3, 2.0]) == zero_one_test(x, c=[2.0, 1.0, 1.3])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(x=np.ones(99)), "at least 100"),
        (dict(x=np.r_[np.ones(200), np.nan]), "x contains non-finite"),
        (dict(x=np.ones((20, 20))), "x must be 1-D"),
        (dict(c=0.0), "every c must lie in \\(0, pi\\)"),
        (dict(c=[1.0, np.pi]), "every c must lie in \\(0, pi\\)"),
        (dict(c=4.0), "every c must lie in \\(0, pi\\)"),
        (dict(n_c=0), "n_c = .* is not allowed: it must be an integer >= 1"),
    ],
)
def test_errors(kwargs, message):
    args = dict(x=logistic(4.0, 200)) | kwargs
    with pytest.raises(ValueError, match=message):
        zero_one_test(**args)


def quasi_periodic(n, seed=None, sigma=0.0):
    j = np.arange(n)
    x = np.cos(2 * np.pi * j * (np.sqrt(5) - 1) / 2) + 0.5 * np.cos(2 * np.pi * j * np.sqrt(2))
    return x + (np.random.default_rng(seed).normal(0.0, sigma, n) if sigma else 0.0)


def test_noise_correction_keeps_regular_data_regular_and_chaos_chaotic():
    sigma = 0.3  # of a series whose standard deviation is 0.79
    noisy = quasi_periodic(1000, seed=1, sigma=sigma)
    assert zero_one_test(noisy) > 0.5  # the noise alone diffuses
    assert zero_one_test(noisy, noise_variance=sigma**2) < 0.15
    chaotic = logistic(4.0, 1000) + np.random.default_rng(2).normal(0.0, 0.1, 1000)
    assert zero_one_test(chaotic, noise_variance=0.1**2) > 0.9


def test_determinism_of_maps_and_of_noise():
    x = logistic(4.0, 500)
    assert determinism(np.column_stack([x[:-1], x[1:]])) < 0.2  # chaotic, and deterministic
    turn = 2 * np.pi * np.arange(500) * (np.sqrt(5) - 1) / 2  # rotation of a circle by the golden angle
    assert determinism(np.column_stack([np.cos(turn), np.sin(turn)])) < 0.2
    rng = np.random.default_rng(3)
    # white noise: neighbours' successors are no better than random points (~1, > 0.75 for 100 points)
    assert all(determinism(rng.normal(size=(100, 3)), seed=s) > 0.75 for s in range(10))
    assert determinism(x) == determinism(x)


def test_determinism_needs_enough_points():
    with pytest.raises(ValueError, match="N >= 7"):
        determinism(np.zeros((6, 2)))
