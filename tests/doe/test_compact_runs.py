"""The design's points and keys held compactly (doe.design.DesignPoints, doe.folder.store.RunKeys).

They replace lists of dicts and of key strings, so everything that reads them must see
the same values: each point the dict it was, each key ``run_key`` of its point, and the
first row of each distinct key chosen as the campaign's old dict loop chose it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st

from doe.design import DesignPoints, points_for_model
from doe.folder.store import RunKeys, run_key


class _Factor:
    def __init__(self, name, parameter):
        self.name, self.parameter = name, parameter


FACTORS = [_Factor("friction", "friction"), _Factor("mass", "payload_mass"), _Factor("acceleration", "acceleration")]


def _table(rows):
    return pd.DataFrame(rows, columns=[f.name for f in FACTORS], dtype=float)


values = st.floats(allow_nan=False, allow_infinity=False, width=64)
designs = st.lists(st.tuples(values, values, values), min_size=0, max_size=60)


@settings(max_examples=60, deadline=None)
@given(designs)
def test_points_are_the_dicts_of_their_rows(rows):
    nat = _table(rows)
    pts = points_for_model(nat, FACTORS)
    want = [{f.parameter: float(nat[f.name].iloc[i]) for f in FACTORS} for i in range(len(nat))]
    assert len(pts) == len(want) and list(pts) == want and pts == want
    for i in range(len(want)):
        assert pts[i] == want[i] and pts[i - len(want)] == want[i - len(want)]
    assert list(pts[1:5]) == want[1:5]


def test_iteration_crosses_the_blocks_it_reads_in():
    rng = np.random.default_rng(3)
    nat = _table(rng.normal(size=(10_000, 3)))
    pts = points_for_model(nat, FACTORS)
    got = [p["payload_mass"] for p in pts]
    assert got == nat["mass"].tolist()


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 6), min_size=0, max_size=50), st.data())
def test_keys_and_the_first_row_of_each_are_the_dict_loops(ids, data):
    points = [{"a": float(i), "b": 0.5} for i in ids]  # repeats: a design's replicated centre runs
    keys = RunKeys.of("fingerprint", points)
    strings = [run_key("fingerprint", p) for p in points]
    assert list(keys) == strings and keys == strings and [keys[i] for i in range(len(ids))] == strings
    present = set(data.draw(st.lists(st.sampled_from(strings), max_size=5))) if strings else set()
    force = data.draw(st.lists(st.booleans(), min_size=len(ids), max_size=len(ids)))
    todo: dict[str, int] = {}  # the campaign's rule: each key's first row that is missing or forced
    for i, k in enumerate(strings):
        if (k not in present or force[i]) and k not in todo:
            todo[k] = i
    need = np.array([(k not in present) or f for k, f in zip(strings, force)], dtype=bool)
    assert keys.first_of_each(need).tolist() == list(todo.values())
    assert list(keys.distinct()) == list(dict.fromkeys(strings))
    assert list(keys[2:7]) == strings[2:7]
