"""The conditions block names every surrogate behind the report's numbers: kind and training runs.

The kind and the run count are read back from the folder's JSON files (the
``kind`` key, absent for the paper's quadratic; ``statistics.n``) and must be
what the block states, for a plain folder, a refined one (the paper's quadratic
in surrogate_quadratic.json beside the refined GP in surrogate.json) and a
folder whose only surrogate is a GP.
"""

from __future__ import annotations

import html
import json
import re
import types

import pandas as pd
import pytest

import surrogate
from doe.report import conditions as cond
from doe.report.inputs import load_folder
from report_folders import FACTORS, make_ccd_folder, fit_surrogate


def _rows(sf) -> dict[str, str]:
    block = cond.conditions_block(sf, {})
    cells = re.findall(r'<tr><th class="text">(.*?)</th><td class="text">(.*?)</td></tr>', block)
    return {html.unescape(k): html.unescape(re.sub(r"<[^>]+>", "", v)) for k, v in cells}


def _on_file(path) -> tuple[str, int]:
    doc = json.loads(path.read_text())
    return doc.get("kind", "quadratic"), int(doc["statistics"]["n"])


def _gp(folder, with_validation: bool):
    res = pd.read_csv(folder / "results.csv")
    runs = res[res["status"] == "done"]
    if with_validation:
        val = pd.read_csv(folder / "validation.csv")
        runs = pd.concat([runs, val[val["status"] == "done"]], ignore_index=True)
    return surrogate.fit(runs, [f[0] for f in FACTORS], "peak_effort", kind="gp",
                         coding={n: (lo, hi) for n, _, lo, hi in FACTORS},
                         units={n: u for n, u, *_ in FACTORS} | {"peak_effort": "N"})


def test_plain_folder_names_its_quadratic_and_runs(tmp_path):
    folder = make_ccd_folder(tmp_path / "ccd")
    fit_surrogate(folder)
    kind, n = _on_file(folder / "surrogate.json")
    rows = _rows(load_folder(folder))
    assert rows["surrogate"].startswith(f"{kind}: ") and f"trained on {n} runs" in rows["surrogate"]
    assert not any(k.startswith("surrogate behind") for k in rows)


def test_refined_folder_names_both_surrogates_with_their_kinds_and_runs(tmp_path):
    folder = make_ccd_folder(tmp_path / "ccd")
    fit_surrogate(folder)
    (folder / "surrogate.json").rename(folder / "surrogate_quadratic.json")
    _gp(folder, with_validation=True).save(folder / "surrogate.json")  # the refined one trains on more runs
    (kq, nq), (kr, nr) = _on_file(folder / "surrogate_quadratic.json"), _on_file(folder / "surrogate.json")
    assert (kq, kr) == ("quadratic", "gp") and nr > nq
    rows = _rows(load_folder(folder))
    head, other = rows["surrogate behind the headline limit"], rows["surrogate behind the other numbers"]
    assert head.startswith(f"{kr}: ") and f"trained on {nr} runs" in head and "surrogate.json" in head
    assert other.startswith(f"{kq}: ") and f"trained on {nq} runs" in other
    assert "surrogate_quadratic.json" in other


def test_a_folder_whose_surrogate_is_a_gp_names_the_gp(tmp_path):
    folder = make_ccd_folder(tmp_path / "ccd")
    _gp(folder, with_validation=False).save(folder / "surrogate.json")
    kind, n = _on_file(folder / "surrogate.json")
    text = _rows(load_folder(folder))["surrogate"]
    assert text.startswith(f"{kind}: kernel ") and f"trained on {n} runs" in text
    assert "quadratic" not in text


def test_a_composite_kind_names_its_component_kind_and_components(tmp_path):
    # the attributes a composite kind carries (kind, component_kind, components, stats):
    # two fitted GPs as its components
    folder = make_ccd_folder(tmp_path / "ccd")
    parts = [_gp(folder, with_validation=False) for _ in range(2)]
    parts[1].response = "peak_effort_motion"
    rs = types.SimpleNamespace(kind="maximum", component_kind="gp", components=parts, response="peak_effort",
                               stats={"n": 15, "n_dropped": 1},
                               supports={"std": True, "interval": True, "closed_form": False})
    text = html.unescape(cond.surrogate_text(rs))
    assert text == ("maximum: the largest of 2 gp surrogates, one per component (peak_effort, "
                    "peak_effort_motion), of peak_effort, trained on 15 runs (1 dropped: failed or non-finite)")
    # the same from the JSON document's components (response.name)
    doc = types.SimpleNamespace(**{**vars(rs), "components": [p.to_dict() for p in parts]})
    assert html.unescape(cond.surrogate_text(doc)) == text


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_the_glossary_explains_every_limit_status_of_its_side(side):
    # the statuses rs.limit can return (the surrogate package's tables) each have a plain meaning
    from surrogate import inversion

    statuses = inversion.LIMIT_STATUSES if side == "upper" else inversion.LIMIT_STATUSES_LOWER
    text = cond.glossary(types.SimpleNamespace(side=side, surrogate=object()))
    for st in statuses:
        assert f"<dt><code>{st}</code></dt>" in text
    wrong = inversion.LIMIT_STATUSES_LOWER if side == "upper" else inversion.LIMIT_STATUSES
    for st in set(wrong) - set(statuses):  # the other side's words would only confuse
        assert f"<code>{st}</code>" not in text
    # a folder without a surrogate (the oscillation study) has no limit, window or optimum to explain
    assert "<code>" not in cond.glossary(types.SimpleNamespace(side=side, surrogate=None))


def test_fit_statistics_name_the_response_unit(tmp_path):
    folder = make_ccd_folder(tmp_path / "ccd")
    rs = fit_surrogate(folder)
    unit = json.loads((folder / "surrogate.json").read_text())["response"]["unit"]
    assert unit == "N"
    text = html.unescape(cond.fit_stats_table(rs.stats, rs.response_unit))
    assert "typical misfit of a design run [N]" in text and "[(N)²]" in text and "response unit" not in text
    text = html.unescape(cond.validation_table(dict(rs.validation), rs.response_unit))
    assert "[N]" in text and "response unit" not in text


def test_natural_coefficients_carry_response_over_term_units(tmp_path):
    # a natural-units coefficient times its term's factors gives the response: N / (their units)
    folder = make_ccd_folder(tmp_path / "ccd")
    rs = fit_surrogate(folder)  # friction N*m, mass kg, acceleration m/s^2, response N
    got = dict(zip(rs.terms, cond.term_units(rs)))
    assert got == {"Intercept": "N", "friction": "N/(N·m)", "mass": "N/kg", "acceleration": "N/(m/s²)",
                   "friction*mass": "N/((N·m)·kg)", "friction*acceleration": "N/((N·m)·(m/s²))",
                   "mass*acceleration": "N/(kg·(m/s²))", "friction^2": "N/(N·m)²", "mass^2": "N/kg²",
                   "acceleration^2": "N/(m/s²)²"}


def test_a_gp_folder_renders_with_the_exact_profiler_and_without_least_squares_tables(tmp_path):
    # [analysis] surrogate = "gp": the report took rs.terms and rs.influence of a quadratic and failed
    from doe.report import build_report

    folder = make_ccd_folder(tmp_path / "ccd")
    _gp(folder, with_validation=False).save(folder / "surrogate.json")
    page = build_report(folder).read_text()
    data = json.loads(re.search(r'<script type="application/json" id="profiler-data">(.*?)</script>', page).group(1))
    # the page carries the GP itself (tests/report/test_profiler_exact.py checks its numbers)
    assert data["kind"] == "exact" and data["model"]["type"] == "gp"
    assert "Exact: the page evaluates the fitted gp surrogate itself" in page
    assert "the least-squares diagnostics" in page
    assert 'id="coefficients"' not in page and 'id="fig-pareto_effects"' not in page
    assert 'id="fig-contour_friction_mass"' in page  # the surface maps need only rs.predict
