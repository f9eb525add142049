"""A new surrogate kind gets a whole report with no edit to doe/report/.

A toy kind (a plane fitted by least squares: one module's worth, tests/doe/toykind.py,
registered in ``surrogate.KINDS``) is fitted to a shipped-like folder and the report built: every
section that needs only the common interface appears, its numbers are the kind's own
(the answer's limit is the plane's closed-form root), and nothing probes it for a
polynomial's or a GP's attributes.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from surrogate import KINDS
from toykind import PLANE_KIND


@pytest.fixture
def plane_kind(monkeypatch):
    monkeypatch.setitem(KINDS, "plane", PLANE_KIND)


def test_a_toy_kind_gets_a_full_report(plane_kind, tmp_path):
    import sys
    from pathlib import Path

    import pandas as pd

    import surrogate
    from doe.report import build_report

    sys.path.insert(0, str(Path(__file__).parent))
    from shipped_folders import shipped_like_folder

    folder = shipped_like_folder("cable_lift_ccd", tmp_path / "ccd")
    table = pd.read_csv(folder / "results.csv")
    old = surrogate.load(folder / "surrogate.json")
    rs = surrogate.fit(table, list(old.factors), old.response, kind="plane", coding=old.coding,
                       units=old.units, response_unit=old.response_unit, question=old.question.to_dict())
    rs.save(folder / "surrogate.json")
    page = build_report(folder).read_text()
    for section in ("answer", "prediction-profiler", "surface", "limit-curves", "diagnostics", "campaign"):
        assert f'id="{section}"' in page, section
    assert 'id="coefficients"' not in page  # a polynomial's tables are not asked of it
    # the answer is the plane's own root: b0 + b_f u_f + b_m u_m + b_a u_a = target at the centre
    back = surrogate.load(folder / "surrogate.json")
    q = back.question
    others = {f: 0.5 * sum(back.coding[f]) for f in back.factors if f != q.solve}
    k = back.factors.index(q.solve)
    u = (q.target - back.beta[0]) / back.beta[1 + k]  # every other factor at its centre: u = 0
    lo, hi = back.coding[q.solve]
    exact = 0.5 * (lo + hi) + 0.5 * (hi - lo) * u
    shown = float(re.search(r'id="answer-limit">([^<]+)<', page).group(1))
    assert shown == pytest.approx(float(back.limit(at=others).value), rel=1e-3)
    if lo < exact < hi:
        assert shown == pytest.approx(exact, rel=1e-3)
