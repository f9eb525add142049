"""The report's prediction profiler in headless Chromium: sliders moved by script, numbers against rs.predict."""

from __future__ import annotations

import numpy as np
import pytest

import surrogate
from chromium import executable, move_sliders

pytestmark = pytest.mark.skipif(executable() is None, reason="chromium is not installed")


def test_sliders_move_the_prediction_interval_and_limit_exactly(ccd_report, tmp_path):
    folder, out = ccd_report
    page = out.read_text(encoding="utf-8")
    assert "<script src" not in page and "http://" not in page.replace("http://www.w3.org/2000/svg", "")
    rs = surrogate.load(folder / "surrogate.json")
    rng = np.random.default_rng(3)
    settings = []
    for _ in range(4):  # the profiler's sliders move in steps of 1/1000 of their range
        s = {}
        for f in rs.factors:
            lo, hi = rs.coding[f]
            s[f] = float(np.round(rng.uniform(lo, hi), 3))
        settings.append(s)
    shown = move_sliders(page, settings, tmp_path)
    assert len(shown) == len(settings)
    for got in shown:
        x = got["x"]
        # slider values snap to their step: read back what the page used
        y = float(rs.predict(**x))
        lo, hi = rs.predict_interval(**x, kind="confidence", level=0.95)
        assert float(got["y"]) == pytest.approx(y, rel=5e-5)
        assert float(got["lo"]) == pytest.approx(float(lo), rel=5e-5)
        assert float(got["hi"]) == pytest.approx(float(hi), rel=5e-5)
        others = {f: v for f, v in x.items() if f != "acceleration"}
        lim = rs.limit("acceleration", target=120.0, **others)
        assert got["status"] == lim.status
        if np.isfinite(lim.value):
            assert float(got["limit"]) == pytest.approx(lim.value, rel=5e-5)
