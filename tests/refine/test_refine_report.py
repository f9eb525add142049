"""The report's headline of a refined folder: the refined limit, the simulator-measured error
beside it, the tolerance when it was not reached, and a warning for a surrogate that is not
adequate, at the headline and on every limit figure."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from doe.pipeline import run_study
from doe.report import build_report
from doe.report.build import inadequate
from refine_backend import max2_limit
from refine_cases import study_text


_CACHE: dict = {}


@pytest.fixture
def refined(tmp_path_factory, refine_model):
    """The max2 response refined with the quadratic kind on a small budget: the tolerance is missed."""
    if "out" in _CACHE:
        return _CACHE["out"]
    tmp = tmp_path_factory.mktemp("rep")
    p = tmp / "s.toml"
    p.write_text(study_text(shape="max2", friction_high=30.0, validation=10,
                            tail='\n[refine]\nkind = "quadratic"\nbudget = 12\nbatch = 6\n'))
    s = run_study(p, out=tmp / "out", workers=2)
    _CACHE["page"] = build_report(tmp / "out").read_text()
    _CACHE["out"] = (tmp / "out", s)
    return _CACHE["out"]


def _text(page: str, start: str, length: int = 4000) -> str:
    i = page.index(start)
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", page[i:i + length]))


def test_headline_states_the_measured_error_and_the_missed_tolerance(refined):
    out, s = refined
    page = _CACHE["page"]
    limits = pd.read_csv(out / "limits.csv")
    # limits.csv's errors are the simulator's: the closed form's limit at each grid point
    exact = np.array([max2_limit(f, m) for f, m in zip(limits.friction, limits.mass)])
    assert limits.simulator_limit.to_numpy() == pytest.approx(exact, abs=1e-3)
    worst = float(np.max(np.abs(limits.nominal_limit - exact) / exact))
    head = _text(page, 'id="summary"')
    want = f"{100 * worst:.2g} %"
    assert f"Within {want} of the simulator on {len(limits)} grid points it never trained on" in head
    assert "The tolerance of 1 % was NOT reached" in head and "stopped at the budget" in head
    # the headline limit is the refined surrogate's (surrogate.json), not the paper's quadratic
    centre = s.surrogate.limit("acceleration", target=120.0, friction=17.5, mass=30.0).value
    assert re.search(r'id="summary-limit">([^<]+)<', page).group(1) == f"{float(centre):.4g}"
    # the paper's method stays, side by side
    assert "the paper&#x27;s method" in page or "the paper's method" in page
    assert 'id="methods"' in page and 'id="fig-limit_nominal_conservative"' in page


def test_a_surrogate_that_is_not_adequate_is_flagged_at_the_headline_and_on_limit_figures(refined):
    out, _ = refined
    import surrogate

    paper = surrogate.load(out / "surrogate_quadratic.json")
    head = surrogate.load(out / "surrogate.json")
    # the kinked max2 response: the paper's quadratic on the CCD fails its validation
    assert inadequate(paper).startswith("NOT adequate")
    page = _CACHE["page"]
    assert ('id="headline-warning"' in page) == bool(inadequate(head))
    # the limit figures of the paper's quadratic carry the warning in their caption
    for fig in ("limit_vs_", "limit_map"):
        m = re.search(rf'<figure id="fig-{fig}[^"]*">.*?<figcaption>(.*?)</figcaption>', page, re.S)
        assert m and "Warning: the paper&#x27;s quadratic is NOT adequate" in m.group(1).replace("'", "&#x27;")
    assert page.count('class="warn limit-warning"') >= 1
