"""Design types as plug-ins: declared options, the registry, and a new type added by registering it."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from doe.cli import main
from doe.designs import DESIGNS, DesignType, Option, design_spec, get_design, option_names, read_design
from doe.errors import DesignError, StudyError
from doe.runner import prepare_design
from doe.study import load_study
from doe.toml_table import TomlTable

BUILT_IN = ("ccd", "box-behnken", "full-factorial", "lhs")


def test_the_four_built_in_types_are_registered_one_module_each():
    assert set(BUILT_IN) <= set(DESIGNS)
    modules = {get_design(t).read.__module__ for t in BUILT_IN}
    assert modules == {"doe.designs.ccd", "doe.designs.box_behnken", "doe.designs.full_factorial",
                       "doe.designs.lhs"}
    assert all(isinstance(get_design(t), DesignType) for t in BUILT_IN)


@pytest.mark.parametrize("name", BUILT_IN)
def test_each_plugin_declares_its_options_and_fills_their_defaults(name, tmp_path):
    plugin = get_design(name)
    assert plugin.options and all(isinstance(o, Option) and o.doc and o.type for o in plugin.options)
    for o in plugin.options:
        assert not o.choices or o.default is None or o.default in o.choices
    # an empty [design] (the required options given) reads to the declared defaults
    given = {o.name: 10 for o in plugin.options if o.required}
    spec = read_design(tmp_path / "s.toml", {"type": name, **given}, 3)
    assert set(spec.options) == set(option_names(name))
    for o in plugin.options:
        if o.required:
            continue
        expect = o.default
        if name == "full-factorial":
            expect = (o.default,) * 3  # one level count per factor
        assert spec.options[o.name] == expect, o.name
    if name != "full-factorial":  # whose levels the reader expands per factor
        assert design_spec(name, **given).options == spec.options  # the same spec from Python


@pytest.mark.parametrize("name", BUILT_IN)
def test_each_plugin_refuses_the_options_of_the_others(name, tmp_path):
    foreign = sorted({o for t in BUILT_IN for o in option_names(t)} - set(option_names(name)))
    with pytest.raises(StudyError) as exc:
        read_design(tmp_path / "s.toml", {"type": name, foreign[0]: 1}, 3)
    assert f"[design.{foreign[0]}]" in str(exc.value) and "unknown key" in str(exc.value)
    assert all(repr(o) in str(exc.value) for o in option_names(name))


def test_unknown_type_is_refused_with_the_registered_types(tmp_path):
    with pytest.raises(DesignError) as exc:
        get_design("doehlert")
    for t in BUILT_IN:
        assert repr(t) in str(exc.value)
    with pytest.raises(StudyError) as exc:
        read_design(tmp_path / "s.toml", {"type": "doehlert"}, 3)
    msg = str(exc.value)
    assert "[design.type]" in msg and "unknown design type 'doehlert'" in msg
    assert "allowed: " in msg and all(repr(t) in msg.split("allowed: ")[1] for t in BUILT_IN)
    with pytest.raises(DesignError, match="has no option 'levels'"):
        design_spec("ccd", levels=3)


def test_a_plugin_knows_how_many_factors_it_needs(tmp_path):
    with pytest.raises(StudyError, match=r"\[factors\]: a Box-Behnken design needs at least 3 factors, found 2"):
        read_design(tmp_path / "s.toml", {"type": "box-behnken"}, 2)


# -- a new design type, defined here and registered with one line -------------------------------

def _star() -> DesignType:
    """A star design: n0 centre points, then +-1 on each factor's axis (2k + n0 runs)."""

    def read(t: TomlTable, k: int) -> dict:
        return {"center": t.int("center", 1, minimum=0)}

    def coded(options, k, seed):
        axial = np.vstack([s * np.eye(k)[i] for i in range(k) for s in (-1.0, 1.0)])
        return np.vstack([np.zeros((options["center"], k)), axial])

    return DesignType("a star design", 1, (Option("center", "integer >= 0", 1, (), "centre points first"),),
                      read, coded)


@pytest.fixture
def star(monkeypatch):
    monkeypatch.setitem(DESIGNS, "star", _star())


def test_a_registered_plugin_designs_a_study_end_to_end(star, write_study, tmp_path, capsys):
    path = write_study(replace=[('type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\ncenter = 1',
                                 'type = "star"\ncenter = 2')])
    study = load_study(path)
    assert study.design.type == "star" and study.design.options == {"center": 2}
    assert study.to_dict()["design"]["type"] == "star"
    plan = prepare_design(path)
    coded = plan.table[[f"{n}_coded" for n in study.factor_names]].to_numpy()
    assert coded.shape == (2 + 2 * 3, 3)
    np.testing.assert_array_equal(coded[:2], 0.0)
    assert (np.count_nonzero(coded[2:], axis=1) == 1).all() and (np.abs(coded[2:]).sum(axis=1) == 1).all()
    # natural units through the one generic mapping: coded -1/+1 are low/high exactly
    assert plan.table.friction.tolist() == [8.0, 8.0, 4.0, 12.0, 8.0, 8.0, 8.0, 8.0]
    out = tmp_path / "out"
    assert main(["design", str(path), "--out", str(out)]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(out / "design.csv"), plan.table, check_dtype=False)


def test_a_registered_plugin_validates_its_own_options(star, write_study, capsys):
    path = write_study(replace=[('type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\ncenter = 1',
                                 'type = "star"\ncenter = -1')])
    assert main(["design", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"doe design: error: {path}: [design.center]: expected an integer >= 0, found -1"
    path = write_study(replace=[('type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\ncenter = 1',
                                 'type = "star"\nruns = 4')])
    assert main(["design", str(path)]) == 2
    assert "[design.runs]: unknown key 'runs'; allowed: 'center', 'type'" in capsys.readouterr().err
