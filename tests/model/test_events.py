"""first_zero: every zero of the pendulum's event functions found, in order, wherever the sampling grid lies."""

import math

import pytest

from phaseplane.model.events import DISTANCE, MARGIN, VELOCITY, bisect, event_function, first_zero
from phaseplane.model.linear_ode import segment

# Undamped free motion y = cos(tau), J = K = 1: velocity -sin(tau), zero at multiples of pi.
FREE = segment(1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def data(seg=FREE, offset=0.0, edge=0.0, A=0.0, C=0.0, omega=0.0, M_S=0.0):
    return (seg, 0.0, offset, edge, A, C, omega, 0.0, M_S)


def zero(kind, constants, t0, t1, sign, spacing, origin, strict=False):
    """The event time of first_zero, None for none (the slope at t0 from the event function)."""
    t, _ = first_zero(kind, constants, t0, event_function(kind, constants, t0)[1], t1, sign, spacing, origin,
                      strict)
    return None if t == math.inf else t


def test_bisect_converges_to_the_last_digit():
    # alpha = 0.5 + cos(tau) reaches the edge 0.5 + cos(1) at tau = 1, moving down.
    constants = data(offset=0.5, edge=0.5 + math.cos(1.0))
    t = bisect(DISTANCE, constants, 0, 1.0, False, 0.5, 2.0)
    assert t == pytest.approx(1.0, abs=4e-16) and event_function(DISTANCE, constants, t)[0] <= 0.0


@pytest.mark.parametrize("t0", [0.5, 1.0, 2.9])
def test_first_stop_after_t0(t0):
    # velocity -sin(tau) < 0: moving in direction -1 until tau = pi
    assert zero(VELOCITY, data(), t0, 10.0, -1.0, 0.1, 0.0) == pytest.approx(math.pi, abs=1e-15)


def test_positive_sign_finds_the_next_stop():
    assert zero(VELOCITY, data(), 3.5, 10.0, 1.0, 0.1, 0.0) == pytest.approx(2 * math.pi, abs=1e-15)


def test_none_when_no_zero_in_the_interval_and_the_function_at_its_end():
    t, last = first_zero(VELOCITY, data(), 0.5, -math.cos(0.5), 3.0, -1.0, 0.1, 0.0, False)
    assert t == math.inf
    assert last == pytest.approx((-math.sin(3.0), -math.cos(3.0), math.cos(3.0)), abs=1e-15)


# A stuck wheel under M_net = sin(t) with threshold M_S: breaks away where |sin t| first exceeds it.
def test_a_dip_through_zero_between_two_samples_is_found():
    """M_S = cos(1e-3): M_S^2 - sin^2 is negative only on (pi/2 - 1e-3, pi/2 + 1e-3), inside one grid cell."""
    constants = data(A=1.0, omega=1.0, M_S=math.cos(1e-3))
    assert zero(MARGIN, constants, 0.0, 5.0, 1.0, 0.5, 0.25, strict=True) == pytest.approx(
        math.pi / 2 - 1e-3, abs=1e-12)


def test_a_dip_that_stays_positive_is_no_event():
    assert zero(MARGIN, data(A=1.0, omega=1.0, M_S=1.0 + 1e-6), 0.0, 5.0, 1.0, 0.5, 0.25, strict=True) is None


def test_strict_ignores_a_touch_of_zero():
    # M_net = 0.5 + 0.5 sin(t) reaches M_S = 1 exactly at t = pi/2 and goes back.
    constants = data(A=0.5, C=0.5, omega=1.0, M_S=1.0)
    # sin rounds to 1 within about 1e-8 of its peak: the touch is the first of those floats
    assert zero(MARGIN, constants, 0.0, math.pi / 2, 1.0, 0.3, 0.0) == pytest.approx(math.pi / 2, abs=3e-8)
    assert zero(MARGIN, constants, 0.0, math.pi / 2, 1.0, 0.3, 0.0, strict=True) is None


@pytest.mark.parametrize("origin", [0.0, 0.037, 0.5])
def test_result_does_not_depend_on_the_grid(origin):
    assert zero(VELOCITY, data(), 0.2, 9.0, -1.0, 0.3, origin) == zero(VELOCITY, data(), 0.2, 9.0, -1.0, 0.3, 0.0)


def test_without_oscillating_mode_only_the_end_is_sampled():
    # A constant net moment 0.2 under the threshold 0.3: nothing to find, the last sample is the end.
    t, last = first_zero(MARGIN, data(C=0.2, M_S=0.3), 0.0, 0.0, 5.0, 1.0, math.inf, 0.0, True)
    assert t == math.inf and last[2] == 0.2
