import numpy as np
import pytest

from phaseplane.analysis.phase_portrait import phase_portrait


def uneven_times(n=400, seed=1):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.uniform(0.5e-3, 1.5e-3, n))


def test_given_velocity_is_returned_unchanged():
    t = np.linspace(0.0, 1.0, 11)
    a, ad = phase_portrait(t, np.sin(t), np.cos(t))
    np.testing.assert_array_equal(a, np.sin(t))
    np.testing.assert_array_equal(ad, np.cos(t))


def test_velocity_uses_the_actual_uneven_sample_times():
    # second-order differences on a non-uniform grid are exact for a quadratic
    t = uneven_times()
    _, ad = phase_portrait(t, 3.0 * t**2 - t)
    np.testing.assert_allclose(ad[1:-1], 6.0 * t[1:-1] - 1.0, rtol=0, atol=1e-9)


def test_velocity_of_a_sinusoid():
    omega, B = 14.142, 0.01
    t = np.linspace(0.0, 1.0, 10001)
    _, ad = phase_portrait(t, B * np.sin(omega * t))
    dt = t[1] - t[0]
    # central-difference truncation error B omega^3 dt^2 / 6
    bound = B * omega**3 * dt**2 / 6
    exact = B * omega * np.cos(omega * t[1:-1])
    np.testing.assert_allclose(ad[1:-1], exact, rtol=0, atol=1.01 * bound)


@pytest.mark.parametrize(
    "t, alpha, alpha_dot, message",
    [
        ([0.0, 1.0, 2.0], [0.0, 1.0], None, "alpha has 2 samples but t has 3"),
        ([0.0, 1.0], [0.0, 1.0], None, "at least 3 samples"),
        ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], None, "strictly increasing"),
        ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], None, "strictly increasing"),
        ([0.0, 1.0, np.inf], [0.0, 1.0, 2.0], None, "t contains non-finite"),
        ([0.0, 1.0, 2.0], [0.0, np.nan, 2.0], None, "alpha contains non-finite"),
        ([[0.0, 1.0, 2.0]], [0.0, 1.0, 2.0], None, "t must be 1-D"),
        ([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.0, 1.0], "alpha_dot has 2 samples"),
        ([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [0.0, np.nan, 1.0], "alpha_dot contains non-finite"),
    ],
)
def test_invalid_input_is_named(t, alpha, alpha_dot, message):
    with pytest.raises(ValueError, match=message):
        phase_portrait(t, alpha, alpha_dot)
