"""The study hash: a versioned canonical form of everything that shapes a study's results."""

from __future__ import annotations

import hashlib
import json

import doe.study.schema
from doe.study import load_study


def test_the_hash_is_the_sha256_of_the_versioned_canonical_form(write_study):
    st = load_study(write_study())
    d = st.to_dict()
    for volatile in ("path", "output", "description", "execution", "report"):
        d.pop(volatile)
    blob = json.dumps({"hash_version": doe.study.HASH_VERSION, "study": d, "fingerprint": "fp"},
                      sort_keys=True, default=str)
    assert st.hash("fp") == hashlib.sha256(blob.encode()).hexdigest()


def test_a_new_hash_version_hashes_every_study_anew(write_study, monkeypatch):
    st = load_study(write_study())
    before = st.hash("fp")
    monkeypatch.setattr(doe.study.schema, "HASH_VERSION", doe.study.HASH_VERSION + 1)
    assert st.hash("fp") != before


def test_the_canonical_form_holds_every_table_whether_given_or_not(write_study):
    d = load_study(write_study()).to_dict()
    assert d["refine"] is None and d["constraints"] == [] and d["desirability"] == []
    assert d["analysis"]["surrogate"] == "quadratic" and d["analysis"]["model"] == "quadratic"
    assert d["design"]["type"] == "ccd" and "center" in d["design"]


def test_where_and_how_a_study_runs_leave_its_hash_alone(write_study):
    plain = load_study(write_study())
    moved = load_study(write_study(name="other.toml"))
    assert plain.hash("fp") == moved.hash("fp") != plain.hash("other fingerprint")


def test_the_report_formats_leave_the_hash_alone(write_study):
    # [report] svg shapes which files are drawn, not any result: a folder keeps its runs and fit
    plain = load_study(write_study())
    svg = load_study(write_study(text=write_study().read_text() + "\n[report]\nsvg = true\n", name="svg.toml"))
    assert svg.report.svg and not plain.report.svg
    assert svg.hash("fp") == plain.hash("fp")
