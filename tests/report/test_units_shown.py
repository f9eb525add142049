"""One spelling of a unit for people: the terminal, the notebook views and the report show
``N·m`` and ``m/s²`` for the study's ``N*m`` and ``m/s^2``; what scripts read (``--json``,
``surrogate.json``, ``to_frame``) keeps the study's own spelling."""

from __future__ import annotations

import json
import re

import pytest

from shipped_folders import shipped_like_folder


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    from doe.report import build_report

    out = shipped_like_folder("cable_lift_ccd", tmp_path_factory.mktemp("units") / "ccd")
    build_report(out)
    return out


def _cli(capsys, *argv) -> str:
    from doe.cli import main

    assert main(list(argv)) == 0
    return capsys.readouterr().out


def test_doe_limit_and_the_report_spell_the_same_quantity_alike(folder, capsys):
    page = (folder / "report.html").read_text(encoding="utf-8")
    # the study file spells them in ASCII
    study = json.loads((folder / "study.json").read_text())["study"]
    assert {f["name"]: f["units"] for f in study["factors"]} == {"friction": "N*m", "mass": "kg",
                                                                 "acceleration": "m/s^2"}
    line = re.search(r'<p class="answer-line">(.*?)</p>', page, re.S).group(1)
    limit, unit = re.search(r'id="answer-limit">([^<]+)</span>([^<]*)</b>', line).groups()
    where = re.search(r"limit at (.*?):", line).group(1)
    assert unit.strip() == "m/s²" and where == "friction = 30 N·m, mass = 30 kg"

    text = _cli(capsys, "limit", str(folder / "surrogate.json"), "--set", "friction=30", "--set", "mass=30")
    value = re.search(r"^value: +(\S+) (\S+)$", text, re.M)
    assert value.groups() == (limit, unit.strip())  # the same number in the same unit
    assert "at friction = 30 N·m, mass = 30 kg" in text
    assert "N*m" not in text and "m/s^2" not in text

    # doe run's closing lines say it the same way
    from doe.answer import headline_answer

    said = headline_answer(folder)["lines"][0]
    assert f"limit {limit} {unit.strip()} at {where} " in said

    # a table over a grid heads its columns with the same spelling
    grid = _cli(capsys, "limit", str(folder), "--set", "friction=30", "--set", "mass=20,40")
    assert "friction [N·m]" in grid and "acceleration limit [m/s²]" in grid and "*" not in grid


def test_json_and_the_files_keep_the_study_spelling(folder, capsys):
    import surrogate

    doc = json.loads(_cli(capsys, "limit", str(folder / "surrogate.json"), "--set", "friction=30",
                          "--set", "mass=30", "--json"))
    assert doc["unit"] == "m/s^2"
    rs = surrogate.load(folder / "surrogate.json")
    assert rs.units["friction"] == "N*m" and rs.units["acceleration"] == "m/s^2"
    lim = rs.limit(at={"friction": 30.0, "mass": 30.0})
    assert "limit [m/s^2]" in lim.to_frame().columns  # what a script indexes by
    # what a person reads of the same objects
    assert "limit [m/s²]" in lim._repr_html_() and "m/s^2" not in lim._repr_html_()
    shown = rs._repr_html_()
    assert "N·m" in shown and "N*m" not in shown
    assert "friction [N·m]" in rs.summary() and "N*m" not in rs.summary()
