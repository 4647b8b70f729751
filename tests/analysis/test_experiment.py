"""analysis.experiment: a simulated record beside its model, on records written here in closed form.

The forced record is the steady response of J a'' + mu a' + k a = A sin(w t)
and its energies, integrated by hand; the free one a stuck/moving sequence
whose resting band and stop time are read off by eye.
"""

import math

import numpy as np
import pytest

from phaseplane.analysis.experiment import energy_residual, forced_readings, free_readings

J, MU, K = 0.5, 0.8, 50.0
A, OMEGA = 2.0, 6.0


def _linear_record(t):
    """The steady linear response to A sin(OMEGA t) and its energy outputs, in closed form."""
    h = K - J * OMEGA**2
    B = A / math.hypot(h, MU * OMEGA)
    lag = math.atan2(MU * OMEGA, h)
    phase = OMEGA * t - lag
    alpha, alpha_dot = B * np.sin(phase), B * OMEGA * np.cos(phase)
    # int_0^t mu alpha_dot^2 and int_0^t M_w alpha_dot, term by term
    E_viscous = MU * (B * OMEGA) ** 2 * (t / 2 + (np.sin(2 * phase) - math.sin(-2 * lag)) / (4 * OMEGA))
    E_input = A * B * OMEGA * (t * math.sin(lag) / 2 + (math.cos(-lag) - np.cos(2 * OMEGA * t - lag)) / (4 * OMEGA))
    record = {"time": t, "M_w": A * np.sin(OMEGA * t), "alpha": alpha, "alpha_dot": alpha_dot,
              "E_kinetic": 0.5 * J * alpha_dot**2, "E_spring": 0.5 * K * alpha**2,
              "E_viscous": E_viscous, "E_input": E_input, "E_friction": np.zeros_like(t)}
    return record, B, lag


@pytest.fixture(scope="module")
def linear():
    t = np.arange(0.0, 30.0, 2e-3)
    return _linear_record(t)


def test_a_linear_record_lies_on_its_model_and_closes_its_energy_balance(linear):
    record, B, lag = linear
    out = forced_readings(record, {"J": J, "mu": MU, "k": K}, omega=OMEGA, t_transient=0.0, noise_sigma=0.0)
    model = out["linear_model"]
    assert model["forcing_amplitude"] == pytest.approx(A, rel=1e-6)
    assert model["amplitude"] == pytest.approx(B, rel=1e-6)
    assert model["phase"] == pytest.approx(lag, abs=1e-9)
    assert model["loop_area"] == pytest.approx(math.pi * A * B * math.sin(lag), rel=1e-6)
    assert out["ellipse_eq13_residual_rms"] < 1e-5
    assert out["energy_residual"] < 1e-9
    assert out["readings"]["omega"] == OMEGA and out["noise_sigma"] == 0.0


def test_a_response_off_the_linear_model_shows_in_the_eq13_residual(linear):
    record, B, lag = linear
    off = dict(record, alpha=1.2 * record["alpha"])  # 20 % larger than the model allows
    out = forced_readings(off, {"J": J, "mu": MU, "k": K}, omega=OMEGA, t_transient=0.0, noise_sigma=0.0)
    # (1.2 y / B s)^2 - 2 (1.2 y) w cos / (B A s^2) + (w / A s)^2 - 1 on the ellipse's points: mean over a period
    phase = np.linspace(0.0, 2 * math.pi, 100_001)[:-1]
    w, y = A * np.sin(phase + lag), B * np.sin(phase)
    s = math.sin(lag)
    expected = (1.2 * y / (B * s)) ** 2 - 2 * 1.2 * y * w * math.cos(lag) / (B * A * s**2) + (w / (A * s)) ** 2 - 1
    assert out["ellipse_eq13_residual_rms"] == pytest.approx(np.sqrt(np.mean(expected**2)), rel=1e-3)


def test_the_energy_residual_is_the_largest_imbalance_over_the_largest_energy(linear):
    record, _, _ = linear
    leak = 1e-3 * np.max(np.abs(record["E_input"]))  # a constant loss left out of the balance from t = 1 s on
    broken = dict(record, E_input=record["E_input"] + np.where(record["time"] >= 1.0, leak, 0.0))
    scale = np.max(np.abs(broken["E_input"]))  # the input's work is the largest energy here
    assert energy_residual(broken) == pytest.approx(leak / scale, rel=1e-6)


def test_no_energy_at_all_has_no_residual():
    zeros = {name: np.zeros(5) for name in ("E_input", "E_viscous", "E_friction", "E_kinetic", "E_spring")}
    assert energy_residual(zeros) == 0.0


def _free_record(stuck, alpha_end):
    t = np.arange(len(stuck)) * 0.5
    n = len(stuck)
    zeros = np.zeros(n)
    return {"time": t, "stuck": np.array(stuck), "alpha": np.linspace(0.1, alpha_end, n),
            "E_input": zeros, "E_viscous": zeros, "E_friction": zeros, "E_kinetic": zeros, "E_spring": zeros}


PARAMETERS = {"alpha_0": 0.01, "M_TS0": 0.2, "k": 10.0}  # resting band 0.01 + 0.2/10 = 0.03 rad


def test_a_free_motion_stuck_at_the_end_stopped_after_its_last_moving_sample():
    rest = free_readings(_free_record([0, 0, 0, 1, 0, 1, 1, 1], 0.025), PARAMETERS)["rest"]
    assert rest["t_stop"] == 2.5  # the sample after the last moving one (index 4, t = 2.0 s)
    assert rest["stuck_end"] and rest["inside_band"]
    assert rest["resting_band"] == pytest.approx(0.03)
    assert rest["alpha_end"] == pytest.approx(0.025)


def test_a_free_motion_still_moving_has_no_stop_time_and_one_outside_the_band_says_so():
    rest = free_readings(_free_record([0, 0, 1, 0], -0.05), PARAMETERS)["rest"]
    assert rest["t_stop"] is None and not rest["stuck_end"]
    assert not rest["inside_band"]


def test_a_motion_stuck_throughout_stopped_at_its_first_sample():
    assert free_readings(_free_record([1, 1, 1], 0.0), PARAMETERS)["rest"]["t_stop"] == 0.0
