"""Script payloads in every text a user or a results folder supplies are shown, never run.

A results folder is written with payloads in the study name, the description,
a factor's name and units, the response's name and a failure reason (and the
timings' notes); the report is rendered and opened in headless Chromium. Each
payload would, if it ran, log an error and change ``document.title``; the page's
only scripts of its own are the profiler's (``id="profiler-data"``, its JSON, and
``id="profiler-code"``), which log nothing, so any other script element, console
message, error or changed title is a payload running.
"""

from __future__ import annotations

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd
import pytest

REPORT_TESTS = Path(__file__).resolve().parents[1] / "report"
if str(REPORT_TESTS) not in sys.path:
    sys.path.insert(0, str(REPORT_TESTS))

from chromium import check_page, executable  # noqa: E402
import report_folders as rf  # noqa: E402
from doe.report import build_report  # noqa: E402
from doe.report.html import esc, table  # noqa: E402


def _payloads(tag: str) -> dict[str, str]:
    """Payloads that log ``XSS-<tag>`` and set the title if they ever run."""
    run = f"console.error('XSS-{tag}');document.title='XSS-{tag}'"
    return {
        "img": f"<img src=x onerror=\"{run}\">",
        "script": f"<script>{run}</script>",
        "attr": f"\"><svg onload=\"{run}\">",
        "quote": f"'><img src=x onerror={run.replace(' ', '')}>",
        "js": f"javascript:{run}",
    }


#: names end up in figure file names too, so no "/" in them (file names are the store's concern)
FACTOR = "mass<img src=x onerror=document.title='XSS-factor'>"
RESPONSE = "peak_effort\"><svg onload=document.title='XSS-response'>"


def _rename(folder: Path, columns: dict[str, str]) -> None:
    for name in ("design.csv", "results.csv", "validation.csv"):
        df = pd.read_csv(folder / name)
        df.rename(columns=columns).to_csv(folder / name, index=False)


def _poisoned_ccd(folder: Path) -> Path:
    import surrogate

    rf.make_ccd_folder(folder)
    _rename(folder, {"mass": FACTOR, "mass_coded": f"{FACTOR}_coded", "peak_effort": RESPONSE})
    res = pd.read_csv(folder / "results.csv")
    p = _payloads("reason")
    res["reason"] = res["reason"].astype(object)
    res.loc[res["status"] != "done", "reason"] = " ".join(p.values())
    res.to_csv(folder / "results.csv", index=False)

    info = json.loads((folder / "study.json").read_text())
    st = info["study"]
    st["name"] = "study" + _payloads("name")["script"] + _payloads("name")["attr"]
    st["description"] = " ".join(_payloads("description").values())
    units = {"friction": " ".join(_payloads("units").values()), FACTOR: "kg" + _payloads("units2")["img"],
             "acceleration": "m/s^2$x$"}
    for f in st["factors"]:
        if f["name"] == "mass":
            f["name"] = FACTOR
        f["units"] = units[f["name"]]
    st["responses"] = [RESPONSE if r == "peak_effort" else r for r in st["responses"]]
    st["analysis"]["response"] = RESPONSE
    (folder / "study.json").write_text(json.dumps(info))
    t = json.loads((folder / "timings.json").read_text())
    t["notes"] = [_payloads("note")["script"]]
    (folder / "timings.json").write_text(json.dumps(t))

    done = res[res["status"] == "done"]
    names = ["friction", FACTOR, "acceleration"]
    coding = {n: (lo, hi) for (_, _, lo, hi), n in zip(rf.FACTORS, names)}
    rs = surrogate.fit(done, names, RESPONSE, coding=coding, units=units, response_unit="N" + _payloads("runit")["img"],
                       study_hash="a" * 64)
    val = pd.read_csv(folder / "validation.csv")
    rs.validate(val[val["status"] == "done"])
    rs.save(folder / "surrogate.json")
    return folder


def _poisoned_oscillation(folder: Path) -> Path:
    rf.make_oscillation_folder(folder)
    name = "friction<img src=x onerror=document.title='XSS-oscfactor'>"
    for csv in ("design.csv", "results.csv"):
        df = pd.read_csv(folder / csv)
        df.rename(columns={"friction": name, "friction_coded": f"{name}_coded"}).to_csv(folder / csv, index=False)
    info = json.loads((folder / "study.json").read_text())
    info["study"]["factors"][0].update(name=name, units=" ".join(_payloads("oscunits").values()))
    info["study"]["analysis"]["solve"] = name
    (folder / "study.json").write_text(json.dumps(info))
    return folder


def _assert_inert(html_path: Path, workdir: Path) -> str:
    text = html_path.read_text(encoding="utf-8")
    # the only script elements are the profiler's own
    import re

    tags = re.findall(r"<script\b[^>]*>", text, flags=re.I)
    assert all(t in ('<script type="application/json" id="profiler-data">', '<script id="profiler-code">')
               for t in tags), tags
    # no payload's markup survives as markup
    for bad in ("<script>", "<img src=x", "<svg onload", "onerror=\"", "onload=\""):
        assert bad not in text
    assert "&lt;script&gt;" in text  # they are there, as text
    page = check_page(html_path, workdir)
    assert page.errors == [] and page.console == []
    title = page.dom.split("<title>", 1)[1].split("</title>", 1)[0]
    assert title.startswith("hobm-doe report: ")  # a payload would have set it to "XSS-..."
    assert page.broken == []
    return text


def _assert_svgs_are_text(folder: Path) -> None:
    """Every SVG figure parses as XML and holds no script or event handler: the payloads are text."""
    svgs = list((folder / "figures").glob("*.svg"))
    assert svgs
    for svg in svgs:
        root = ET.parse(svg).getroot()
        for el in root.iter():
            assert not el.tag.endswith("script")
            assert not any(k.lower().startswith("on") for k in el.attrib)


def test_esc_escapes_markup_and_both_quotes():
    assert esc("<a href='x' title=\"y\">&") == "&lt;a href=&#x27;x&#x27; title=&quot;y&quot;&gt;&amp;"


def test_table_escapes_headers_cells_and_its_id():
    html = table(pd.DataFrame({"<b>": ["<i>"]}), table_id='t"><script>', caption="<u>")
    assert "<b>" not in html and "<i>" not in html and "<u>" not in html and "<script>" not in html


@pytest.mark.skipif(executable() is None, reason="chromium not installed (tools/test.sh installs it)")
def test_ccd_report_runs_no_payload(tmp_path):
    folder = _poisoned_ccd(tmp_path / "ccd")
    text = _assert_inert(build_report(folder, svg=True), tmp_path / "chromium")
    # each field is shown, escaped: the reader sees what was typed
    assert esc(_payloads("description")["img"]) in text
    assert esc(_payloads("reason")["attr"]) in text
    assert "mass&lt;img src=x onerror=document.title=&#x27;XSS-factor&#x27;&gt;" in text
    _assert_svgs_are_text(folder)


@pytest.mark.skipif(executable() is None, reason="chromium not installed (tools/test.sh installs it)")
def test_oscillation_report_runs_no_payload(tmp_path):
    folder = _poisoned_oscillation(tmp_path / "osc")
    _assert_inert(build_report(folder, svg=True), tmp_path / "chromium")
    _assert_svgs_are_text(folder)
