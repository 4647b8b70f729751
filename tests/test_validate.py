"""The one checking vocabulary: each kind of value, what it takes and how it refuses."""

import math

import numpy as np
import pytest

from phaseplane import _validate


@pytest.mark.parametrize("check, value, expected", [
    (_validate.finite, 2, 2.0), (_validate.finite, np.float32(0.5), 0.5), (_validate.finite, np.array(-3.0), -3.0),
    (_validate.positive, 1e-300, 1e-300), (_validate.nonnegative, 0, 0.0), (_validate.number, 7, 7),
    (_validate.number, math.nan, math.nan),
])
def test_numbers_of_the_allowed_kinds_are_taken(check, value, expected):
    got = check(value, "x")
    assert got == expected or (math.isnan(got) and math.isnan(expected))
    assert type(got) in (float, int)


@pytest.mark.parametrize("check, value, allowed", [
    (_validate.finite, math.inf, "a finite number"), (_validate.finite, "1", "a finite number"),
    (_validate.finite, True, "a finite number"), (_validate.finite, None, "a finite number"),
    (_validate.positive, 0.0, "a finite number > 0"), (_validate.positive, -1, "a finite number > 0"),
    (_validate.positive, math.nan, "a finite number > 0"), (_validate.nonnegative, -1e-300, "a finite number >= 0"),
    (_validate.number, "100", "a number, not a string"), (_validate.number, False, "a number"),
    (_validate.number, [1.0], "a number"),
])
def test_a_refused_scalar_names_itself_its_value_and_what_is_allowed(check, value, allowed):
    with pytest.raises(ValueError) as error:
        check(value, "x")
    assert str(error.value).startswith("x = ") and str(error.value).endswith(f"is not allowed: it must be {allowed}")


@pytest.mark.parametrize("value", [0, 2.0, "3", True, None, 1.5])
def test_a_count_is_an_integer_proper(value):
    with pytest.raises(ValueError, match=r"^n = .* is not allowed: it must be an integer >= 1$"):
        _validate.count(value, "n")


def test_a_count_takes_python_and_numpy_integers():
    assert _validate.count(3, "n") == 3 and _validate.count(np.int64(4), "n") == 4
    assert _validate.count(0, "seed", 0) == 0


def test_a_record_is_strictly_increasing_finite_and_of_one_length():
    t, x = _validate.record([0.0, 1.0, 2.0], x=[1, 2, 3])
    assert t.dtype == float and list(x) == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        _validate.record([0.0, 1.0, 1.0], x=[1, 2, 3])
    with pytest.raises(ValueError, match="x has 2 samples but t has 3"):
        _validate.record([0.0, 1.0, 2.0], x=[1, 2])
    with pytest.raises(ValueError, match="x contains non-finite values"):
        _validate.record([0.0, 1.0, 2.0], x=[1, np.nan, 3])
    with pytest.raises(ValueError, match="t needs at least 3 samples, got 2"):
        _validate.record([0.0, 1.0], x=[1, 2])


def test_points_have_their_shape():
    assert _validate.points(np.zeros((3, 5)), dims=None).shape == (3, 5)
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        _validate.points(np.zeros((3, 5)))
