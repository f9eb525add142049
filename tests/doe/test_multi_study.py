"""[[constraints]] and [[desirability]]: loader checks, one surrogate per response, the report section."""

from __future__ import annotations

import pytest

from doe.errors import StudyError
from doe.study import load_study

MULTI = [("[[responses]]\nname = \"peak_force\"",
          "[[responses]]\nname = \"peak_force\"\n\n[[responses]]\nname = \"residual_oscillation\""),
         ("validation_runs = 5\nfit = false", "validation_runs = 3\nlimit_checks = []")]
TABLES = """
[[constraints]]
response = "peak_force"
op = "<="
value = 120.0

[[constraints]]
response = "residual_oscillation"
op = "<="
value = 0.012

[[desirability]]
response = "peak_force"
goal = "maximize"
low = 60.0
high = 160.0

[[desirability]]
response = "residual_oscillation"
goal = "minimize"
low = 0.0
high = 0.02
importance = 2.0
"""


def test_loader_reads_and_checks_constraints_and_desirability(write_study):
    plain = load_study(write_study(replace=MULTI))
    st = load_study(write_study(name="m.toml", replace=MULTI).read_text() + TABLES)
    assert st.constraints[1] == {"response": "residual_oscillation", "op": "<=", "value": 0.012}
    assert st.desirability[1]["importance"] == 2.0 and st.desirability[0]["weight"] == 1.0
    assert plain.constraints == () and plain.to_dict()["constraints"] == []
    assert plain.hash() != st.hash()
    base = write_study(name="b.toml", replace=MULTI).read_text()
    for extra, msg in [
        ('[[constraints]]\nresponse = "torque"\nop = "<="\nvalue = 1', r"\[constraints\[0\].response\].*'torque'.*\[\[responses\]\]"),
        ('[[constraints]]\nresponse = "peak_force"\nop = "<"\nvalue = 1', r"\[constraints\[0\].op\].*allowed: '<=', '>='"),
        ('[[desirability]]\nresponse = "peak_force"\ngoal = "maximize"\nlow = 5\nhigh = 1', r"need low < high"),
        ('[[desirability]]\nresponse = "peak_force"\ngoal = "target"\nlow = 0\nhigh = 1\ntarget = 2',
         r"low < target < high"),
        ('[[desirability]]\nresponse = "peak_force"\ngoal = "best"\nlow = 0\nhigh = 1', r"allowed: 'maximize'"),
    ]:
        with pytest.raises(StudyError, match=msg):
            load_study(base + "\n" + extra + "\n")


def test_campaign_fits_each_response_and_the_report_shows_the_constraints(write_study, tmp_path):
    import numpy as np

    import surrogate
    from doe.pipeline import run_study
    from surrogate.multi import Constraint

    study = write_study(name="m.toml", replace=MULTI)
    study.write_text(study.read_text() + TABLES)
    out = tmp_path / "out"
    run_study(study, out=out)
    rs1 = surrogate.load(out / "surrogate.json")
    rs2 = surrogate.load(out / "surrogate_residual_oscillation.json")
    assert rs1.response == "peak_force" and rs2.response == "residual_oscillation"
    html = (out / "report.html").read_text()
    assert 'id="constrained-limits"' in html and 'id="desirability-optimum"' in html
    assert "fig-constraints_overlay" in html
    # the limit honouring both constraints is the smaller of the two first crossings
    cons = [Constraint("peak_force", "<=", 120.0), Constraint("residual_oscillation", "<=", 0.012)]
    t = surrogate.constrained_limit([rs1, rs2], cons, "acceleration", friction=4.0, mass=50.0)
    own = [rs1.limit("acceleration", target=120.0, friction=4.0, mass=50.0).value,
           rs2.limit("acceleration", target=0.012, friction=4.0, mass=50.0).value]
    np.testing.assert_allclose(t.limit.iloc[:2], own, rtol=0, atol=1e-7)
    assert t.limit.iloc[-1] == pytest.approx(min(own), abs=1e-7)


def test_report_shows_the_sequential_anova_and_steepest_paths_where_they_help():
    import itertools

    import numpy as np
    import pandas as pd

    import surrogate
    from doe.report.sections_rsm import PATH_DIST, rsm_tables

    class Sec:
        def __init__(self):
            self.parts = []

    pts = np.array(list(itertools.product([-1.0, 0.0, 1.0], repeat=2)))
    d = pd.DataFrame(pts, columns=["a", "b"]).assign(y=lambda t: 3 * t.a - 4 * t.b + 0.1 * t.a * t.b)
    fo = surrogate.fit(d, ["a", "b"], "y", coding={"a": (-1, 1), "b": (-1, 1)}, model="first-order")
    sec = Sec()
    rsm_tables(sec, fo, {})
    html = "".join(sec.parts)
    assert 'id="anova-sequential"' in html and 'id="steepest-ascent"' in html
    # first-order: the path is the straight line d b/|b| = d (0.6, -0.8) in coded units
    path = fo.steepest(dist=list(PATH_DIST))
    np.testing.assert_allclose(path["a_coded"], 0.6 * np.array(PATH_DIST), atol=1e-12)
    # a quadratic with its stationary point inside the region: no path tables
    q = surrogate.fit(d.assign(y=-(d.a ** 2) - d.b ** 2 + 0.1 * d.a), ["a", "b"], "y",
                      coding={"a": (-1, 1), "b": (-1, 1)})
    sec = Sec()
    rsm_tables(sec, q, {})
    assert "steepest" not in "".join(sec.parts)
