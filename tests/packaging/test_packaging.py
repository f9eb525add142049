"""Packaging: what a plain (non-editable) install carries, and `doe init`."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from doe.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_every_package_folder_is_listed_in_pyproject():
    """pyproject lists its packages (studies/ is mapped in): a new sub-package must be added."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(cfg["packages"])
    found = set()
    for top in ("doe", "surrogate", "sim_backend"):
        for d in [ROOT / top, *(p for p in (ROOT / top).rglob("*") if p.is_dir())]:
            if d.name == "__pycache__" or not any(f.is_file() and f.suffix in {".py", ".xml", ".md"}
                                                  for f in d.iterdir()):
                continue
            found.add(".".join(d.relative_to(ROOT).parts))
    assert found <= listed, f"add to [tool.setuptools] packages: {sorted(found - listed)}"
    assert cfg["package-dir"]["doe._studies"] == "studies"


def test_license_matches_pyproject():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    for pkg in ("doe", "surrogate", "sim_backend"):
        assert (ROOT / pkg / "py.typed").exists()


def test_init_writes_the_shipped_study_byte_for_byte(tmp_path, capsys):
    assert main(["init", "cable_lift_ccd", "--dir", str(tmp_path)]) == 0
    assert (tmp_path / "cable_lift_ccd.toml").read_bytes() == (ROOT / "studies" / "cable_lift_ccd.toml").read_bytes()
    # a second init refuses to overwrite, in one line, exit 2
    assert main(["init", "cable_lift_ccd", "--dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already exists" in err[0] and "--force" in err[0]


def test_init_lists_and_refuses_unknown(tmp_path, capsys):
    assert main(["init", "--list"]) == 0
    out = capsys.readouterr().out
    shipped = sorted(p.stem for p in (ROOT / "studies").glob("*.toml"))
    assert [ln.split(":")[0] for ln in out.strip().splitlines()] == shipped
    assert main(["init", "nope", "--dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no shipped study 'nope'" in err and "cable_lift_ccd" in err
    assert not any(tmp_path.iterdir())
