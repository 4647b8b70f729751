"""phaseplane.analysis.linear_model: eq. (17) against the textbook closed form of SPEC section 3."""

import math

import numpy as np
import pytest

from phaseplane.analysis.linear_model import damping_ratio, linear_response, natural_frequency

J, MU, K = 0.5, 0.5, 100.0  # Table 1


def closed_form(M_w0, omega):
    """Steady amplitude (rad) and lag (rad) from G0, omega_0, xi, r."""
    G0, omega_0, xi = 1 / K, math.sqrt(K / J), 0.5 * MU / math.sqrt(J * K)
    r = omega / omega_0
    return G0 * M_w0 / math.sqrt((1 - r**2) ** 2 + (2 * xi * r) ** 2), math.atan2(2 * xi * r, 1 - r**2)


@pytest.mark.parametrize("omega", [0.5, 1.0, 14.0, 30.0])
def test_linear_response_matches_closed_form(omega):
    gain, lag = linear_response(omega, J, MU, K)
    assert (2.0 * gain, lag) == pytest.approx(closed_form(2.0, omega), rel=1e-12)


def test_vectorised_and_derived_constants():
    omegas = np.array([0.5, 14.0])
    gains, lags = linear_response(omegas, J, MU, K)
    assert gains.shape == lags.shape == (2,)
    assert gains[1] == pytest.approx(linear_response(14.0, J, MU, K)[0], rel=1e-15)
    assert natural_frequency(J, K) == pytest.approx(14.142135623730951)  # SPEC: omega_0 = sqrt(200)
    assert damping_ratio(J, MU, K) == pytest.approx(0.0353553, rel=1e-5)  # SPEC: xi = 0.0354
