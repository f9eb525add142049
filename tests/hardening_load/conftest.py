"""Helpers of the load-time hardening tests: a study file from the shipped one, a refusal check."""

from __future__ import annotations

from pathlib import Path

import pytest

from doe.cli import main

REPO = Path(__file__).resolve().parents[2]
CCD = (REPO / "studies" / "cable_lift_ccd.toml").read_text()
OSC = (REPO / "studies" / "oscillation_vs_friction.toml").read_text()


@pytest.fixture
def study_file(tmp_path):
    """Write the shipped CCD study (or ``base``) with text replacements; return its path."""

    def _write(*replace: tuple[str, str], base: str = CCD, name: str = "study.toml",
               design: str | None = None) -> Path:
        body = base
        if design is not None:  # the whole [design] table, e.g. 'type = "lhs"\nruns = 12'
            head, rest = body.split("[design]\n", 1)
            body = head + "[design]\n" + design + "\n\n[" + rest.split("\n[", 1)[1]
        for old, new in replace:
            if old not in body:
                raise KeyError(old)  # a test typo, not a user mistake
            body = body.replace(old, new, 1)
        path = tmp_path / name
        path.write_text(body)
        return path

    return _write


@pytest.fixture
def refused(tmp_path, capsys):
    """Run ``doe ARGS`` and assert: exit 2, one line on stderr holding every ``needle``, nothing written.

    "Nothing written" is checked on ``tmp_path/out`` (pass ``--out`` there) and on
    the files of tmp_path, which must be the same before and after.
    """

    def _check(args: list[str], *needles: str) -> str:
        before = sorted(p.name for p in tmp_path.iterdir())
        code = main([str(a) for a in args])
        err = capsys.readouterr().err.strip()
        assert code == 2, err
        lines = err.splitlines()
        assert len(lines) == 1 and "Traceback" not in err, err
        for n in needles:
            assert n in lines[0], lines[0]
        assert sorted(p.name for p in tmp_path.iterdir()) == before
        assert not (tmp_path / "out").exists()
        return lines[0]

    return _check
