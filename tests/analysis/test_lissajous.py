import numpy as np
import pytest

from phaseplane.analysis.lissajous import (
    ellipse_area,
    ellipse_eq13,
    ellipse_eq13_residual,
    lissajous,
    loop_area,
    loop_area_per_cycle,
    steady_window,
)

# Table 1 pendulum, linear variant
J, MU, K = 0.5, 0.5, 100.0
OMEGA_0 = np.sqrt(K / J)
XI = 0.5 * MU / np.sqrt(J * K)


def steady_state(M_w0, omega):
    """Amplitude B [rad] and lag [rad] of J a'' + mu a' + k a = M_w0 sin(omega t)."""
    r = omega / OMEGA_0
    B = (M_w0 / K) / np.sqrt((1 - r**2) ** 2 + (2 * XI * r) ** 2)
    return B, np.arctan2(2 * XI * r, 1 - r**2)


def response_from_rest(t, M_w0, omega):
    """Closed-form alpha(t) from alpha(0) = alpha'(0) = 0: transient + steady state."""
    B, lag = steady_state(M_w0, omega)
    decay = XI * OMEGA_0
    omega_d = OMEGA_0 * np.sqrt(1 - XI**2)
    c1 = B * np.sin(lag)  # cancels alpha_p(0) = -B sin(lag)
    c2 = (decay * c1 - B * omega * np.cos(lag)) / omega_d  # cancels alpha_p'(0)
    transient = np.exp(-decay * t) * (c1 * np.cos(omega_d * t) + c2 * np.sin(omega_d * t))
    return B * np.sin(omega * t - lag) + transient


def polygon_factor(m):
    """Area of the regular m-gon inscribed in the unit circle, divided by pi."""
    return m / 2 * np.sin(2 * np.pi / m) / np.pi


def test_response_from_rest_is_a_solution():
    # guards the closed form the other tests rely on
    M_w0, omega = 1.0, 12.0
    t = np.linspace(0.0, 2.0, 200001)
    a = response_from_rest(t, M_w0, omega)
    assert abs(a[0]) < 1e-15
    ad = np.gradient(a, t)
    assert abs(ad[0]) < 1e-6
    add = np.gradient(ad, t)
    lhs = J * add + MU * ad + K * a
    np.testing.assert_allclose(lhs[5:-5], M_w0 * np.sin(omega * t[5:-5]), atol=1e-5)


def test_steady_window_takes_the_last_whole_periods():
    omega = 2.0
    T = 2 * np.pi / omega
    t = np.linspace(0.0, 10.5 * T, 2101)  # 200 samples per period
    mask = steady_window(t, 0.3 * T, omega)
    # floor(10.5 - 0.3) = 10 periods ending at 10.5 T
    assert mask.sum() == 2001
    assert np.all(mask[-2001:])
    np.testing.assert_allclose(t[mask][0], 0.5 * T, rtol=1e-12)


def test_a_record_of_exactly_n_periods_is_kept_whole():
    omega = 1.0
    t = np.linspace(0.0, 5 * 2 * np.pi, 1001)
    assert steady_window(t, 0.0, omega).all()


def test_window_on_a_grid_not_aligned_with_the_period():
    omega = 1.0
    t = np.arange(0.0, 20.0, 1e-2)  # T = 2 pi is not a multiple of dt
    inside = t[steady_window(t, 0.0, omega)]
    span = inside[-1] - inside[0]
    assert 3 * 2 * np.pi - 1e-2 < span <= 3 * 2 * np.pi


def test_lissajous_returns_the_window_samples():
    omega = 2.0
    T = 2 * np.pi / omega
    t = np.linspace(0.0, 3.5 * T, 701)
    M_w, alpha = np.sin(omega * t), np.cos(3 * t)
    w, y = lissajous(t, M_w, alpha, omega, t_transient=0.2 * T)
    keep = t >= 0.5 * T - 1e-12  # 3 periods back from 3.5 T
    np.testing.assert_array_equal(w, M_w[keep])
    np.testing.assert_array_equal(y, alpha[keep])


@pytest.mark.parametrize(
    "x, y, area",
    [
        ([0, 1, 1, 0], [0, 0, 1, 1], 1.0),  # unit square, counter-clockwise
        ([0, 0, 1, 1], [0, 1, 1, 0], -1.0),  # clockwise
        ([0, 2, 0], [0, 0, 3], 3.0),  # right triangle, legs 2 and 3
        ([1, 2, 2, 1], [0, 0, 1, 1], 1.0),  # off the axis: the closing segment counts
        ([0, 1, 1, 0, 0], [0, 0, 1, 1, 0], 1.0),  # explicitly closed: same
    ],
)
def test_loop_area_of_polygons(x, y, area):
    assert loop_area(x, y) == pytest.approx(area, abs=1e-15)


def test_loop_area_over_n_periods_is_n_times_the_cycle():
    A, B, lag, m = 1.0, 0.02, 0.7, 100
    theta = np.linspace(0.0, 3 * 2 * np.pi, 3 * m + 1)
    area = loop_area(A * np.sin(theta), B * np.sin(theta - lag))
    assert area == pytest.approx(3 * np.pi * A * B * np.sin(lag) * polygon_factor(m), rel=1e-12)


@pytest.mark.parametrize(
    "A, B, lag", [(1.0, 0.01, 0.3), (2.0, 5.0, 2.5), (1.0, 1.0, np.pi / 2), (0.5, 0.1, -0.4)]
)
def test_ellipse_points_satisfy_eq13_and_enclose_its_area(A, B, lag):
    n = 401
    w, y = ellipse_eq13(A, B, lag, n=n)
    assert w.shape == y.shape == (n,)
    assert (w[0], y[0]) == pytest.approx((w[-1], y[-1]), abs=1e-14)
    np.testing.assert_allclose(ellipse_eq13_residual(w, y, A, B, lag), 0.0, atol=1e-10)
    # the n - 1 distinct points are an affine image of a regular polygon
    area = np.pi * A * B * np.sin(lag) * polygon_factor(n - 1)
    assert loop_area(w, y) == pytest.approx(area, rel=1e-12)


def test_eq13_residual_inside_on_and_outside():
    A, B, lag = 1.0, 0.5, 0.8
    assert ellipse_eq13_residual(0.0, 0.0, A, B, lag) == pytest.approx(-1.0)
    w, y = ellipse_eq13(A, B, lag, n=50)
    assert np.all(ellipse_eq13_residual(0.9 * w, 0.9 * y, A, B, lag) < 0)
    assert np.all(ellipse_eq13_residual(1.1 * w, 1.1 * y, A, B, lag) > 0)


def test_eq13_residual_of_a_circle():
    # paper: lag = pi/2 and B = A is a circle of radius A
    w, y = np.array([0.3, -2.0, 1.2]), np.array([0.4, 0.0, 1.6])
    residual = ellipse_eq13_residual(w, y, 2.0, 2.0, np.pi / 2)
    np.testing.assert_allclose(residual, (w**2 + y**2) / 4 - 1)


@pytest.mark.parametrize(
    "A, B, lag, area",
    [
        (2.0, 3.0, np.pi / 2, 6 * np.pi),
        (1.0, 1.0, np.pi / 6, np.pi / 2),
        (1.0, 2.0, -np.pi / 2, -2 * np.pi),  # a lead: the loop turns clockwise
    ],
)
def test_ellipse_area(A, B, lag, area):
    assert ellipse_area(A, B, lag) == pytest.approx(area, rel=1e-14)


@pytest.mark.parametrize("omega", [1.0, 12.0, 14.142, 30.0])
def test_linear_pendulum_loop_is_the_viscous_loss(omega):
    # steady state after the transient has died (exp(-xi omega_0 t) < 1e-8)
    M_w0 = 1.0
    T = 2 * np.pi / omega
    periods = int(np.ceil(40.0 / T)) + 3
    t = np.linspace(0.0, periods * T, periods * 400 + 1)
    alpha = response_from_rest(t, M_w0, omega)
    M_w = M_w0 * np.sin(omega * t)
    B, lag = steady_state(M_w0, omega)
    per_cycle = loop_area_per_cycle(t, M_w, alpha, omega, t_transient=38.0)
    # energy dissipated by mu over a cycle of B sin(omega t - lag): pi mu omega B^2
    viscous = np.pi * MU * omega * B**2
    assert per_cycle == pytest.approx(viscous * polygon_factor(400), rel=1e-7)
    assert per_cycle == pytest.approx(ellipse_area(M_w0, B, lag) * polygon_factor(400), rel=1e-7)
    w, y = lissajous(t, M_w, alpha, omega, t_transient=38.0)
    np.testing.assert_allclose(ellipse_eq13_residual(w, y, M_w0, B, lag), 0.0, atol=1e-6)


def test_including_the_transient_changes_the_loop():
    # guards the previous test: the window does matter
    omega, M_w0 = 12.0, 1.0
    T = 2 * np.pi / omega
    t = np.linspace(0.0, 3 * T, 3 * 400 + 1)
    alpha = response_from_rest(t, M_w0, omega)
    B, _ = steady_state(M_w0, omega)
    early = loop_area_per_cycle(t, M_w0 * np.sin(omega * t), alpha, omega)
    assert abs(early / (np.pi * MU * omega * B**2) - 1) > 0.1


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(t_transient=20.0), "no whole forcing period"),
        (dict(omega=0.0), "omega = .* is not allowed: it must be a finite number > 0"),
        (dict(omega=-1.0), "omega = .* is not allowed: it must be a finite number > 0"),
        (dict(t_transient=np.nan), "t_transient = .* is not allowed: it must be a finite number"),
    ],
)
def test_steady_window_errors(kwargs, message):
    args = dict(t=np.linspace(0.0, 20.0, 101), t_transient=0.0, omega=1.0) | kwargs
    with pytest.raises(ValueError, match=message):
        steady_window(**args)


def test_lissajous_errors():
    t = np.linspace(0.0, 20.0, 101)
    with pytest.raises(ValueError, match="alpha has 100 samples but t has 101"):
        lissajous(t, np.sin(t), np.sin(t[:-1]), 1.0)
    with pytest.raises(ValueError, match="M_w contains non-finite"):
        loop_area_per_cycle(t, np.full(101, np.nan), np.sin(t), 1.0)


def test_loop_area_errors():
    with pytest.raises(ValueError, match="alpha has 2 samples but M_w has 3"):
        loop_area([0, 1, 2], [0, 1])
    with pytest.raises(ValueError, match="at least 3"):
        loop_area([0, 1], [0, 1])


@pytest.mark.parametrize(
    "A, B, lag, message",
    [
        (1.0, 1.0, 0.0, "sin\\(lag\\) = 0"),
        (1.0, 1.0, np.pi, "sin\\(lag\\) = 0"),
        (0.0, 1.0, 0.5, "A = .* is not allowed: it must be a finite number > 0"),
        (1.0, -1.0, 0.5, "B = .* is not allowed: it must be a finite number > 0"),
        (1.0, 1.0, np.inf, "lag = .* is not allowed: it must be a finite number"),
    ],
)
def test_eq13_residual_errors(A, B, lag, message):
    with pytest.raises(ValueError, match=message):
        ellipse_eq13_residual(0.0, 0.0, A, B, lag)


def test_ellipse_errors():
    with pytest.raises(ValueError, match="n = .* is not allowed: it must be an integer >= 3"):
        ellipse_eq13(1.0, 1.0, 0.5, n=2)
    with pytest.raises(ValueError, match="A = .* is not allowed: it must be a finite number"):
        ellipse_area(np.nan, 1.0, 0.5)
