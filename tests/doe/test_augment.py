"""doe augment: new design runs in a finished folder, only they simulated, the fit on all of them."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from doe.augment import AugmentError, fit_warning, new_runs, parse_add
from doe.cli import main
from doe.folder.store import ResultStore

FACTORIAL = [('type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\ncenter = 1',
              'type = "full-factorial"\nlevels = 2'),
             ("validation_runs = 5\nfit = false", 'validation_runs = 3\nlimit_checks = []\nmodel = "first-order"')]


def _coded(folder):
    d = pd.read_csv(folder / "design.csv")
    return d[[c for c in d.columns if c.endswith("_coded")]].to_numpy(float)


def _rows(m):
    return sorted(map(tuple, np.round(m, 12)))


def _run(study, out):
    from doe.runner import run_campaign  # doe run without the report (the augment draws it)

    run_campaign(study, out=out)


def test_axial_on_a_full_factorial_gives_the_ccd_and_simulates_only_the_new_runs(write_study, tmp_path, capsys):
    fact = write_study(replace=FACTORIAL)
    ccd = write_study(name="ccd.toml", replace=[("center = 1", "center = 0"), (FACTORIAL[1][0], "validation_runs = 3\nlimit_checks = []")])
    out, ref = tmp_path / "fact", tmp_path / "ccd"
    _run(fact, out)
    _run(ccd, ref)
    with ResultStore(out) as st:
        before = st.count()
    assert before == 8 + 3  # the 2^3 corners and the validation runs
    assert main(["augment", str(out), "--add", "axial", "--model", "quadratic"]) == 0
    with ResultStore(out) as st:
        assert st.count() == before + 6  # only the 2k axial points were simulated
    printed = capsys.readouterr()
    assert "6 simulated now" in printed.out
    # a rotatable CCD without a centre run: one warning line naming the folder's design and the cure
    (warning,) = [ln for ln in printed.err.splitlines() if ln.startswith("warning:")]
    assert warning.startswith(f"warning: {out / 'design.csv'}: the design cannot fit a quadratic well at "
                              "the centre") and warning.endswith("add a centre run (--add centre)")
    # exactly the rotatable CCD's runs (pyDOE3's ccdesign without centre points)
    assert _rows(_coded(out)) == _rows(_coded(ref))
    design = pd.read_csv(out / "design.csv")
    res = pd.read_csv(out / "results.csv")
    assert list(design.run_id) == list(range(1, 15)) and list(res.run_id) == list(range(1, 15))
    assert list(res.augment) == ["design"] * 8 + ["axial"] * 6
    np.testing.assert_allclose(np.abs(_coded(out)[8:]).max(axis=1), 8 ** 0.25, rtol=0, atol=1e-12)
    # the augmentation is recorded with its run_id range and alpha
    info = json.loads((out / "study.json").read_text())
    (rec,) = info["study"]["design"]["augment"]
    assert rec["add"] == "axial" and rec["runs"] == [9, 14] and rec["alpha"] == pytest.approx(8 ** 0.25)
    # the refit equals a fit on the combined table, and the CCD's fit (same runs, same responses)
    import surrogate

    rs = surrogate.load(out / "surrogate.json")
    names = ["friction", "mass", "acceleration"]
    coding = {"friction": (4.0, 12.0), "mass": (20.0, 50.0), "acceleration": (1.0, 3.0)}
    direct = surrogate.fit(res, names, "peak_force", coding=coding)
    np.testing.assert_array_equal(rs.params, direct.params)
    assert rs.stats["n"] == 14 and rs.model_order == "quadratic"
    other = surrogate.load(ref / "surrogate.json")
    np.testing.assert_allclose(rs.predict(friction=7.0, mass=33.0, acceleration=2.2),
                               other.predict(friction=7.0, mass=33.0, acceleration=2.2), rtol=1e-12)
    assert "augmented by axial (runs 9-14)" in (out / "report.html").read_text()
    # a second augmentation keeps the first: centre points numbered on
    with ResultStore(out) as st:
        n = st.count()
    from doe.augment import augment_folder

    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # with its centre the CCD fits the quadratic well: no warning
        augment_folder(out, "centre:2", report=False)  # either spelling
    with ResultStore(out) as st:
        assert st.count() == n + 1  # two identical deterministic centre runs: simulated once
    res = pd.read_csv(out / "results.csv")
    assert list(res.augment[-2:]) == ["center:2"] * 2 and len(res) == 16
    # a plain `doe run` of the study in the folder goes back to its design (hash differs)
    _run(fact, out)
    assert "augment" not in pd.read_csv(out / "results.csv").columns


def test_augment_mistakes_are_one_line_and_write_nothing(write_study, tmp_path, capsys):
    fact = write_study(replace=FACTORIAL)
    ccd = write_study(name="ccd.toml", replace=[FACTORIAL[1]])
    out, out2 = tmp_path / "fact", tmp_path / "ccd"
    _run(fact, out)
    _run(ccd, out2)
    capsys.readouterr()

    def snapshot(folder):
        return {p.name: p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}

    for folder, argv, msg in [
        (out, ["--add", "cube"], "--add: found 'cube'; allowed: axial, foldover, center[:N] (or centre[:N]), lhs:N"),
        (out, ["--add", "lhs:0"], "lhs:N needs a whole number N >= 1"),
        (out, ["--add", "center", "--alpha", "2"], "only --add axial takes an alpha"),
        (out, ["--add", "axial", "--alpha", "-1"], "--alpha: found '-1'"),
        (out, ["--add", "foldover"], "a full factorial is its own foldover"),
        (out2, ["--add", "axial"], "not a two-level factorial"),
        (out, ["--add", "axial", "--alpha", "5"], "outside its physical domain"),
        (tmp_path / "nowhere", ["--add", "axial"], "not found; augment a folder written by `doe run`"),
    ]:
        before = snapshot(folder) if folder.exists() else None
        assert main(["augment", str(folder), *argv]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, err
        if before is not None:
            assert snapshot(folder) == before
    # a changed study file is refused: the folder's runs belong to another study
    changed = write_study(name="changed.toml", replace=[*FACTORIAL, ("high = 12.0", "high = 13.0")])
    assert main(["augment", str(out), "--add", "axial", "--study", str(changed)]) == 2
    assert "not the study" in capsys.readouterr().err


def test_foldover_and_lhs_follow_pydoe3():
    import pyDOE3

    half = pyDOE3.fracfact("a b ab")  # 2^(3-1), defining relation C = AB
    rows, rec = new_runs(parse_add("foldover"), half, seed=7, position=1)
    # the foldover of a resolution-III half fraction is the other half: together the full 2^3
    assert _rows(np.vstack([half, rows])) == _rows(pyDOE3.ff2n(3))
    np.testing.assert_array_equal(rows, -half)
    # lhs:N is pyDOE3's lhs on the coded box, seeded by SeedSequence([seed, 0xA06, position])
    rows, rec = new_runs(parse_add("lhs:5"), half, seed=7, position=2)
    want = 2.0 * pyDOE3.lhs(3, samples=5, seed=np.random.default_rng(np.random.SeedSequence([7, 0xA06, 2]))) - 1.0
    np.testing.assert_array_equal(rows, want)
    assert rec["seed"] == [7, 0xA06, 2]
    again, _ = new_runs(parse_add("lhs:5"), half, seed=7, position=2)
    np.testing.assert_array_equal(rows, again)
    # centre points and a faced/numeric alpha
    rows, _ = new_runs(parse_add("center:3"), half, seed=7, position=1)
    assert rows.shape == (3, 3) and not rows.any()
    full = pyDOE3.ff2n(2)
    rows, rec = new_runs(parse_add("axial", "faced"), full, seed=0, position=1)
    assert rec["alpha"] == 1.0 and _rows(rows) == _rows(pyDOE3.doe_star.star(2, alpha="faced")[0])
    rows, rec = new_runs(parse_add("axial", "1.5"), full, seed=0, position=1)
    assert rec["alpha"] == 1.5 and np.abs(rows).max() == 1.5
    with pytest.raises(AugmentError, match="not a two-level factorial"):
        new_runs(parse_add("axial"), pyDOE3.ccdesign(2, center=(1, 0)), seed=0, position=1)


def test_centre_is_the_same_rule_as_center():
    assert parse_add("centre") == parse_add("center") == {"add": "center", "n": 1}
    assert parse_add("centre:3") == parse_add("center:3") == {"add": "center", "n": 3}
    rows, rec = new_runs({"add": "centre", "n": 2}, np.ones((1, 3)), 0, 1)
    assert rec == {"add": "centre", "n": 2} and np.array_equal(rows, np.zeros((2, 3)))
    with pytest.raises(AugmentError, match=r"allowed: axial, foldover, center\[:N\] \(or centre\[:N\]\), lhs:N"):
        parse_add("middle")


def test_fit_warning_measures_the_prediction_variance():
    """The warning's number is N x'(X'X)^-1 x, what statsmodels' se_mean gives for unit scale."""
    import itertools

    import pyDOE3
    import statsmodels.api as sm

    names = ["a", "b", "c"]
    cube = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))
    star = np.asarray(pyDOE3.doe_star.star(3, alpha="rotatable")[0], dtype=float)
    ccd = np.vstack([cube, star])

    def columns(D):
        a, b, c = D.T
        return np.column_stack([np.ones(len(D)), a, b, c, a * b, a * c, b * c, a * a, b * b, c * c])

    y = np.random.default_rng(1).normal(size=len(ccd))
    ols = sm.OLS(y, columns(ccd)).fit()
    se = ols.get_prediction(columns(np.zeros((1, 3)))).se_mean[0]
    spv = len(ccd) * se ** 2 / ols.scale
    text = fit_warning(ccd, "quadratic", names)
    assert f"scaled prediction variance there is {spv:.3g}," in text and spv > 1000
    assert "at the centre of the design range" in text
    # one centre run, or the face-centred star (every factor at three levels): fitted well
    assert fit_warning(np.vstack([ccd, np.zeros((1, 3))]), "quadratic", names) is None
    assert fit_warning(np.vstack([cube, star / star.max()]), "quadratic", names) is None
    # the factorial alone fits the first-order model; for a quadratic it has too few distinct runs
    assert fit_warning(cube, "first-order", names) is None
    assert fit_warning(np.vstack([cube, cube]), "quadratic", names).startswith(
        "8 distinct runs cannot fit a quadratic of 10 terms")
