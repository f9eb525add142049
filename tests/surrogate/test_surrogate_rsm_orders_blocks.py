"""Model orders, blocks and the sequential ANOVA against R 4.2.2 / rsm 2.10.6.

The reference numbers are R's printed output in
/work/shared/data/rsm_reference/rsm_output_chemreact.txt (copied here as
literals, to the digits R printed, so the tests need neither R nor that folder):
``rsm(Yield ~ Block + SO(x1, x2), data = ChemReact)``, ``rsm(Yield ~ FO(x1, x2),
data = ChemReact1)`` and the no-block fit's sequential table.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate.errors import SurrogateError

CODING = {"Time": (80, 90), "Temp": (170, 180)}
# rsm's ChemReact: block B1 is ChemReact1 (2^2 + 3 centres), B2 ChemReact2 (axial + 3 centres)
B1 = [(80, 170, 80.5), (80, 180, 81.5), (90, 170, 82.0), (90, 180, 83.5),
      (85, 175, 83.9), (85, 175, 84.3), (85, 175, 84.0)]
B2 = [(85, 175, 79.7), (85, 175, 79.8), (85, 175, 79.5), (92.07, 175, 78.4),
      (77.93, 175, 75.6), (85, 182.07, 78.5), (85, 167.93, 77.0)]


def _frame(rows, block=None):
    d = pd.DataFrame(rows, columns=["Time", "Temp", "Yield"])
    if block is not None:
        d["Block"] = block
    return d


@pytest.fixture(scope="module")
def chem_blocked():
    d = pd.concat([_frame(B1, "B1"), _frame(B2, "B2")], ignore_index=True)
    return surrogate.fit(d, ["Time", "Temp"], "Yield", coding=CODING, block="Block", response_unit="%")


def test_blocked_coefficients_equal_rsm(chem_blocked):
    c = chem_blocked.coefficients
    rsm = {"Intercept": (84.095427, 0.079631, 1056.067), "Block[B2]": (-4.457530, 0.087226, -51.103),
           "Time": (0.932541, 0.057699, 16.162), "Temp": (0.577712, 0.057699, 10.012),
           "Time*Temp": (0.125000, 0.081592, 1.532), "Time^2": (-1.308555, 0.060064, -21.786),
           "Temp^2": (-0.933442, 0.060064, -15.541)}
    assert list(c.index) == list(rsm)
    for term, (est, se, t) in rsm.items():
        assert c.loc[term, "coef"] == pytest.approx(est, abs=6e-7), term
        assert c.loc[term, "std_err"] == pytest.approx(se, abs=6e-7), term
        assert c.loc[term, "t"] == pytest.approx(t, abs=6e-3), term
    assert c.loc["Block[B2]", "p_value"] == pytest.approx(2.877e-10, rel=5e-4)
    s = chem_blocked.stats
    assert s["r2"] == pytest.approx(0.9981, abs=5e-5)
    assert s["adj_r2"] == pytest.approx(0.9964, abs=5e-5)
    assert s["f_value"] == pytest.approx(607.2, abs=0.05)
    assert s["df_resid"] == 7


def test_blocked_sequential_anova_equals_rsm(chem_blocked):
    a = chem_blocked.sequential_anova
    rsm = [("Block", 1, 69.531, 2611.0950), ("FO(Time, Temp)", 2, 9.626, 180.7341),
           ("TWI(Time, Temp)", 1, 0.063, 2.3470), ("PQ(Time, Temp)", 2, 17.791, 334.0539),
           ("Residual", 7, 0.186, None), ("Lack of fit", 3, 0.053, 0.5307), ("Pure error", 4, 0.133, None)]
    assert list(a.index) == [r[0] for r in rsm]
    for src, df, ss, F in rsm:
        assert a.loc[src, "df"] == df, src
        assert a.loc[src, "sum_sq"] == pytest.approx(ss, abs=6e-4), src
        if F is not None:
            assert a.loc[src, "F"] == pytest.approx(F, abs=6e-5 * max(1, F)), src
    assert a.loc["Lack of fit", "p_value"] == pytest.approx(0.6851, abs=6e-5)
    # the Type III table is a different one and stays beside it
    assert "Block" in chem_blocked.anova.index
    assert chem_blocked.anova.loc["Block", "sum_sq"] != pytest.approx(a.loc["Block", "sum_sq"], abs=1e-3)
    text = chem_blocked.summary()
    assert "Type III" in text and "sequential sums of squares" in text and "Blocks: Block = B1, B2" in text


def test_blocked_canonical_equals_rsm(chem_blocked):
    can = chem_blocked.canonical
    assert can["stationary_natural"]["Time"] == pytest.approx(86.86148, abs=6e-6)
    assert can["stationary_natural"]["Temp"] == pytest.approx(176.67190, abs=6e-6)
    assert can["eigenvalues"] == pytest.approx([-0.9233027, -1.3186949], abs=6e-8)


def test_predictions_at_a_block_and_averaged(chem_blocked):
    b1, b2 = chem_blocked.at_block("B1"), chem_blocked.at_block("B2")
    centre = {"Time": 85.0, "Temp": 175.0}
    assert b1.predict(**centre) == pytest.approx(84.095427, abs=6e-7)
    assert b1.predict(**centre) - b2.predict(**centre) == pytest.approx(4.457530, abs=6e-7)
    assert chem_blocked.predict(**centre) == pytest.approx(0.5 * (b1.predict(**centre) + b2.predict(**centre)))
    # a block shifts the intercept only: limits move, the stationary point does not
    lim1, lim2 = b1.limit("Time", target=83.0, Temp=175.0), b2.limit("Time", target=78.0, Temp=175.0)
    for rs, lim, target in ((b1, lim1, 83.0), (b2, lim2, 78.0)):
        assert lim.status == "inside"
        assert rs.predict(Time=lim.value, Temp=175.0) == pytest.approx(target, abs=1e-9)
    # the interval at a block uses that block's intercept variance: rsm's SE of the B1 intercept
    lo, hi = b1.predict_interval(kind="confidence", level=0.95, **centre)
    from scipy import stats
    assert (hi - lo) / 2 == pytest.approx(stats.t.ppf(0.975, 7) * 0.079631, abs=1e-5)
    with pytest.raises(SurrogateError, match="block 'B3' is not a level of 'Block'"):
        chem_blocked.at_block("B3")


def test_blocked_surface_round_trips(chem_blocked, tmp_path):
    chem_blocked.save(tmp_path / "s.json")
    back = surrogate.load(tmp_path / "s.json")
    assert back.blocks["levels"] == ["B1", "B2"]
    assert back.at_block("B2").predict(Time=87.0, Temp=178.0) == chem_blocked.at_block("B2").predict(
        Time=87.0, Temp=178.0)
    pd.testing.assert_frame_equal(back.sequential_anova, chem_blocked.sequential_anova)


def test_block_with_one_level_or_unknown_column_is_refused():
    d = _frame(B1, "B1")
    with pytest.raises(SurrogateError, match="single level"):
        surrogate.fit(d, ["Time", "Temp"], "Yield", coding=CODING, block="Block", model="first-order")
    with pytest.raises(SurrogateError, match="block column 'Blk' not in the data"):
        surrogate.fit(d, ["Time", "Temp"], "Yield", coding=CODING, block="Blk")
    with pytest.raises(SurrogateError, match="option 'block' is not known to the gp kind"):
        surrogate.fit(d, ["Time", "Temp"], "Yield", kind="gp", block="Block")


def test_first_order_fit_of_chemreact1_equals_rsm():
    rs = surrogate.fit(_frame(B1), ["Time", "Temp"], "Yield", coding=CODING, model="first-order")
    assert rs.model_order == "first-order" and rs.terms == ["Intercept", "Time", "Temp"]
    c = rs.coefficients
    for term, (est, se, t, p) in {"Intercept": (82.81429, 0.54719, 151.3456, 1.143e-08),
                                  "Time": (0.87500, 0.72386, 1.2088, 0.2933),
                                  "Temp": (0.62500, 0.72386, 0.8634, 0.4366)}.items():
        assert c.loc[term, "coef"] == pytest.approx(est, abs=6e-6)
        assert c.loc[term, "std_err"] == pytest.approx(se, abs=6e-6)
        assert c.loc[term, "t"] == pytest.approx(t, abs=6e-5)
        assert c.loc[term, "p_value"] == pytest.approx(p, rel=5e-4)
    assert rs.stats["r2"] == pytest.approx(0.3555, abs=5e-5)
    assert rs.stats["adj_r2"] == pytest.approx(0.0333, abs=5e-5)
    a = rs.sequential_anova
    assert a.loc["FO(Time, Temp)", "sum_sq"] == pytest.approx(4.6250, abs=5e-5)
    assert a.loc["Residual", "sum_sq"] == pytest.approx(8.3836, abs=5e-5)
    assert a.loc["Lack of fit", "F"] == pytest.approx(95.7335, abs=5e-5)
    assert a.loc["Lack of fit", "p_value"] == pytest.approx(0.01034, abs=5e-6)
    assert a.loc["Pure error", "sum_sq"] == pytest.approx(0.0867, abs=5e-5)


def test_inversion_works_for_every_order():
    # a first-order model is linear in the free factor: its limit is the line's root
    rs = surrogate.fit(_frame(B1), ["Time", "Temp"], "Yield", coding=CODING, model="first-order")
    b0, b1 = rs.params[0], rs.params[1]
    lim = rs.limit("Time", target=83.0, Temp=175.0)
    assert lim.status == "inside"
    assert lim.value == pytest.approx(85.0 + 5.0 * (83.0 - b0) / b1, abs=1e-12)
    w = rs.window("Time", target=83.0, Temp=175.0)
    assert w.intervals[0] == pytest.approx((80.0, lim.value))
    opt = rs.optimum("Time", Temp=175.0)
    assert opt.status == "boundary" and opt.value == 80.0
    bounded = rs.limit("Time", target=86.0, Temp=175.0, confidence=0.95)
    assert rs.limit("Time", target=86.0, Temp=175.0).status == "all_feasible"
    assert bounded.status == "inside" and bounded.value < 90.0
    assert bounded.bound == pytest.approx(86.0, abs=1e-9)
    # the interaction model on the whole ChemReact (blocks averaged)
    d = pd.concat([_frame(B1, "B1"), _frame(B2, "B2")], ignore_index=True)
    ri = surrogate.fit(d, ["Time", "Temp"], "Yield", coding=CODING, model="interaction", block="Block")
    assert ri.terms == ["Intercept", "Time", "Temp", "Time*Temp"]
    lim = ri.limit("Time", target=81.0, Temp=178.0)
    assert lim.status == "inside"
    assert ri.predict(Time=lim.value, Temp=178.0) == pytest.approx(81.0, abs=1e-9)


def test_rank_errors_name_the_real_cause():
    # ChemReact2: axial runs and centres, three levels of each factor; x1*x2 is zero at every run
    with pytest.raises(SurrogateError, match="the column of Time\\*Temp is zero at every run"):
        surrogate.fit(_frame(B2), ["Time", "Temp"], "Yield", coding=CODING)
    # ChemReact1: a 2^2 with centres: x1^2 equals x2^2 at every run
    with pytest.raises(SurrogateError, match="the column of Temp\\^2 is aliased with Time\\^2"):
        surrogate.fit(_frame(B1), ["Time", "Temp"], "Yield", coding=CODING)
    with pytest.raises(SurrogateError, match="model must be one of"):
        surrogate.fit(_frame(B1), ["Time", "Temp"], "Yield", model="cubic")


def test_unblocked_sequential_table_equals_rsm():
    d = pd.concat([_frame(B1), _frame(B2)], ignore_index=True)
    a = surrogate.fit(d, ["Time", "Temp"], "Yield", coding=CODING).sequential_anova
    for src, df, ss in (("FO(Time, Temp)", 2, 9.626), ("TWI(Time, Temp)", 1, 0.063),
                        ("PQ(Time, Temp)", 2, 17.779), ("Residual", 8, 69.730),
                        ("Lack of fit", 3, 40.557), ("Pure error", 5, 29.173)):
        assert a.loc[src, "df"] == df
        assert a.loc[src, "sum_sq"] == pytest.approx(ss, abs=6e-4), src
    assert a.loc["PQ(Time, Temp)", "F"] == pytest.approx(1.0199, abs=6e-5)
    assert a.loc["Lack of fit", "F"] == pytest.approx(2.3170, abs=6e-5)


def test_doe_fit_block_and_model_options(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    d = pd.concat([_frame(B1, "B1"), _frame(B2, "B2")], ignore_index=True)
    d.to_csv(tmp_path / "chem.csv", index=False)
    repo = Path(__file__).resolve().parents[2]
    run = lambda *a: subprocess.run(  # noqa: E731
        [sys.executable, "-m", "doe", "fit", str(tmp_path / "chem.csv"), "--factors", "Time,Temp",
         "--response", "Yield", "--coding", "Time=80:90,Temp=170:180", *a],
        capture_output=True, text=True, cwd=repo, env={"PYTHONPATH": str(repo), "PATH": "/usr/bin:/bin"})
    r = run("--block", "Block", "--out", str(tmp_path / "s.json"))
    assert r.returncode == 0, r.stderr
    assert "Block[B2]   -4.45753" in r.stdout
    assert surrogate.load(tmp_path / "s.json").coefficients.loc["Block[B2]", "coef"] == pytest.approx(-4.45753, abs=5e-6)
    r = run("--model", "first-order")
    assert r.returncode == 0 and "first-order model in Time, Temp" in r.stdout
    r = run("--block", "Blk")
    assert r.returncode == 2 and r.stderr.strip().endswith("block column 'Blk' not in the data; columns are "
                                                           "['Time', 'Temp', 'Yield', 'Block']")


def test_canonical_at_a_block_predicts_that_block(chem_blocked):
    b2 = chem_blocked.at_block("B2")
    xs = b2.canonical["stationary_natural"]
    assert b2.canonical["predicted"] == pytest.approx(float(b2.predict(**xs)))
    assert chem_blocked.canonical["predicted"] - b2.canonical["predicted"] == pytest.approx(4.457530 / 2, abs=6e-7)


def test_units_are_never_guessed():
    d = _frame(B1)
    rs = surrogate.fit(d, ["Time", "Temp"], "Yield", coding=CODING, model="first-order")
    assert rs.response_unit == "" and "Yield [" not in rs.summary()
    d2 = d.rename(columns={"Yield": "Yield [%]"})
    assert surrogate.fit(d2, ["Time", "Temp"], "Yield [%]", coding=CODING, model="first-order").response_unit == "%"


def test_conservative_limit_reason_names_the_bound():
    rs = surrogate.fit(_frame(B1), ["Time", "Temp"], "Yield", coding=CODING, model="first-order")
    r = rs.limit("Time", target=86.0, Temp=175.0, confidence=0.95)
    assert r.reason.startswith("the one-sided 95% upper prediction bound meets the target")
    assert rs.limit("Time", target=86.0, Temp=175.0).reason.startswith("the whole range meets the target")


def test_identical_runs_count_once_and_real_replicates_stay():
    from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort

    d = face_centred_ccd(HOBM_CODING, centre=3)
    d["peak_force"] = hobm_effort(d.friction, d.mass, d.acceleration)
    names = list(HOBM_CODING)
    collapsed = surrogate.fit(d, names, "peak_force", coding=HOBM_CODING, collapse_replicates=True)
    distinct = surrogate.fit(d.drop_duplicates(), names, "peak_force", coding=HOBM_CODING)
    kept = surrogate.fit(d, names, "peak_force", coding=HOBM_CODING)  # the default counts every run
    # the documented rule: the same factor values and an identical response -> one run
    np.testing.assert_array_equal(collapsed.params, distinct.params)
    np.testing.assert_array_equal(collapsed.cov_params, distinct.cov_params)
    assert collapsed.stats["n"] == 15 and kept.stats["n"] == 17
    assert collapsed.stats["collapsed_replicates"]["dropped"] == {16: 15, 17: 15} or \
        collapsed.stats["collapsed_replicates"]["dropped"] == {15: 14, 16: 14}
    assert "lack-of-fit mean square" in collapsed.stats["residual_variance_is"]
    assert "identical runs counted once" in collapsed.summary()
    # ChemReact's centre replicates differ: all kept, nothing recorded
    d2 = pd.concat([_frame(B1, "B1"), _frame(B2, "B2")], ignore_index=True)
    rs = surrogate.fit(d2, ["Time", "Temp"], "Yield", coding=CODING, block="Block", collapse_replicates=True)
    assert rs.stats["n"] == 14 and "collapsed_replicates" not in rs.stats


def test_diagnostics_name_the_run_id_not_the_row_position():
    """An influential run is named by results.csv's run_id, not by a 0-based row."""
    from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort

    d = face_centred_ccd(HOBM_CODING, centre=1)
    d["peak_force"] = hobm_effort(d.friction, d.mass, d.acceleration)
    d.loc[3, "peak_force"] += 25.0  # one outlier: the largest Cook's distance is this run's
    names = list(HOBM_CODING)
    plain = surrogate.fit(d, names, "peak_force", coding=HOBM_CODING)
    # results.csv numbers runs from 1 and a failed run is left out: ids are not positions
    d.insert(0, "run_id", np.arange(1, len(d) + 1) + 100)
    rs = surrogate.fit(d.drop(index=[0]), names, "peak_force", coding=HOBM_CODING)
    assert plain.influence["cooks_d"].idxmax() == 3
    assert rs.influence["cooks_d"].idxmax() == 104
    assert list(rs.influence.index) == list(range(102, 102 + len(d) - 1))
    assert "Cook's distance" in rs.summary() and "(run 104)" in rs.summary()
    from surrogate._persistence import from_dict

    assert list(from_dict(rs.to_dict()).influence.index) == list(rs.influence.index)
