"""Shared inputs of the DOE engine tests (a module of its own: the test
folders' conftest modules cannot be imported by name)."""

from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]

FAKE_STUDY = """\
[study]
name = "fake_ccd"
seed = 7
model = "fake_hobm"

[[factors]]
name = "friction"
units = "N*m"
low = 4.0
high = 12.0

[[factors]]
name = "mass"
units = "kg"
parameter = "payload_mass"
low = 20.0
high = 50.0

[[factors]]
name = "acceleration"
units = "m/s^2"
low = 1.0
high = 3.0

[design]
type = "ccd"
face = "circumscribed"
alpha = "rotatable"
center = 1

[trajectory]
cruise_speed = 0.6

[[responses]]
name = "peak_force"

[analysis]
target = 120.0
validation_runs = 5
fit = false
"""


def stored_runs(db) -> int:
    """Runs in the result store ``db`` (a runs.sqlite) so far: 0 before it or its table exists.

    Read-only and without the store's lock, so a test can watch a campaign that is running.
    """
    import sqlite3

    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1.0)
        try:
            return con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:  # no file yet, or no table yet
        return 0


def run_fake_study(root: Path, replace=(), name: str = "study.toml", out: str = "out") -> tuple[Path, Path]:
    """Write FAKE_STUDY with ``replace`` pairs as ``root/name`` and run it whole into ``root/out``.

    For module-scoped fixtures, which run before the function-scoped ``fake_model``
    fixture: the fake model is registered for the run alone. Returns ``(study file, folder)``;
    the tests copy the folder (a finished folder is its files: the manifest keys them by
    content and the run record by the study file's path and text, not by the folder's path).
    """
    import pytest

    from doe.pipeline import run_study
    from sim_backend import registry

    body = FAKE_STUDY
    for old, new in replace:
        if old not in body:
            raise KeyError(old)
        body = body.replace(old, new)
    path = root / name
    path.write_text(body)
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(registry.BACKENDS, "fake_hobm", "fakebackend:FakeBackend")
        run_study(path, out=root / out)
    return path, root / out
