import numpy as np
import pytest
from scipy.stats import norm

from phaseplane.analysis.poincare import (classify_map, distinct_points, period_test, poincare_map, read_map,
                                         resolution, strobe_periods)

OMEGA = 1.0
T = 2 * np.pi / OMEGA


def grid(periods, per_period=200):
    """Uniform record whose samples include every strobe instant 2 pi n / omega."""
    return np.linspace(0.0, periods * T, periods * per_period + 1)


def test_strobe_instants_and_shape():
    # x = t reads the strobe instants back exactly (linear interpolation is exact)
    rng = np.random.default_rng(2)
    t = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 20.3, 500)), [20.3]])
    phases = (0.0, 1.0, 2 * np.pi - 0.1)
    pm = poincare_map(t, t, 2 * t + 1, OMEGA, t_transient=3.0, phases=phases, t0=0.5)
    # instants 0.5 + 2 pi n + phase in [3, 20.3]: n = 1..3, 1..2, 0..2; common n = 1, 2
    expected = np.array([[0.5 + 2 * np.pi * n + ph for n in (1, 2)] for ph in phases])
    assert pm.shape == (3, 2, 2)
    np.testing.assert_allclose(pm[..., 0], expected, rtol=1e-13)
    np.testing.assert_allclose(pm[..., 1], 2 * expected + 1, rtol=1e-13)


def test_instant_on_the_last_sample_is_kept():
    t = grid(3)
    pm = poincare_map(t, t, t, OMEGA)
    np.testing.assert_allclose(pm[0, :, 0], [0.0, T, 2 * T, 3 * T], rtol=1e-12, atol=1e-12)


def test_period_one_map():
    t = grid(12)
    phases = (0.0, np.pi / 2)
    x, y = np.sin(OMEGA * t + 0.3), np.cos(OMEGA * t)
    pm = poincare_map(t, x, y, OMEGA, t_transient=2 * T, phases=phases)
    # periods 2..11 have both phases inside [2 T, 12 T]
    assert pm.shape == (2, 10, 2)
    for i, ph in enumerate(phases):
        point = [np.sin(0.3 + ph), np.cos(ph)]
        np.testing.assert_allclose(pm[i], np.tile(point, (10, 1)), atol=1e-12)
    result = classify_map(pm[0])
    assert (result["classification"], result["period"], result["distinct"]) == ("period-1", 1, 1)


@pytest.mark.parametrize("p", [2, 3, 5])
def test_subharmonic_maps(p):
    # components at omega/p repeat every p forcing periods
    t = grid(10 * p)
    x = np.cos(OMEGA * t / p)
    y = np.sin(OMEGA * t) + 0.5 * np.sin(OMEGA * t / p + 0.7)
    pm = poincare_map(t, x, y, OMEGA)[0]
    n = np.arange(pm.shape[0])
    np.testing.assert_allclose(pm[:, 0], np.cos(2 * np.pi * n / p), atol=1e-12)
    result = classify_map(pm)
    assert (result["classification"], result["period"], result["distinct"]) == (f"period-{p}", p, p)


def test_period_beyond_max_period_is_undetermined_and_says_so():
    turn = 2 * np.pi * np.arange(50) / 5
    pm = np.column_stack([np.cos(turn), np.sin(turn)])  # 5 separate points
    result = classify_map(pm, max_period=4)
    assert (result["classification"], result["period"]) == ("undetermined", None)
    assert result["reason"] == "period above max_period: periodic with period 5 > 4"
    assert classify_map(pm)["period"] == 5


def test_quasi_periodic_map():
    # irrational frequency ratio: the map points never repeat, they fill a circle
    t = grid(200, 64)
    pm = poincare_map(t, np.cos(np.sqrt(2) * OMEGA * t), np.sin(np.sqrt(2) * OMEGA * t), OMEGA)[0]
    np.testing.assert_allclose(np.hypot(pm[:, 0], pm[:, 1]), 1.0, atol=1e-3)
    result = classify_map(pm)
    assert result == result | {"classification": "quasi-periodic", "period": None, "spread": None, "reason": ""}
    assert result["distinct"] == 201
    assert result["chaos_01"] < 0.1 and result["determinism"] < 0.1


def test_short_quasi_periodic_map_is_undetermined_for_want_of_periods():
    t = grid(60)
    pm = poincare_map(t, np.cos(np.sqrt(2) * OMEGA * t), np.sin(np.sqrt(2) * OMEGA * t), OMEGA)[0]
    result = classify_map(pm)
    assert (result["classification"], result["chaos_01"]) == ("undetermined", None)
    assert result["reason"].startswith("too few periods: ") and "61 periods" in result["reason"]


def noisy_record(sigma, periods, subharmonic=1, seed=11):
    rng = np.random.default_rng(seed)
    t = grid(periods, 50)
    M_w = np.sin(OMEGA * t)
    alpha = 0.01 * np.sin(OMEGA * t - 0.3) + 0.004 * np.cos(OMEGA * t / subharmonic)
    return t, M_w, alpha + rng.normal(0.0, sigma, t.size)


def test_noisy_period_one_map_is_a_cloud_of_the_noise_spread():
    sigma = 7.1e-4  # the paper's noise power at Ts = 1 ms (SPEC section 1)
    t, M_w, alpha = noisy_record(sigma, 500)
    pm = poincare_map(t, M_w, alpha, OMEGA)[0]
    assert np.ptp(pm[:, 1]) > 4 * sigma  # a cloud, not a point
    # noise ignored: no period, and the cloud follows no rule
    ignored = classify_map(pm)
    assert ignored["classification"] == "undetermined" and "no deterministic rule" in ignored["reason"]
    result = classify_map(pm, noise_sigma=(0.0, sigma))
    assert (result["classification"], result["distinct"]) == ("period-1", 1)
    assert result["spread"][0] < 1e-12
    assert result["spread"][1] == pytest.approx(sigma, rel=0.2)
    # the Gaussian extreme of the difference of two points, at a false alarm of 1e-6 over the 2 N values
    z = norm.isf(1e-6 / (2 * pm.size))
    assert result["tolerance"][1] == pytest.approx(z * np.sqrt(2) * sigma, rel=1e-5)  # + the rounding floor


def test_spread_is_the_pooled_deviation_about_the_orbit():
    # period 1 within the tolerance 6 sqrt(2) * 1: y = 0..3 about its mean 1.5,
    # sum of squares 5 over N - p = 3 degrees of freedom
    pts = np.column_stack([np.full(4, 2.0), np.arange(4.0)])
    result = classify_map(pts, noise_sigma=1.0)
    assert result["period"] == 1
    np.testing.assert_allclose(result["spread"], [0.0, np.sqrt(5 / 3)], rtol=1e-14)


def test_noisy_period_two_map():
    sigma = 2e-4
    t, M_w, alpha = noisy_record(sigma, 400, subharmonic=2)
    result = classify_map(poincare_map(t, M_w, alpha, OMEGA)[0], noise_sigma=sigma)
    assert (result["classification"], result["distinct"]) == ("period-2", 2)
    assert result["spread"][1] == pytest.approx(sigma, rel=0.2)


def test_distinct_points_centres_and_counts():
    centres = np.array([[1.0, 0.5], [-1.0, 0.0], [0.0, -2.0]])
    offsets = np.array([[0.0, 0.0], [0.01, -0.02], [-0.03, 0.01], [0.02, 0.02]])
    order = [0, 1, 0, 2, 1, 0, 2, 0, 1, 2, 1, 0]
    pts = np.array([centres[c] + offsets[i % 4] for i, c in enumerate(order)])
    got, counts = distinct_points(pts, 0.1)
    expected = np.array([pts[np.array(order) == c].mean(axis=0) for c in range(3)])
    np.testing.assert_allclose(got, expected, atol=1e-14)
    np.testing.assert_array_equal(counts, [5, 4, 3])


def test_distinct_points_does_not_depend_on_order():
    rng = np.random.default_rng(4)
    pts = np.concatenate([rng.normal(0.0, 0.1, (50, 2)), rng.normal(3.0, 0.1, (30, 2))])
    a_centres, a_counts = distinct_points(pts, 1.0)
    b_centres, b_counts = distinct_points(pts[rng.permutation(80)], 1.0)
    key_a, key_b = np.argsort(a_centres[:, 0]), np.argsort(b_centres[:, 0])
    np.testing.assert_allclose(a_centres[key_a], b_centres[key_b], atol=1e-12)
    np.testing.assert_array_equal(a_counts[key_a], [50, 30])
    np.testing.assert_array_equal(b_counts[key_b], [50, 30])


@pytest.mark.parametrize("step, clusters", [(0.9, 1), (1.1, 20)])
def test_single_linkage_chains(step, clusters):
    # each point within tol of the next links a chain far longer than tol
    pts = np.column_stack([step * np.arange(20), np.zeros(20)])
    assert len(distinct_points(pts, 1.0)[1]) == clusters


def test_per_axis_tolerance():
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
    _, counts = distinct_points(pts, (1.0, 0.1))
    np.testing.assert_array_equal(counts, [2, 1])
    assert len(distinct_points(pts, 0.0)[1]) == 3


def strobe(omega=OMEGA, **kwargs):
    """poincare_map of a two-period record of x = y = t."""
    t = grid(2)
    return poincare_map(t, t, t, omega, **kwargs)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: strobe(t_transient=1.5 * T, phases=(0.0, 3.0)), "no forcing period"),
        (lambda: poincare_map(grid(2), grid(2)[:-1], grid(2), OMEGA), "x has 400 samples"),
        (lambda: strobe(omega=-1.0), "omega = .* is not allowed: it must be a finite number > 0"),
        (lambda: strobe(phases=(np.nan,)), "phases contains non-finite"),
        (lambda: strobe(t0=np.inf), "t0 = .* is not allowed: it must be a finite number"),
        (lambda: distinct_points(np.zeros(4), 1.0), "shape \\(N, D\\)"),
        (lambda: distinct_points(np.zeros((4, 3)), (1.0, 2.0)), "tol = .* is not allowed"),
        (lambda: distinct_points([[0.0, np.nan]], 1.0), "non-finite"),
        (lambda: distinct_points(np.zeros((4, 2)), -1.0), "tol = .* is not allowed"),
        (lambda: distinct_points(np.zeros((4, 2)), (1.0, 2.0, 3.0)), "tol = .* is not allowed"),
        (lambda: classify_map(np.zeros((1, 2))), "at least 2 points"),
        (lambda: classify_map(np.zeros((4, 2)), noise_sigma=-1.0), "noise_sigma = .* is not allowed"),
        (lambda: classify_map(np.zeros((4, 2)), max_period=0), "max_period = .* is not allowed"),
        (lambda: classify_map(np.zeros((4, 2)), rtol=-1e-6), "rtol = .* is not allowed: it must be a finite number >= 0"),
        (lambda: classify_map(np.zeros((4, 2)), atol=np.nan), "atol = .* is not allowed"),
    ],
)
def test_errors(call, message):
    with pytest.raises(ValueError, match=message):
        call()


# --- the reading of state vectors: read_map and its tests ---------------------------------

def test_two_clouds_closer_than_one_points_noise_are_resolved_by_the_sum():
    # period-2 whose clouds are 0.8 sigma apart in each of 16 phases: no single return shows it
    rng = np.random.default_rng(5)
    sigma, m = 1.0, 200
    orbit = np.where(np.arange(m) % 2, 0.4, -0.4)[:, None] * np.ones((1, 16))
    points = orbit + rng.normal(0.0, sigma, (m, 16))
    noise = np.full(points.shape, sigma)
    assert period_test(points, noise, np.zeros(points.shape), 2)[0]
    assert not period_test(points, noise, np.zeros(points.shape), 1)[0]
    assert read_map(points, noise, amplitude=10.0)["classification"] == "period-2"


def test_a_quasi_periodic_near_return_creeps_and_is_no_period():
    # a circle turned by the golden angle returns within 0.2 rad after 13 turns, then creeps on
    turn = 2 * np.pi * np.arange(300) * (np.sqrt(5) - 1) / 2
    points = np.column_stack([np.cos(turn), np.sin(turn)])
    noise = np.full(points.shape, 0.1)  # hides one return's 0.2 departure, not 20 of them
    assert not period_test(points, noise, np.zeros(points.shape), 13)[0]
    assert read_map(points, noise)["classification"] == "quasi-periodic"


def test_a_transient_spiralling_at_half_a_turn_is_not_period_two():
    # exact data settling by 0.5^n with alternating sign: every return two periods on is closer than
    # one period on, but the two "clouds" are one point
    n = np.arange(60)
    points = (1.0 + 1e-3 * (-0.5) ** n)[:, None] * np.ones((1, 4))
    assert read_map(points[:12])["classification"] != "period-2"
    assert read_map(points[40:])["classification"] == "period-1"  # settled below RTOL


def test_noise_too_large_for_a_periodic_reading():
    rng = np.random.default_rng(6)
    points = rng.normal(0.0, 1.0, (60, 8))  # a motion of amplitude 0.5 under noise of 1
    reading = read_map(points, np.ones(points.shape), amplitude=0.5)
    assert reading["classification"] == "undetermined" and reading["reason"].startswith("noise too large: ")
    # the smallest departure the test would see, against a Monte Carlo of the sum-of-squares test
    smallest = resolution(np.ones(points.shape), 1)
    seen = [not period_test(rng.normal(0.0, 1.0, (60, 8)) + 2 * smallest * np.where(np.arange(60) % 2, 1, -1)[:, None]
                            / 2, np.ones((60, 8)), np.zeros((60, 8)), 1)[0] for _ in range(20)]
    assert all(seen)


def test_strobe_periods_bound_their_interpolation_error_and_the_drift_of_an_estimated_omega():
    t = np.arange(0.0, 40 * T, 0.0737)  # a step that does not divide the period
    x = np.sin(OMEGA * t) + 0.3 * np.abs(np.sin(OMEGA * t))  # kinks twice a period
    times, values, noise, error = strobe_periods(t, x, OMEGA, per_period=16)
    exact = np.sin(OMEGA * times) + 0.3 * np.abs(np.sin(OMEGA * times))
    assert times.shape == values.shape == (40, 16) and np.all(noise == 0)  # the last period ends after 39 T + 15 T/16
    assert np.all(np.abs(values - exact) <= error + 1e-15)
    # an omega known to 1e-6 rad/s: instants 20 periods from the middle may be 3 * 20 T * 1e-6 / omega off
    drifted = strobe_periods(t, x, OMEGA, per_period=16, omega_stderr=1e-6)[3]
    assert np.max(drifted - error) == pytest.approx(3 * 20 * T * 1e-6 * 1.3, rel=0.1)
