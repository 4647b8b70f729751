"""exact.run_pieces: the solver driven by a sine and a constant per step, checked against scipy and the generator."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from phaseplane.model import exact

TABLE1 = (0.5, 0.5, 100.0, 0.01, 0.2, 0.25)


def pieces_run(params, omega, t, A, phi, C, start=(0.0, 0.0)):
    alpha = [0.0] * t.size
    done = exact.run_pieces(exact.model(*params), omega, *start, t.tolist(), list(A), list(phi), list(C), alpha)
    assert done == t.size
    return np.array(alpha)


def test_zero_amplitudes_are_the_held_input():
    rng = np.random.default_rng(1)
    t = 2e-3 * np.arange(1001)
    M = 0.6 * np.sin(7.0 * t) + 0.1 * rng.standard_normal(t.size)
    held = [0.0] * t.size
    exact.run_held(exact.model(*TABLE1), (0.0, 1.0, 0.0, 0.0), 0.003, -0.1, t.tolist(), M.tolist(), held)
    zeros = np.zeros(t.size)
    assert np.array_equal(pieces_run(TABLE1, 3.0, t, zeros, zeros, M, (0.003, -0.1)), held)


def test_one_sine_over_every_step_is_the_generator_sine():
    """The same sine given piece by piece and by the built-in generator: one motion (variant 4, sticking)."""
    t = 5e-3 * np.arange(801)
    omega, phi, amplitude = 2.0, 0.4, 0.9
    generator = [0.0] * t.size
    exact.run_held(exact.model(*TABLE1), (amplitude, omega, phi, 0.0), 0.0, 0.0, t.tolist(), [0.0] * t.size,
                   generator)
    ones = np.ones(t.size)
    pieces = pieces_run(TABLE1, omega, t, amplitude * ones, phi * ones, 0.0 * ones)
    assert np.max(np.abs(pieces - generator)) <= 1e-13
    assert np.count_nonzero(np.diff(pieces) == 0.0) > 20  # the premise: the wheel sticks


@pytest.mark.parametrize("omega_h", [0.05, 0.5])
def test_a_linear_system_follows_the_piecewise_moment_as_scipy_integrates_it(omega_h):
    """J a'' + mu a' + k a = A_i sin(omega t + phi_i) + C_i on each step, integrated by DOP853 step by step."""
    J, mu, k = 0.3, 0.2, 80.0
    h = 4e-3
    omega = omega_h / h
    rng = np.random.default_rng(2)
    t = h * np.arange(301)
    A, phi, C = rng.uniform(0.2, 1.0, t.size), rng.uniform(0.0, 6.3, t.size), rng.uniform(-0.5, 0.5, t.size)
    ours = pieces_run((J, mu, k, 0.0, 0.0, 0.0), omega, t, A, phi, C, (0.01, 0.2))
    y, expected = np.array([0.01, 0.2]), [0.01]
    for i in range(t.size - 1):
        def f(s, y, i=i):
            return [y[1], (A[i] * math.sin(omega * s + phi[i]) + C[i] - mu * y[1] - k * y[0]) / J]
        y = solve_ivp(f, (t[i], t[i + 1]), y, method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]
        expected.append(y[0])
    assert np.max(np.abs(ours - expected)) <= 1e-10 * np.max(np.abs(expected))
