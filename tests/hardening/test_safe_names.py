"""No writes outside the folder: names from user text stay file names in the folder."""

from __future__ import annotations

import json
import os

import pytest

from doe.cli import main
from doe.folder.atomic import OutputError, safe_child, safe_name, write_text_atomic


@pytest.mark.parametrize("name", ["contour_friction_payload_mass", "limit_vs_acceleration",
                                  "fig10_oscillation", "12", "a.b-c+d", "Reibung_µ"])
def test_safe_names_are_unchanged(name):
    assert safe_name(name) == name


@pytest.mark.parametrize("name", ["x/" + "../" * 30 + "PWNED", "..", ".", "", ".hidden", "a\\b",
                                  "a\nb", "a\x00b", "<img src=x onerror=alert(1)>", "C:evil",
                                  "a" * 500, "\u202egnp.exe", "a b"])
def test_unsafe_names_become_one_component(name, tmp_path):
    s = safe_name(name)
    assert s and s not in (".", "..") and not s.startswith(".")
    assert "/" not in s and "\\" not in s and "\0" not in s and s.isprintable()
    assert len(s) <= 120 and s != name
    assert safe_child(tmp_path, name, ".png").parent == tmp_path


def test_different_names_never_share_a_file():
    names = ["a b", "a_b", "a/b", "a\tb", "a\\b", "a?b"]
    assert len({safe_name(n) for n in names}) == len(names)
    assert safe_name("a_b") == "a_b"


def test_suffix_must_be_safe(tmp_path):
    with pytest.raises(OutputError, match="suffix"):
        safe_child(tmp_path, "fig", "/../../x")


def test_a_link_at_the_name_is_replaced_not_followed(tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    folder = tmp_path / "out"
    folder.mkdir()
    os.symlink(outside, folder / "fig.png")
    write_text_atomic(safe_child(folder, "fig", ".png"), "new")
    assert outside.read_text() == "keep"
    assert not (folder / "fig.png").is_symlink() and (folder / "fig.png").read_text() == "new"


def test_crafted_factor_name_in_a_folder_writes_nothing_outside(write_study, tmp_path):
    """The issue's reproduction: a surrogate factor named ``x/`` + ``../`` * n + ``PWNED``."""
    out = tmp_path / "deep" / "a" / "b" / "out"
    # the folder's tables and surrogate only: the report under test is the one `doe report` draws below
    assert main(["run", str(write_study(replace=[("fit = false", "fit = true")])), "--out", str(out),
                 "--quiet", "--no-report"]) == 0
    assert not (out / "figures").exists()
    # enough ../ to climb from figures/ to the root of the file system
    evil = "x/" + "../" * (len((out / "figures").resolve().parts) + 2) + "PWNED"
    doc = (out / "surrogate.json").read_text().replace("friction", json.dumps(evil)[1:-1])
    (out / "surrogate.json").write_text(doc)
    for name in ("design.csv", "results.csv", "validation.csv"):
        head, rest = (out / name).read_text().split("\n", 1)
        (out / name).write_text(head.replace("friction", evil) + "\n" + rest)
    before = {p for p in tmp_path.rglob("*") if out not in p.parents}
    assert main(["report", str(out)]) == 0
    after = {p for p in tmp_path.rglob("*") if out not in p.parents}
    assert after == before
    assert not list(os.scandir("/")) or not any("PWNED" in e.name for e in os.scandir("/"))
    crafted = [p.name for p in (out / "figures").iterdir() if "PWNED" in p.name]
    # drawn, inside the folder, under one sanitised name each
    assert crafted and all(safe_name(p.rsplit(".", 1)[0]) == p.rsplit(".", 1)[0] for p in crafted)
