"""A model's own report section is a plug-in: registered once, rendered with no edit to doe/report/.

A toy model (the fake model of tests/doe) declares a section kind nobody else has and
registers its plug-in; its report must carry that section, in the model's place, and
none of the sections other models declare.
"""

from __future__ import annotations

import pytest

from sim_backend.model import ReportSection


@pytest.fixture(autouse=True)
def _fake(fake_model):
    """The fake model registered as fake_hobm (tests/conftest.py)."""


def test_a_model_registers_its_own_section_and_gets_it(write_study, tmp_path, monkeypatch):
    from doe.pipeline import run_study
    from doe.report import build_report
    from doe.report.html import p
    from doe.report.sections import SECTIONS, ReportSectionPlugin
    from fakebackend import FakeBackend

    seen = []

    def render(page, sf, units):
        seen.append(sf.name)
        sec = page.section("toy-section", "The toy model's own section")
        sec.parts.append(p(f"{len(sf.results)} runs of {sf.name}"))

    monkeypatch.setattr(FakeBackend, "report_sections", (ReportSection("toy"),))
    monkeypatch.setitem(SECTIONS._entries, "toy", ReportSectionPlugin("toy", lambda sf: True, render))
    s = run_study(write_study(), out=tmp_path / "out", workers=1)
    page = build_report(tmp_path / "out").read_text()
    assert seen and set(seen) == {"fake_ccd"}  # doe run renders it, and doe report again
    assert f"{len(s.results)} runs of fake_ccd" in page and 'id="toy-section"' in page
    for other in ("oscillation", "coupled", "joint-utilisation"):
        assert f'id="{other}"' not in page
    # the core of the page holds for any model: the summary and the campaign, and the surrogate's
    # sections when the study fits one
    assert 'id="summary"' in page and 'id="campaign"' in page
    assert ('id="profiler"' in page) == (tmp_path / "out" / "surrogate.json").is_file()


def test_an_unregistered_section_kind_is_left_out(write_study, tmp_path, monkeypatch):
    from doe.pipeline import run_study
    from doe.report import build_report
    from fakebackend import FakeBackend

    from doe.report.inputs import load_folder
    from doe.report.sections import SECTIONS, model_sections

    monkeypatch.setattr(FakeBackend, "report_sections", (ReportSection("nobody_renders_this"),))
    run_study(write_study(), out=tmp_path / "out", workers=1)
    sf = load_folder(tmp_path / "out")
    # the folder records the model's declaration; no plug-in answers it, and none of the others is drawn
    assert [s_["kind"] for s_ in sf.model["report_sections"]] == ["nobody_renders_this"]
    assert "nobody_renders_this" not in SECTIONS and model_sections(sf) == []
    page = build_report(tmp_path / "out").read_text()
    assert 'id="campaign"' in page
    assert not any(f'id="{i}"' in page for i in ("oscillation", "coupled", "joint-utilisation"))
