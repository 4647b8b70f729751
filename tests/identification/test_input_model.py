"""The input as measured: at the true parameters a record of a sampled continuous moment fits to chi2 ~ N.

The records come from tests/measured_records.py (scipy's DOP853 with its own
event location driven by the continuous moment, then sampled and read
through sensors), not from the project's solver. At the true parameters and
the true start (rest at t = 0), the whitened residual over the angle's noise
variance is chi-square with N degrees of freedom: within a few sqrt(2N) of N.
"""

import math

import numpy as np
import pytest
from scipy import integrate

import measured_records as mr
from phaseplane.identification.input_model import input_model
from phaseplane.identification.simulator import simulate_input

SYSTEM = {"J": 0.2, "mu": 0.3, "k": 200.0, "alpha_0": 0.01, "M_TK0": 0.3, "M_TS0": 0.4}
OMEGA_0 = math.sqrt(SYSTEM["k"] / SYSTEM["J"])
NOISE = 0.01  # of the angle's amplitude


def record(omega_h, variant=4, two_sine=False, artefacts=(), duration=6.0):
    params = mr.variant(SYSTEM, variant)
    omega = 0.8 * OMEGA_0
    moment = (mr.two_sine((2.0, 1.0), (omega, 1.7 * omega), (0.0, 1.0)) if two_sine else mr.sine(3.0, omega))
    true = mr.motion(params, moment, omega_h / omega, duration)
    return mr.measure(true, [mr.white(NOISE), *artefacts], seed=1), params


def chi2_at_truth(rec, params, held=False, gaps=()):
    model = input_model(rec.time, rec.M, held=held, gaps=gaps)
    residual = simulate_input(params, model) - rec.alpha
    return float(residual @ residual) / (NOISE * rec.angle_amplitude) ** 2, model


@pytest.mark.parametrize("omega_h", [0.02, 0.05, 0.1])
@pytest.mark.parametrize("variant", [1, 4])
def test_true_parameters_fit_a_sampled_sine_to_chi2_about_n(omega_h, variant):
    rec, params = record(omega_h, variant)
    n = rec.time.size
    chi2, model = chi2_at_truth(rec, params)
    assert model.kind == "lines"
    assert abs(chi2 - n) < 4.0 * math.sqrt(2.0 * n), (chi2, n)
    if omega_h >= 0.05:  # the held rule, the model error the input model removes: far beyond the noise
        held, _ = chi2_at_truth(rec, params, held=True)
        assert held - n > 40.0 * math.sqrt(2.0 * n), (held, n)


@pytest.mark.parametrize("artefacts", [(), (mr.moment_noise(0.03),)], ids=["clean M", "3 % noise on M"])
def test_two_sines_with_and_without_noise_on_the_moment_column(artefacts):
    rec, params = record(0.05, two_sine=True, artefacts=artefacts)
    n = rec.time.size
    chi2, model = chi2_at_truth(rec, params)
    assert model.kind == "lines" and len(model.lines) == 2
    assert np.allclose(sorted(model.lines), [0.8 * OMEGA_0, 1.36 * OMEGA_0], rtol=1e-4)
    assert abs(chi2 - n) < 4.0 * math.sqrt(2.0 * n), (chi2, n)
    if artefacts:  # the noisy column itself, spline-interpolated, drives the model with its noise
        spline = input_model(rec.time, rec.M, held=False)
        assert spline.noise.kind != "none"


def test_a_gap_is_simulated_through_with_the_periodic_moment():
    rec, params = record(0.05, artefacts=(mr.gaps(1, 0.1),))
    from phaseplane.analysis.artefacts import find_gaps

    gaps = find_gaps(rec.time)
    assert len(gaps) == 1
    n = rec.time.size
    chi2, model = chi2_at_truth(rec, params, gaps=gaps)
    assert model.times.size > n and model.spans_gaps
    assert abs(chi2 - n) < 4.0 * math.sqrt(2.0 * n), (chi2, n)


def test_each_piece_has_the_curves_values_at_both_ends_and_its_integral():
    """A staircase of sines, which no sum of lines explains: the cubic spline's pieces, checked by quadrature."""
    from phaseplane.identification.design import design_input
    from scipy.interpolate import CubicSpline

    t, M = design_input(3.0, 2e-3)
    model = input_model(t, M)
    assert model.kind == "spline"
    spline = CubicSpline(t, M)
    for i in (0, 17, 700, t.size - 2):
        def piece(s, i=i):
            return model.amplitudes[i] * np.sin(model.omega * s + model.phases[i]) + model.offsets[i]
        assert piece(t[i]) == pytest.approx(M[i], abs=1e-12)
        assert piece(t[i + 1]) == pytest.approx(M[i + 1], abs=1e-12)
        assert integrate.quad(piece, t[i], t[i + 1], epsabs=1e-16)[0] == pytest.approx(
            spline.integrate(t[i], t[i + 1]), abs=1e-13)


def test_a_noisy_moment_no_lines_explain_is_smoothed():
    """A chirp (its frequency sweeping 1 to 5 Hz) with 2 % noise: smoothed to well within the noise."""
    t = 2e-3 * np.arange(2001)
    M = np.sin(2.0 * np.pi * (1.0 + t) * t)
    noisy = M + 0.02 * np.random.default_rng(3).standard_normal(t.size)
    model = input_model(t, noisy)
    assert model.kind == "smoothing"
    inner = slice(20, -20)  # a local fit's ends see one side only
    assert np.sqrt(np.mean((model.moment - M)[inner] ** 2)) < 0.4 * 0.02


def test_held_keeps_the_samples():
    t = np.linspace(0.0, 1.0, 101)
    M = np.sin(5.0 * t)
    model = input_model(t, M, held=True)
    assert model.kind == "held" and np.array_equal(model.offsets, M) and not np.any(model.amplitudes)
