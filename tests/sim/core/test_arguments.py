"""The command line's values: the value, or the error naming what is allowed."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from sim.core.arguments import at_least, check_count, size
from sim.core.errors import RectformError


def test_at_least_takes_the_bound_and_above():
    parse = at_least(3)
    assert parse("3") == 3 and parse(" 12 ") == 12


@pytest.mark.parametrize("text", ["2", "-3", "3.5", "three", "", "1e3"])
def test_at_least_refuses_below_the_bound_or_not_an_integer(text):
    with pytest.raises(argparse.ArgumentTypeError, match=r"allowed: an integer >= 3"):
        at_least(3)(text)


def test_at_least_with_a_most_takes_the_range_only():
    assert at_least(3, 10)("10") == 10
    for text in ("2", "11"):
        with pytest.raises(argparse.ArgumentTypeError, match=r"allowed: an integer from 3 to "
                                                              r"10$"):
            at_least(3, 10)(text)


def test_size_reads_width_by_height():
    assert size("640x480") == (640, 480) and size("320X240") == (320, 240)


@pytest.mark.parametrize("text", ["640", "x480", "640x", "-640x480", "axb"])
def test_size_refuses_anything_else(text):
    with pytest.raises(argparse.ArgumentTypeError, match="allowed: WIDTHxHEIGHT"):
        size(text)


class _Refused(RectformError):
    pass


@pytest.mark.parametrize("value", [1, 7, np.int64(3)])
def test_check_count_takes_a_whole_number_from_one(value):
    check_count("--runs", value, _Refused)


@pytest.mark.parametrize("value", [0, -2, True, 2.0, "3", None, np.float64(2)])
def test_check_count_refuses_anything_else_with_the_given_error(value):
    with pytest.raises(_Refused, match=r"^--runs: got .*; allowed: an integer >= 1$"):
        check_count("--runs", value, _Refused)


def test_check_count_takes_none_where_optional():
    check_count("--workers", None, _Refused, optional=True)


def test_check_count_bounds_a_count_where_asked():
    check_count("--runs", 1_000_000, _Refused, most=1_000_000)
    with pytest.raises(_Refused, match=r"^--runs: got 1000001; allowed: an integer from 1 to "
                                       r"1,000,000$"):
        check_count("--runs", 1_000_001, _Refused, most=1_000_000)
