"""``doe workspace``, driven in-process on a shipped study."""

from __future__ import annotations

import re
from pathlib import Path

from doe.cli import main

STUDIES = Path(__file__).resolve().parents[2] / "studies"


def _study_with_output(tmp_path: Path, monkeypatch) -> tuple[Path, Path]:
    # a study's output is relative to the current folder
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "results"
    text = (STUDIES / "coupled_torques.toml").read_text()
    text = text.replace('model = "coupled_lwr"', 'model = "coupled_lwr"\noutput = "results"', 1)
    study = tmp_path / "coupled.toml"
    study.write_text(text)
    return study, out


def test_workspace_writes_maps_into_the_study_output_and_prints_margins(tmp_path, capsys, monkeypatch):
    study, out = _study_with_output(tmp_path, monkeypatch)
    assert main(["workspace", str(study), "--svg"]) == 0
    printed = capsys.readouterr().out
    out = out / "workspace"  # where doe report looks for them
    for name in ("workspace_top", "workspace_side"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert b"<svg" in (out / f"{name}.svg").read_bytes()[:2000]
        assert f"workspace/{name}.png, .svg" in printed
    # the coupled study's README promises |sin phi2| >= 0.86 on the nominal path
    hobm = float(re.search(r"HOBM min \|sin\(phi2\)\| = ([\d.]+) at t = [\d.]+ s, position \[", printed).group(1))
    assert hobm >= 0.86
    lwr = float(re.search(r"LWR min inverse condition number = ([\d.]+) at t = ", printed).group(1))
    assert lwr > 0.02
    assert "flagged segments: none" in printed
    assert re.search(r"column placement .* gain \+[\d.]+", printed)
    assert "doe run: the path is accepted" in printed


def test_workspace_out_option_and_a_bad_study_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[study]\nname = "x"\nmodel = "no_such_model"\n')
    assert main(["workspace", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("doe workspace: error: ") and "\n" not in err
    assert main(["workspace", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml" in capsys.readouterr().err
    assert main(["workspace", str(bad), "--hobm-min-margin", "1.5"]) == 2
    assert "--hobm-min-margin" in capsys.readouterr().err


def test_workspace_writes_pngs_only_unless_asked_and_drops_svgs_no_longer_asked_for(tmp_path, capsys):
    import json

    study = tmp_path / "coupled.toml"
    study.write_text((STUDIES / "coupled_torques.toml").read_text())
    out = tmp_path / "maps"
    assert main(["workspace", str(study), "--out", str(out), "--svg"]) == 0
    pngs = {n: (out / f"{n}.png").read_bytes() for n in ("workspace_top", "workspace_side")}
    assert sorted(p.name for p in out.glob("*.svg")) == ["workspace_side.svg", "workspace_top.svg"]
    capsys.readouterr()
    assert main(["workspace", str(study), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert not list(out.glob("*.svg")) and "svg" not in printed
    assert not any(n.endswith(".svg") for n in json.loads((out / "manifest.json").read_text())["files"])
    # the same maps, whether or not their SVGs were drawn with them
    assert {n: (out / f"{n}.png").read_bytes() for n in pngs} == pngs
