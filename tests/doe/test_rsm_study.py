"""Study-file keys of response-surface studies: [analysis] model, blocked designs."""

from __future__ import annotations

import pytest

from doe.study import load_study
from doe.errors import StudyError


def test_analysis_model_is_read_and_checked(write_study):
    st = load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "first-order"')]))
    assert st.analysis.model == "first-order"
    assert load_study(write_study()).analysis.model == "quadratic"
    with pytest.raises(StudyError, match=r"\[analysis.model\].*'cubic'.*'quadratic', 'first-order', 'interaction'"):
        load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "cubic"')]))


def test_a_default_given_or_left_out_hashes_alike(write_study):
    plain = load_study(write_study())
    explicit = load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "quadratic"')]))
    other = load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "interaction"')]))
    assert plain.hash() == explicit.hash() != other.hash()


def test_blocked_ccd_is_orthogonally_blocked(write_study):
    import numpy as np

    import surrogate
    from doe.runner import prepare_design

    text = dict(replace=[("center = 1", "center = [2, 2]\nblocks = 2"),
                         ('alpha = "rotatable"', 'alpha = "orthogonal"')])
    plan = prepare_design(write_study(**text))
    t = plan.table
    assert list(t.columns)[-1] == "block"
    # pyDOE3's layout: 8 factorial + 2 centres in block 1, 6 axial + 2 centres in block 2
    assert (t.block == 1).sum() == 10 and (t.block == 2).sum() == 8
    coded = t[[c for c in t.columns if c.endswith("_coded")]].to_numpy()
    assert np.all(np.count_nonzero(coded[t.block == 2], axis=1) <= 1)
    # a quadratic plus a block shift: with the orthogonal alpha the block effect is
    # orthogonal to every term, so the terms are the same with or without the block
    x = coded
    y = 100 + 3 * x[:, 0] - 2 * x[:, 1] + x[:, 0] * x[:, 2] - 4 * x[:, 1] ** 2 + 0.3 * np.sin(7 * x.sum(1))
    y = y + np.where(t.block == 2, -5.0, 0.0)
    d = t.assign(y=y)
    names = ["friction", "mass", "acceleration"]
    coding = {f.name: (f.low, f.high) for f in plan.study.factors}
    # the property is of the design as built: every run counted
    blocked = surrogate.fit(d, names, "y", coding=coding, block="block", collapse_replicates=False)
    plain = surrogate.fit(d, names, "y", coding=coding, collapse_replicates=False)
    terms = [term for term in plain.terms if term != "Intercept"]
    np.testing.assert_allclose(blocked.coefficients.loc[terms, "coef"], plain.coefficients.loc[terms, "coef"],
                               rtol=0, atol=1e-12)
    assert blocked.coefficients.loc["block[2]", "coef"] == pytest.approx(-5.0, abs=0.3)
    # unblocked: no block column (design.csv unchanged)
    assert "block" not in prepare_design(write_study()).table.columns
    with pytest.raises(StudyError, match=r"\[design.blocks\].*found 3; allowed 1 or 2"):
        load_study(write_study(replace=[("center = 1", "center = 1\nblocks = 3")]))


def test_doe_run_fits_the_block(write_study, tmp_path):
    import pandas as pd

    import surrogate
    from doe.pipeline import run_study

    path = write_study(replace=[("center = 1", "center = [2, 2]\nblocks = 2"), ("fit = false", "fit = true")])
    s = run_study(path, out=tmp_path / "out", workers=1, report=False)
    res = pd.read_csv(tmp_path / "out" / "results.csv")
    assert list(res.columns[:5]) == ["run_id", "friction", "mass", "acceleration", "block"]
    rs = surrogate.load(tmp_path / "out" / "surrogate.json")
    assert rs.blocks["column"] == "block" and rs.blocks["levels"] == ["1", "2"]
    assert "block[2]" in s.surrogate.coefficients.index


def test_duplicate_deterministic_centres_warn(write_study):
    from doe.study import StudyWarning

    with pytest.warns(StudyWarning, match="center gives 2 centre runs; a deterministic simulation"):
        load_study(write_study(replace=[("center = 1", "center = [1, 1]")]))
