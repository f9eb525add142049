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
from doe.report.answer import inadequate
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
    # every limit figure carries its own model's warning in its caption: the headline's (the
    # refined surrogate, unverified here) and, in the paper's method, the paper's quadratic's
    for fig, who in (("limit_vs_", "the refined surrogate"), ("limit_map", "the refined surrogate"),
                     ("paper_limit_vs_", "the paper&#x27;s quadratic")):
        m = re.search(rf'<figure id="fig-{fig}[^"]*">.*?<figcaption>(.*?)</figcaption>', page, re.S)
        assert m and f"Warning: {who} is NOT adequate" in m.group(1).replace("'", "&#x27;")
    assert page.count('class="warn limit-warning"') >= 1


def test_every_number_of_the_page_is_the_headline_surrogates_at_the_same_point(refined):
    """The answer block, its table, the summary and the window section speak for surrogate.json."""
    import html as htmllib

    import surrogate

    out, _ = refined
    page = _CACHE["page"]
    rs = surrogate.load(out / "surrogate.json")
    fixed = {f: 0.5 * sum(rs.coding[f]) for f in rs.factors if f != "acceleration"}
    lim = rs.limit("acceleration", at=fixed)
    for tag in ("answer-limit", "summary-limit"):
        assert re.search(rf'id="{tag}">([^<]+)<', page).group(1) == f"{float(lim.value):.4g}"
    assert re.search(r'id="answer-safe">([^<]+)<', page).group(1) == f"{float(lim.safe):.4g}"
    said = re.search(r'id="answer-verification"[^>]*>(.*?)</p>', page, re.S).group(1)
    said = htmllib.unescape(re.sub(r"<[^>]+>", "", said))
    note = str(lim.verification_note)
    assert said == note[:1].upper() + note[1:]
    # the answer table: five friction levels by three of mass, nominal / safe at 3 digits
    table = page[page.index('id="answer-table"'):page.index("</table>", page.index('id="answer-table"'))]
    cells = re.findall(r"<td class=\"num\"><b>([^<]+)</b>(?: <span class=\"safe\">/ ([^<]+)</span>)?</td>", table)
    fr, ms = np.linspace(*rs.coding["friction"], 5), np.linspace(*rs.coding["mass"], 3)
    want = []
    for m in ms:
        res = rs.limit("acceleration", at={"friction": fr, "mass": float(m)})
        want += [(f"{a:.3g}", f"{b:.3g}" if np.isfinite(b) else "") for a, b in zip(res.value, res.safe)]
    assert cells == want
    # best friction and its window: the headline's optimum and window at the nominal point
    opt = rs.optimum("friction", at={f: v for f, v in {**fixed, "acceleration": 0.5 * sum(rs.coding["acceleration"])}.items()
                                     if f != "friction"})
    assert float(re.search(r'id="summary-best">([^<]+)<', page).group(1)) == pytest.approx(float(opt.value), rel=1e-3)
    # ... and the friction window there is surrogate.json's, each end at the summary's 3 digits
    at = {f: v for f, v in {**fixed, "acceleration": 0.5 * sum(rs.coding["acceleration"])}.items() if f != "friction"}
    win = rs.window("friction", at=at)
    said = re.search(r'id="summary-window">(.*?)</span>', page, re.S).group(1)
    want = [f"{float(a):.3g} to {float(b):.3g}" for a, b in (win.intervals or [])]
    assert want and re.findall(r"([-\d.e+]+ to [-\d.e+]+)", said) == want
    # the profiler evaluates the headline, not the paper's quadratic
    import json

    data = json.loads(re.search(r'<script type="application/json" id="profiler-data">(.*?)</script>', page, re.S).group(1))
    assert data.get("kind") != "quadratic" or rs.kind == "quadratic"


def test_every_id_of_a_refined_page_is_unique(refined):
    import collections

    ids = collections.Counter(re.findall(r'\sid="([^"]+)"', _CACHE["page"]))
    assert ids and not [i for i, n in ids.items() if n > 1]


def test_a_damaged_refined_surrogate_is_a_one_line_error(refined, tmp_path, capsys):
    """doe report on a refined folder whose surrogate.json was cut short: exit 2, one line naming it."""
    import shutil

    from doe.cli import main

    out, _ = refined
    folder = tmp_path / "copy"
    shutil.copytree(out, folder)
    (folder / "surrogate.json").write_text('{"format": "hobm-doe.response-surface", "kind": "gp"')
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "surrogate.json" in err[0] and "Traceback" not in err[0]
