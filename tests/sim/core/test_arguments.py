"""The command line's value types: the value, or argparse's error naming what is allowed."""

from __future__ import annotations

import argparse

import pytest

from sim.core.arguments import at_least, size


def test_at_least_takes_the_bound_and_above():
    parse = at_least(3)
    assert parse("3") == 3 and parse(" 12 ") == 12


@pytest.mark.parametrize("text", ["2", "-3", "3.5", "three", "", "1e3"])
def test_at_least_refuses_below_the_bound_or_not_an_integer(text):
    with pytest.raises(argparse.ArgumentTypeError, match=r"allowed: an integer >= 3"):
        at_least(3)(text)


def test_size_reads_width_by_height():
    assert size("640x480") == (640, 480) and size("320X240") == (320, 240)


@pytest.mark.parametrize("text", ["640", "x480", "640x", "-640x480", "axb"])
def test_size_refuses_anything_else(text):
    with pytest.raises(argparse.ArgumentTypeError, match="allowed: WIDTHxHEIGHT"):
        size(text)
