"""The shared argument checks: what passes, what fails, and the wording that names the parameter."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thesislib.arguments import integer, number


@pytest.mark.parametrize("kwargs, value, message", [
    (dict(low=0), -1, "seed must be a non-negative integer, got -1"),
    (dict(low=0), 1.5, "seed must be a non-negative integer, got 1.5"),
    (dict(low=0), True, "seed must be a non-negative integer, got True"),
    (dict(low=1), 0, "seed must be a positive integer, got 0"),
    (dict(low=1, high=64), 65, "seed must be an integer in [1, 64], got 65"),
    (dict(low=64, unit="pixels"), 32, "seed must be an integer >= 64 pixels, got 32"),
    (dict(high=3), 4, "seed must be an integer <= 3, got 4"),
    (dict(low=0, high=60, optional=True), "7", "seed must be None or an integer in [0, 60], got '7'"),
])
def test_integer_messages(kwargs, value, message):
    with pytest.raises(ValueError) as err:
        integer("seed", value, **kwargs)
    assert str(err.value) == message


@pytest.mark.parametrize("kwargs, value, message", [
    (dict(low=0), -0.1, "lr must be a non-negative number, got -0.1"),
    (dict(low=0, open_low=True), 0, "lr must be a positive number, got 0"),
    (dict(low=0, high=1, open_low=True, open_high=True), 1.0, "lr must be a number in (0, 1), got 1.0"),
    (dict(low=0, high=1), math.nan, "lr must be a number in [0, 1], got nan"),
    (dict(), math.inf, "lr must be a number, got inf"),
    (dict(low=0), False, "lr must be a non-negative number, got False"),
    (dict(low=0, unit="of pixels"), "2", "lr must be a non-negative number of pixels, got '2'"),
])
def test_number_messages(kwargs, value, message):
    with pytest.raises(ValueError) as err:
        number("lr", value, **kwargs)
    assert str(err.value) == message


def test_what_passes_comes_back_as_plain_python():
    assert integer("n", np.int64(3), low=0) == 3 and type(integer("n", np.int64(3))) is int
    assert number("x", np.float32(0.5), low=0, high=1) == 0.5 and type(number("x", 2)) is float
    assert integer("n", None, optional=True) is None and number("x", None, optional=True) is None
    with pytest.raises(ValueError, match="n must be an integer, got None"):
        integer("n", None)


@given(st.integers(-100, 100), st.integers(-100, 100), st.integers(-100, 100))
def test_integer_accepts_exactly_the_closed_range(value, a, b):
    low, high = min(a, b), max(a, b)
    inside = low <= value <= high
    try:
        assert integer("n", value, low=low, high=high) == value and inside
    except ValueError:
        assert not inside


@given(st.floats(-10, 10), st.floats(-10, 10), st.booleans())
def test_number_honours_an_open_lower_bound(value, low, open_low):
    ok = value > low if open_low else value >= low
    try:
        assert number("x", value, low=low, open_low=open_low) == value and ok
    except ValueError:
        assert not ok
