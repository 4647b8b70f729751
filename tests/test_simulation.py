"""phaseplane.simulation: parameters, excitation, noise, and simulate() through fmpy.

Expected values are computed here from the closed-form linear response, not
taken from the code under test.
"""

import math

import numpy as np
import pytest

from phaseplane.analysis.harmonics import first_harmonic
from phaseplane.noise import noise_sigma
from phaseplane.simulation import FREE_ALPHA_START, add_measurement_noise, model_parameters, run_segments, sinusoid

J, MU, K = 0.5, 0.5, 100.0  # Table 1
LINEAR = {"Luz": 0.0, "T_kin": 0.0, "T_stat": 0.0}
T = 2 * math.pi  # forcing period at Omega = 1 rad/s


def closed_form(M_w0, omega):
    """Steady amplitude (rad) and lag (rad) from G0, omega_0, xi, r."""
    G0, omega_0, xi = 1 / K, math.sqrt(K / J), 0.5 * MU / math.sqrt(J * K)
    r = omega / omega_0
    return G0 * M_w0 / math.sqrt((1 - r**2) ** 2 + (2 * xi * r) ** 2), math.atan2(2 * xi * r, 1 - r**2)


def test_table1_names_and_free_defaults():
    parameters, M_ext, noise = model_parameters({"K": 50, "Luz": 0, "np": 5e-10}, free=True)
    assert (parameters["k"], parameters["alpha_0"], parameters["M_w0"]) == (50.0, 0.0, 0.0)
    assert parameters["alpha_start"] == FREE_ALPHA_START and M_ext == 0.0
    assert noise_sigma(noise, 1e-3) == pytest.approx(math.sqrt(5e-10 / 1e-3))


@pytest.mark.parametrize("values, words", [({"Kk": 1}, "unknown parameter 'Kk'"),
                                           ({"np": -1e-9}, "noise power np = -1e-09 is not allowed: it must be a finite number >= 0"),
                                           ({"sigma": -1}, "noise sigma = -1.0 is not allowed: it must be a finite number >= 0"),
                                           ({"J": 0}, "J = 0.0 is not allowed")])
def test_bad_parameters(values, words):
    with pytest.raises(ValueError, match=words):
        model_parameters(values)


def test_forced_linear_run_and_sampled_input(runner):
    """Generator and M_ext input give the closed-form steady response; segments join seamlessly."""
    parameters = model_parameters(LINEAR)[0]
    segments = [(2 * T, T / 512), (40 * T, T / 64)]
    generated = run_segments(runner, parameters, segments)
    assert np.all(np.diff(generated["time"]) > 0)
    assert generated["time"][-1] == pytest.approx(40 * T)
    B, lag = closed_form(1.0, 1.0)
    amplitude, phase = first_harmonic(generated["time"], generated["alpha"], 1.0, t_transient=20 * T)
    assert (amplitude, phase) == pytest.approx((B, lag), rel=1e-7)
    external = run_segments(runner, {**parameters, "M_w0": 0.0}, segments, M_ext=sinusoid(1.0, 1.0))
    amplitude, phase = first_harmonic(external["time"], external["alpha"], 1.0, t_transient=20 * T)
    # Held input sampled at the step midpoints: no delay (sampling at the step
    # starts would lag by h/2 = 0.049 rad); the staircase's fundamental is
    # sinc(h/2) = 1 - 4e-4 of the sine, and its harmonics 63, 65 alias onto the
    # fundamental of the record sampled at h, both below 1e-3.
    assert amplitude == pytest.approx(B, rel=1e-3)
    assert phase == pytest.approx(lag, abs=1e-3)


def test_free_variant4_rests_in_band(runner):
    parameters = model_parameters({}, free=True)[0]
    record = run_segments(runner, parameters, [(5.0, 1e-3)])
    assert record["stuck"][-1]
    assert abs(record["alpha"][-1]) <= 0.01 + 0.2 / K  # alpha_0 + M_TS0/k, Table 1
    assert np.all(record["M_w"] == 0.0)


def test_measurement_noise_on_alpha_only():
    record = {"time": np.arange(20000) * 1e-3, "alpha": np.zeros(20000), "alpha_dot": np.ones(20000)}
    sigma = math.sqrt(5e-10 / 1e-3)
    noisy = add_measurement_noise(record, sigma, seed=3)
    assert noisy["alpha_dot"] is record["alpha_dot"] and np.all(record["alpha"] == 0)
    assert np.std(noisy["alpha"]) == pytest.approx(sigma, rel=4 * math.sqrt(1 / 20000))
    assert np.array_equal(noisy["alpha"], add_measurement_noise(record, sigma, seed=3)["alpha"])


# --- phaseplane.simulate: the API ------------------------------------------------

def test_simulate_is_the_fmu_through_fmpy(fmu_path):
    """The README's example: its alpha equals an fmpy run of the FMU to 1e-12 (same FMU, same grid)."""
    import fmpy

    import phaseplane as pp

    r = pp.simulate(fmu_path, t_stop=20, step=0.01, M_w0=1, omega=1)
    assert r.dtype.names[:3] == ("time", "M_w", "alpha") and r.shape == (2001,)
    reference = fmpy.simulate_fmu(str(fmu_path), stop_time=20.0, output_interval=0.01,
                                  start_values={"M_w0": 1.0, "omega": 1.0}, output=["alpha"])
    assert np.max(np.abs(r["alpha"] - reference["alpha"])) <= 1e-12
    assert np.max(np.abs(r["time"] - reference["time"])) <= 1e-12


def test_simulate_names_noise_and_input(fmu_path):
    import phaseplane as pp

    linear = pp.simulate(fmu_path, t_stop=40 * T, step=T / 64, **LINEAR)  # Table 1 names
    B, lag = closed_form(1.0, 1.0)
    assert first_harmonic(linear["time"], linear["alpha"], 1.0, t_transient=20 * T) == pytest.approx((B, lag),
                                                                                                  rel=1e-7)
    noisy = pp.simulate(fmu_path, t_stop=2.0, step=1e-3, noise={"np": 5e-10}, seed=4, **LINEAR)
    clean = pp.simulate(fmu_path, t_stop=2.0, step=1e-3, **LINEAR)
    assert np.std(noisy["alpha"] - clean["alpha"]) == pytest.approx(math.sqrt(5e-10 / 1e-3), rel=0.1)
    assert np.array_equal(noisy, pp.simulate(fmu_path, t_stop=2.0, step=1e-3, sigma=math.sqrt(5e-10 / 1e-3),
                                             seed=4, **LINEAR))
    steps = np.full(2000, 0.5)  # one value per step, held
    held = pp.simulate(fmu_path, t_stop=2.0, step=1e-3, M_ext=steps, M_w0=0.0)
    constant = pp.simulate(fmu_path, t_stop=2.0, step=1e-3, M_ext=0.5, M_w0=0.0)
    assert np.array_equal(held["alpha"], constant["alpha"]) and np.all(held["M_w"] == 0.5)


@pytest.mark.parametrize("kwargs, words", [({"Kk": 1}, "unknown parameter 'Kk'"),
                                           ({"J": -1}, r"J = -1.0 is not allowed.*must be finite and > 0"),
                                           ({"t_stop": 1.0, "step": 0.3}, "not a positive whole number of steps"),
                                           ({"noise": 1e-3, "np": 1e-9}, "noise is given twice")])
def test_simulate_refuses_bad_input(fmu_path, kwargs, words):
    import phaseplane as pp

    with pytest.raises(ValueError, match=words):
        pp.simulate(fmu_path, **kwargs)
