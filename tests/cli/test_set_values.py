"""``--set`` values as the README defines them: a name given twice is refused, whatever the values.

The README's rule ("A name given twice is refused") for both readers of ``--set``: the
one of ``doe simulate`` (numbers, vectors, words) and the one of ``limit`` / ``window`` /
``optimum`` (numbers, lists ``v1,v2,...`` and ranges ``lo:hi:n``). Keeping the last value
instead would answer a question the user did not ask.
"""

from __future__ import annotations

import pytest

from doe.cli_values import ArgumentError, parse_grid, parse_sets


@pytest.mark.parametrize("items", [["friction=10", "friction=12"], ["friction=10", "friction=10"],
                                   ["start=[1, 2, 3]", "mass=3", "start=[1, 2, 3]"], [" elbow=left", "elbow =right"]])
def test_simulate_values_refuse_a_name_given_twice(items):
    with pytest.raises(ArgumentError, match="twice"):
        parse_sets(items)


def test_factor_values_refuse_a_name_given_twice():
    with pytest.raises(ArgumentError, match="'mass' twice"):
        parse_sets(["mass=30", "friction=2", "mass=31"], numbers_only=True)


@pytest.mark.parametrize("items", [["mass=30", "mass=30"], ["mass=20:40:3", "friction=30", "mass=25"],
                                   ["mass=20,30", " mass = 20,30"]])
def test_grid_values_refuse_a_name_given_twice(items):
    with pytest.raises(ArgumentError, match="twice"):
        parse_grid(items)


def test_distinct_names_keep_their_order_and_values():
    assert parse_sets(["b=-2e-3", "start=[1, 2, 3]", "elbow=left"]) == {
        "b": -2e-3, "start": [1, 2, 3], "elbow": "left"}
    values, is_grid = parse_grid(["mass=20:40:3", "friction=30"])
    assert values == {"mass": [20.0, 30.0, 40.0], "friction": [30.0]} and is_grid
