"""analyze on records with sensor artefacts: quantised encoders, low-pass noise, gaps, outliers, damaged rows, a
wheel that does not move. The records are a linear oscillator's closed form sampled, the artefacts put in here
with numpy; the numbers asserted come from the closed form (SPEC.md, variant 1)."""

import json
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from phaseplane.analysis.readings import analyze

J, MU, K, M0 = 0.5, 0.5, 100.0, 1.0


def linear(omega=3.0, periods=160, dt=5e-3, t_start=0.0):
    """Steady response of J a'' + mu a' + k a = M0 sin(omega t) (no transient): t, M, alpha, B, lag."""
    t = t_start + np.arange(0.0, periods * 2 * math.pi / omega, dt)
    response = M0 / complex(K - J * omega**2, MU * omega)
    B, lag = abs(response), -math.atan2(response.imag, response.real)
    return t, M0 * np.sin(omega * t), B * np.sin(omega * t - lag), B, lag


def test_a_quantised_encoder_reads_period_1_not_quasi_periodic():
    # the issue: 12 bits per revolution, a staircase of 1.5 mrad steps on a 10 mrad motion, 160 periods
    t, M, alpha, B, lag = linear()
    q = 2 * math.pi / 4096
    readings = analyze(t, M, q * np.round(alpha / q))
    assert readings["poincare"]["classification"] == "period-1"
    assert readings["noise"]["kind"] == "quantised"
    assert readings["noise"]["quantum"] == pytest.approx(q, rel=1e-9)
    assert readings["noise"]["sigma"] == pytest.approx(q / math.sqrt(12), rel=0.05)
    # the fit averages the staircase out
    assert readings["first_harmonic"]["amplitude"] == pytest.approx(B, rel=1e-2)


@pytest.mark.slow
def test_low_pass_noise_is_read_as_such_and_does_not_hide_the_period():
    # the issue: low-pass noise read 4-6 times low, then "too few periods"
    t, M, alpha, B, lag = linear(dt=2e-3)
    sigma, tau = 0.03 * B, 10.0  # correlation time 10 samples
    phi = math.exp(-1 / tau)
    w = np.random.default_rng(1).normal(0.0, sigma * math.sqrt(1 - phi**2), t.size)
    w[0] = np.random.default_rng(2).normal(0.0, sigma)
    readings = analyze(t, M, alpha + lfilter([1.0], [1.0, -phi], w))
    assert readings["noise"]["kind"] == "ar1"
    assert readings["noise"]["sigma"] == pytest.approx(sigma, rel=0.15)
    assert readings["noise"]["correlation_time"] == pytest.approx(tau * 2e-3, rel=0.5)
    assert readings["poincare"]["classification"] == "period-1"


def test_a_gap_is_reported_and_the_loop_area_is_that_of_complete_cycles():
    # the issue: 2 s missing biased the loop area by the missing fraction (-4.8 %)
    t, M, alpha, B, lag = linear(periods=40)
    keep = (t < 30.0) | (t > 32.0)
    readings = analyze(t[keep], M[keep], alpha[keep])
    assert [(round(g["start"], 9), round(g["length"], 9)) for g in readings["gaps"]] == [(29.995, 2.01)]
    assert readings["loop_area"] == pytest.approx(math.pi * M0 * B * math.sin(lag), rel=1e-4)
    assert readings["poincare"]["classification"] == "period-1"
    # the periods that hold the gap are not points of the map: two of the 40 are missing
    assert len(readings["poincare"]["points"]) == 38


def test_a_gap_near_the_start_is_not_taken_for_the_transient():
    t, M, alpha, B, lag = linear(periods=60)
    keep = (t < 3.0) | (t > 5.0)
    readings = analyze(t[keep], M[keep], alpha[keep])
    assert readings["t_transient"] < 3.0
    assert readings["poincare"]["classification"] == "period-1"


def test_an_outlier_of_1e308_is_left_out_and_reported():
    # the issue: exit 0 with B1 = 2e304 rad and "period-1"
    t, M, alpha, B, lag = linear(periods=30)
    alpha[1234] = 1e308
    readings = analyze(t, M, alpha)
    assert readings["warnings"] == [f"alpha: 1 outlier left out (t = {t[1234]:.6g} s)"]
    assert readings["left_out"] == {"alpha": [t[1234]]}
    assert readings["first_harmonic"]["amplitude"] == pytest.approx(B, rel=1e-9)
    assert readings["first_harmonic"]["phase"] == pytest.approx(lag, abs=1e-9)
    json.dumps(readings, allow_nan=False)


def test_rows_not_finite_are_left_out_and_reported():
    t, M, alpha, B, lag = linear(periods=30)
    alpha[[100, 200]] = np.nan
    M[300] = -np.inf
    readings = analyze(t, M, alpha)
    assert "alpha: 2 values not finite left out (t = 0.5, 1 s)" in readings["warnings"]
    assert "M_w: 1 value not finite left out (t = 1.5 s)" in readings["warnings"]
    assert readings["first_harmonic"]["amplitude"] == pytest.approx(B, rel=1e-9)


@pytest.mark.parametrize("angle", [0.0, 0.004])
def test_a_wheel_that_does_not_move_reads_so(angle):
    t, M, _, _, _ = linear(periods=20)
    readings = analyze(t, M, np.full(t.size, angle))
    strobe = readings["poincare"]
    assert strobe["classification"] == "undetermined"
    assert strobe["reason"].startswith("the wheel does not move: the angle stays at")
    assert readings["thd"] is None and readings["first_harmonic"] == {"amplitude": 0.0, "phase": None}
    assert readings["loop_area"] == 0.0 and readings["mean"] == pytest.approx(angle)
    json.dumps(readings, allow_nan=False)


def test_a_record_that_is_mostly_outliers_is_refused():
    t, M, alpha, B, lag = linear(periods=20)
    rng = np.random.default_rng(4)
    where = rng.choice(t.size, t.size * 6 // 10, replace=False)
    alpha[where] += 20 * B * rng.choice([-1.0, 1.0], where.size)
    with pytest.raises(ValueError, match="the record is mostly damage"):
        analyze(t, M, alpha)
