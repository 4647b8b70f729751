"""first_zero: every zero found, in order, wherever the sampling grid lies."""

import math

import pytest

from phaseplane.model.events import bisect, first_zero


def sine(t):
    return math.sin(t), math.cos(t)


def test_bisect_converges_to_the_last_digit():
    t = bisect(lambda x: x * x >= 2.0, 1.0, 2.0)
    assert t == pytest.approx(math.sqrt(2.0), abs=4e-16) and t * t >= 2.0


@pytest.mark.parametrize("t0", [0.5, 1.0, 2.9])
def test_first_zero_of_sine_after_t0(t0):
    assert first_zero(sine, t0, 10.0, 1.0, 0.1, 0.0) == pytest.approx(math.pi, abs=1e-15)


def test_negative_sign_finds_the_upward_crossing():
    assert first_zero(sine, 3.5, 10.0, -1.0, 0.1, 0.0) == pytest.approx(2 * math.pi, abs=1e-15)


def test_none_when_no_zero_in_the_interval():
    assert first_zero(sine, 0.5, 3.0, 1.0, 0.1, 0.0) is None


def test_a_dip_through_zero_between_two_samples_is_found():
    """(t - 1)^2 - 1e-6 is negative only on (0.999, 1.001), inside one grid cell."""
    def dip(t):
        return (t - 1.0) ** 2 - 1e-6, 2.0 * (t - 1.0)
    assert first_zero(dip, 0.0, 5.0, 1.0, 0.5, 0.25) == pytest.approx(0.999, abs=1e-12)


def test_a_dip_that_stays_positive_is_no_event():
    def dip(t):
        return (t - 1.0) ** 2 + 1e-6, 2.0 * (t - 1.0)
    assert first_zero(dip, 0.0, 5.0, 1.0, 0.5, 0.25) is None


def test_strict_ignores_a_touch_of_zero():
    def square(t):
        return (t - 1.0) ** 2, 2.0 * (t - 1.0)
    assert first_zero(square, 0.0, 1.0, 1.0, 0.3, 0.0) == 1.0
    assert first_zero(square, 0.0, 1.0, 1.0, 0.3, 0.0, strict=True) is None


@pytest.mark.parametrize("origin", [0.0, 0.037, 0.5])
def test_result_does_not_depend_on_the_grid(origin):
    assert first_zero(sine, 0.2, 9.0, 1.0, 0.3, origin) == first_zero(sine, 0.2, 9.0, 1.0, 0.3, 0.0)
