"""The profiler evaluates the headline model itself in the browser: a GP and a maximum of GPs.

Driven in headless Chromium (sliders set by script, readouts and the page's raw
numbers read back), every number must be the surrogate's own to 1e-9 relative:
``rs.predict``, ``rs.predict_interval`` (both kinds, every offered level; a maximum's
at the Bonferroni level of its components), ``rs.limit`` and
``rs.limit(confidence=...)``, and the safe limit of a verified question.
The page carries no script or style from outside.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import surrogate
from chromium import executable, move_sliders
from doe.report.profiler import profiler_data, profiler_html

pytestmark = pytest.mark.skipif(executable() is None, reason="chromium is not installed")

CODING = {"a": (0.0, 2.0), "b": (-1.0, 1.0)}
TARGET = 3.0
REL = 1e-9


def _page(rs, side="upper") -> str:
    return ("<!doctype html><html><head><meta charset='utf-8'></head><body>"
            + profiler_html(rs, TARGET, "a", side) + "</body></html>")


def _data(seed=4, n=24) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    df = pd.DataFrame({"a": rng.uniform(0, 2, n), "b": rng.uniform(-1, 1, n)})
    # two smooth mechanisms; their maximum has a ridge where they trade places
    df["p1"] = 1.0 + 1.2 * df.a + 0.8 * df.b ** 2
    df["p2"] = 0.5 + 1.6 * df.a - 0.9 * df.b
    df["y"] = np.maximum(df.p1, df.p2)
    return df


@pytest.fixture(scope="module")
def kinds():
    df = _data()
    q = {"target": TARGET, "side": "upper", "solve": "a"}
    gp = surrogate.fit(df, ["a", "b"], "y", kind="gp", coding=CODING, question=q)
    mx = surrogate.fit(df, ["a", "b"], "y", kind="maximum", components=["p1", "p2"], component_kind="gp",
                       coding=CODING, question=q)
    # a verified question: the page shows the safe limit with the stored margin
    mx.verification = {"status": "verified", "safe_margin": 0.0123}
    return {"gp": gp, "maximum": mx}


def _close(got, want):
    if want is None or not np.isfinite(want):
        return got is None
    return got is not None and abs(got - want) <= REL * max(1.0, abs(want))


@pytest.mark.parametrize("kind", ["gp", "maximum"])
def test_every_readout_is_the_surrogates_own_number(kinds, kind, tmp_path):
    rs = kinds[kind]
    assert profiler_data(rs, TARGET, "a")["kind"] == "exact"
    page = _page(rs)
    assert "<script src" not in page and "<link" not in page
    rng = np.random.default_rng(1)
    settings = []
    for level, ikind in (("0.9", "confidence"), ("0.95", "prediction"), ("0.99", "confidence"),
                         ("0.95", "confidence")):
        settings.append({"a": float(rng.uniform(0, 2)), "b": float(rng.uniform(-1, 1)),
                         "__level": level, "__kind": ikind})
    shown = move_sliders(page, settings, tmp_path)
    assert len(shown) == len(settings)
    for s, got in zip(settings, shown):
        raw, x = got["raw"], got["x"]
        lv = float(s["__level"])
        assert _close(raw["y"], float(rs.predict(**x)))
        lo, hi = rs.predict_interval(**x, kind=s["__kind"], level=lv)
        assert _close(raw["lo"], float(lo)) and _close(raw["hi"], float(hi))
        lim = rs.limit("a", target=TARGET, b=x["b"])
        assert raw["status"] == lim.status
        assert _close(raw["limit"], float(lim.value))
        cons = rs.limit("a", target=TARGET, b=x["b"], confidence=lv)
        assert _close(raw["conservative"], float(cons.value))
        if kind == "maximum" and np.isfinite(lim.value):
            assert _close(raw["safe"], float(lim.safe))  # the nominal limit moved by the stored margin


def test_the_lower_side_is_the_mirrored_first_crossing(tmp_path):
    df = _data(seed=9)
    df["y"] = 5.0 - df.p1  # falling in a: the smallest feasible a is wanted
    rs = surrogate.fit(df, ["a", "b"], "y", kind="gp", coding=CODING,
                       question={"target": TARGET, "side": "lower", "solve": "a"})
    settings = [{"a": 1.0, "b": float(b)} for b in (-0.9, -0.2, 0.4, 0.95)]
    shown = move_sliders(_page(rs, side="lower"), settings, tmp_path)
    for got in shown:
        lim = rs.limit("a", target=TARGET, side="lower", b=got["x"]["b"])
        assert got["raw"]["status"] == lim.status and _close(got["raw"]["limit"], float(lim.value))


def test_sliders_cover_the_design_range_and_extrapolation_is_a_switch(kinds):
    rs = kinds["gp"]
    design = pd.DataFrame({"a": [-0.4, 2.4], "b": [0.0, 0.0]})  # axial points beyond the coding
    data = profiler_data(rs, TARGET, "a", design=design)
    assert data["range"]["a"] == [0.0, 2.0] and data["range_extrap"]["a"] == [-0.4, 2.4]
    page = profiler_html(rs, TARGET, "a", design=design)
    assert 'id="profiler-slider-0"' in page and 'min="0.0" max="2.0"' in page
    assert 'id="profiler-extrapolate"' in page
