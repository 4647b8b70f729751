"""The exact solver against known answers (fmu_src/README.md, Known answers), through the
built FMU driven by fmpy: closed forms, classical results and an independent
numerical reference."""

import functools
import math

import numpy as np
import pytest

from hybrid_reference import TABLE_1, VARIANTS, reference

T_END = 20.0
FINE = 1e-3  # s, the finest communication step tested
FREE = dict(M_w0=0.0, alpha_start=0.05)  # 5x the freeplay, well outside the resting band
EXPERIMENTS = {
    "free": (FREE, 0.0),
    "forced": ({}, 0.0),
    "generator-freeplay": (dict(luz_gen=0.3, alpha_start=0.02), 0.0),
    "M_ext": (dict(M_w0=0.5), 0.1),
}


def linear_constants(J=0.5, mu=0.5, k=100.0):
    """omega_0, xi, damped frequency of J a'' + mu a' + k a = M (eqs. 18-20)."""
    omega_0 = math.sqrt(k / J)
    xi = 0.5 * mu / math.sqrt(J * k)
    return omega_0, xi, omega_0 * math.sqrt(1.0 - xi * xi)


@functools.lru_cache(maxsize=None)
def _fine_reference(variant, experiment):
    """alpha every FINE s: one integration serves every communication step h that FINE divides (the
    integrator's dense output gives the samples, the same trajectory at any sample times)."""
    params, M_ext = EXPERIMENTS[experiment]
    t = FINE * np.arange(1, round(T_END / FINE) + 1)
    return reference({**VARIANTS[variant], **params}, t, M_ext)[0]


def _reference(variant, experiment, h):
    every = round(h / FINE)
    return _fine_reference(variant, experiment)[every - 1::every]


@pytest.mark.parametrize("h", [1e-3, 0.1])
@pytest.mark.parametrize("experiment", list(EXPERIMENTS))
@pytest.mark.parametrize("variant", [1, 2, 3, 4])
def test_matches_independent_reference_to_1e_9(runner, variant, experiment, h):
    params, M_ext = EXPERIMENTS[experiment]
    n = round(T_END / h)
    record = runner.run({**VARIANTS[variant], **params}, T_END, h, outputs=("alpha",),
                        M_ext=None if not M_ext else np.full(n, M_ext))
    assert np.max(np.abs(record["alpha"][1:] - _reference(variant, experiment, h))) <= 1e-9


@pytest.mark.parametrize("h", [1e-3, 0.1, 0.5])
def test_variant_1_free_closed_form(runner, h):
    omega_0, xi, omega_d = linear_constants()
    record = runner.run({**VARIANTS[1], **FREE}, T_END, h, outputs=("alpha", "alpha_dot"))
    t = record["time"]
    closed = 0.05 * np.exp(-xi * omega_0 * t) * (np.cos(omega_d * t) + xi * omega_0 / omega_d * np.sin(omega_d * t))
    assert np.max(np.abs(record["alpha"] - closed)) <= 1e-12


@pytest.mark.parametrize("omega", [1.0, 10.0, 14.0, 30.0])
def test_variant_1_forced_closed_form(runner, omega):
    """From rest: steady state B sin(omega t - lag) plus the homogeneous part
    that cancels it at t = 0; B and lag from G(j omega) of eq. (17)."""
    omega_0, xi, omega_d = linear_constants()
    r = omega / omega_0
    B = 0.01 / math.sqrt((1 - r * r) ** 2 + (2 * xi * r) ** 2)
    lag = math.atan2(2 * xi * r, 1 - r * r)
    record = runner.run({**VARIANTS[1], "omega": omega}, T_END, 1e-3, outputs=("alpha",))
    t = record["time"]
    c1 = B * math.sin(lag)
    c2 = (-B * omega * math.cos(lag) + xi * omega_0 * c1) / omega_d
    closed = B * np.sin(omega * t - lag) + np.exp(-xi * omega_0 * t) * (c1 * np.cos(omega_d * t) + c2 * np.sin(omega_d * t))
    assert np.max(np.abs(record["alpha"] - closed)) <= 1e-12


@pytest.mark.parametrize("r", [1.5, 2.0, 3.0])
def test_den_hartog_steady_amplitude(runner, r):
    """Den Hartog (1930): mu = 0, no freeplay, Coulomb friction F above
    resonance: X/(M_w0/k) = sqrt(V^2 - beta^2 U^2)."""
    omega_0, F, M_w0, k = math.sqrt(200.0), 0.2, 1.0, 100.0
    omega = r * omega_0
    V = 1 / abs(1 - r * r)
    U = math.sin(math.pi / r) / (r * (1 + math.cos(math.pi / r)))
    X = M_w0 / k * math.sqrt(V * V - (F / M_w0) ** 2 * U * U)
    n = 400  # samples per period
    record = runner.run(dict(TABLE_1, mu=0.0, alpha_0=0.0, M_TK0=F, M_TS0=F, omega=omega),
                        120 * 2 * math.pi / omega, 2 * math.pi / omega / n, outputs=("alpha", "stuck"))
    # The free transient has died out under friction alone after 100 periods.
    last = record["alpha"][-(n + 2):]
    assert not record["stuck"][-20 * n:].any()  # continuous motion, the theory's premise
    j = 1 + np.argmax(last[1:-1])
    y0, y1, y2 = last[j - 1:j + 2]
    peak = y1 + 0.125 * (y2 - y0) ** 2 / (2 * y1 - y0 - y2)  # vertex of the parabola through 3 samples
    assert peak == pytest.approx(X, rel=1e-5)


@pytest.mark.parametrize("A", [0.02, 0.05, 0.2])
def test_freeplay_period(runner, A):
    """Undamped, frictionless, free from A > alpha_0:
    T = 2 pi/omega_0 + 4 alpha_0/(omega_0 (A - alpha_0))."""
    omega_0, alpha_0 = math.sqrt(200.0), 0.01
    T = 2 * math.pi / omega_0 + 4 * alpha_0 / (omega_0 * (A - alpha_0))
    record = runner.run(dict(TABLE_1, mu=0.0, M_TK0=0.0, M_TS0=0.0, M_w0=0.0, alpha_start=A),
                        5.0, 1e-3, outputs=("alpha",))
    t, alpha = record["time"], record["alpha"]
    # Upward zero crossings lie inside the dead zone, where the motion is
    # uniform: linear interpolation between samples is exact there.
    i = np.flatnonzero((alpha[:-1] < 0) & (alpha[1:] >= 0))
    crossings = t[i] - alpha[i] * (t[i + 1] - t[i]) / (alpha[i + 1] - alpha[i])
    assert len(crossings) >= 3
    assert np.diff(crossings) == pytest.approx(T, rel=1e-10)


def test_coulomb_decay(runner):
    """mu = 0, no freeplay: turning points at t = n pi/omega_0, amplitude
    falling by 2 M_TK0/k per half cycle, motion stopping at the first turning
    point with |alpha| <= M_TS0/k."""
    omega_0, k, F, A0 = math.sqrt(200.0), 100.0, 0.2, 0.05
    half = math.pi / omega_0
    record = runner.run(dict(TABLE_1, mu=0.0, alpha_0=0.0, M_w0=0.0, alpha_start=A0),
                        40 * half, half / 64, outputs=("alpha", "stuck"))
    turning = record["alpha"][::64]
    expected = [A0]
    while abs(expected[-1]) > F / k:
        a = abs(expected[-1]) - 2 * F / k
        expected.append(-math.copysign(a, expected[-1]))
    n = len(expected)
    np.testing.assert_allclose(turning[:n], expected, rtol=0, atol=1e-12)
    assert np.all(turning[n:] == turning[n - 1])  # at rest for good
    assert record["stuck"][64 * (n - 1) + 1:].all() and not record["stuck"][:64 * (n - 1)].any()


@pytest.mark.parametrize("variant, band", [(3, 0.2 / 100), (4, 0.01 + 0.2 / 100)])
@pytest.mark.parametrize("alpha_start", [0.03, -0.07, 0.12])
def test_free_motion_ends_in_resting_band(runner, variant, band, alpha_start):
    record = runner.run({**VARIANTS[variant], "M_w0": 0.0, "alpha_start": alpha_start}, T_END, 1e-2,
                        outputs=("alpha", "alpha_dot", "stuck"))
    assert record["stuck"][-1] and record["alpha_dot"][-1] == 0.0
    assert abs(record["alpha"][-1]) <= band


ENERGIES = ("E_input", "E_kinetic", "E_spring", "E_viscous", "E_friction")


@pytest.mark.parametrize("h", [1e-4, 1e-3, 1e-2, 0.1, 0.5])
@pytest.mark.parametrize("experiment", ["free", "forced", "generator-freeplay"])
def test_energy_balance_at_every_output_point(runner, experiment, h):
    """Input work = change of kinetic and spring energy + viscous + friction
    losses, each integrated by the FMU separately."""
    params, _ = EXPERIMENTS[experiment]
    t_end = 2.0 if h < 1e-3 else T_END
    r = runner.run({**VARIANTS[4], **params}, t_end, h, outputs=ENERGIES)
    stored = r["E_kinetic"] + r["E_spring"]
    residual = r["E_input"] - (stored - stored[0]) - r["E_viscous"] - r["E_friction"]
    scale = max(np.max(np.abs(r[name])) for name in ENERGIES)
    assert np.max(np.abs(residual)) <= 1e-9 * scale
