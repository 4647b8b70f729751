"""harness.experiment: parameters, excitation, noise, records in fmpy's CSV format.

Expected values are computed here from the closed-form linear response, not
taken from the code under test.
"""

import math

import numpy as np
import pytest
from fmpy.util import read_csv

from harness.experiment import (FREE_ALPHA_START, add_measurement_noise, linear_response, model_parameters,
                                noise_sigma, read_record, simulate, sinusoid, write_record)
from harness.harmonics import first_harmonic

J, MU, K = 0.5, 0.5, 100.0  # Table 1
LINEAR = {"Luz": 0.0, "T_kin": 0.0, "T_stat": 0.0}
T = 2 * math.pi  # forcing period at Omega = 1 rad/s


def closed_form(M_w0, omega):
    """Steady amplitude (rad) and lag (rad) from G0, omega_0, xi, r."""
    G0, omega_0, xi = 1 / K, math.sqrt(K / J), 0.5 * MU / math.sqrt(J * K)
    r = omega / omega_0
    return G0 * M_w0 / math.sqrt((1 - r**2) ** 2 + (2 * xi * r) ** 2), math.atan2(2 * xi * r, 1 - r**2)


def test_table1_names_and_free_defaults():
    parameters, M_ext, noise = model_parameters({"K": "50", "Luz": 0, "np": 5e-10}, free=True)
    assert (parameters["k"], parameters["alpha_0"], parameters["M_w0"]) == (50.0, 0.0, 0.0)
    assert parameters["alpha_start"] == FREE_ALPHA_START and M_ext == 0.0
    assert noise_sigma(noise, 1e-3) == pytest.approx(math.sqrt(5e-10 / 1e-3))


@pytest.mark.parametrize("values, words", [({"Kk": 1}, "unknown parameter 'Kk'"),
                                           ({"np": -1e-9}, "noise power np must be >= 0"),
                                           ({"sigma": -1}, "noise sigma must be >= 0"),
                                           ({"J": 0}, "J = 0.0 is not allowed")])
def test_bad_parameters(values, words):
    with pytest.raises(ValueError, match=words):
        model_parameters(values)


@pytest.mark.parametrize("omega", [0.5, 1.0, 14.0, 30.0])
def test_linear_response_matches_closed_form(omega):
    assert linear_response(J, MU, K, 2.0, omega) == pytest.approx(closed_form(2.0, omega), rel=1e-12)


def test_record_csv_is_fmpy_format(tmp_path):
    record = {"time": np.array([0.0, 0.1, 0.2]), "alpha": np.array([1 / 3, -2e-17, 5.0]),
              "stuck": np.array([True, False, True])}
    write_record(tmp_path / "r.csv", record)
    assert (tmp_path / "r.csv").read_text().splitlines()[0] == '"time","alpha","stuck"'
    by_fmpy = read_csv(tmp_path / "r.csv")
    ours = read_record(tmp_path / "r.csv", ["time", "stuck", "alpha"])
    assert list(ours) == ["time", "stuck", "alpha"]
    for name in record:
        assert np.array_equal(by_fmpy[name], record[name].astype(float))  # bit for bit
        assert np.array_equal(ours[name], record[name].astype(float))


def test_read_record_errors(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("t,M\n0,1\n1,2\n")
    with pytest.raises(ValueError, match=r"no column 'alpha'; the columns are 't', 'M'"):
        read_record(path, ["t", "M", "alpha"])
    path.write_text("t,M\n0,1\n2,2\n1,0\n")
    with pytest.raises(ValueError, match=r"not strictly increasing at data row 3 \(1.0 after 2.0\)"):
        read_record(path)


def test_forced_linear_run_and_sampled_input(runner):
    """Generator and M_ext input give the closed-form steady response; segments join seamlessly."""
    parameters = model_parameters(LINEAR)[0]
    segments = [(2 * T, T / 512), (40 * T, T / 64)]
    generated = simulate(runner, parameters, segments)
    assert np.all(np.diff(generated["time"]) > 0)
    assert generated["time"][-1] == pytest.approx(40 * T)
    B, lag = closed_form(1.0, 1.0)
    amplitude, phase = first_harmonic(generated["time"], generated["alpha"], 1.0, t_transient=20 * T)
    assert (amplitude, phase) == pytest.approx((B, lag), rel=1e-7)
    external = simulate(runner, {**parameters, "M_w0": 0.0}, segments, M_ext=sinusoid(1.0, 1.0))
    amplitude, phase = first_harmonic(external["time"], external["alpha"], 1.0, t_transient=20 * T)
    # Held input sampled at the step midpoints: no delay (sampling at the step
    # starts would lag by h/2 = 0.049 rad); the staircase's fundamental is
    # sinc(h/2) = 1 - 4e-4 of the sine, and its harmonics 63, 65 alias onto the
    # fundamental of the record sampled at h, both below 1e-3.
    assert amplitude == pytest.approx(B, rel=1e-3)
    assert phase == pytest.approx(lag, abs=1e-3)


def test_free_variant4_rests_in_band(runner):
    parameters = model_parameters({}, free=True)[0]
    record = simulate(runner, parameters, [(5.0, 1e-3)])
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
