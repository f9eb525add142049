"""Sizes beyond the machine are refused at load; running out of memory is never a run's result."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from doe.errors import ResourceError
from sim_backend.backend import Parameter, RunOutcome
from sim_backend.model import AnalysisDefaults, Model

STUDY = "studies/cable_lift_ccd.toml"


@pytest.mark.parametrize("design, needle", [
    ('type = "full-factorial"\nlevels = 1000000', "1,000,000,000,000,000,000 runs"),
    ('type = "full-factorial"\nlevels = [100000, 100000, 2]', "20,000,000,000 runs"),
    ('type = "lhs"\nruns = 1000000000000', "1,000,000,000,000 runs"),
    ('type = "ccd"\ncenter = 1000000000', "1,000,000,014 runs"),
    ('type = "ccd"\ncenter = [10, 1000000000]', "1,000,000,024 runs"),
    ('type = "box-behnken"\ncenter = 100000', "100,012 runs"),
])
def test_designs_too_large_are_refused_before_allocating(study_file, refused, tmp_path, design, needle):
    study = study_file(design=design)
    refused(["design", study, "--out", tmp_path / "out"], str(study), "[design]", needle,
            "max_runs = 100,000")


def test_a_24_factor_ccd_is_refused(study_file, refused, tmp_path):
    factors = "".join(f'[[factors]]\nname = "f{i}"\nlow = 0.0\nhigh = 1.0\n\n' for i in range(24))
    text = study_file().read_text()
    head, rest = text.split("[[factors]]", 1)
    body = head + factors + "[design]" + rest.split("[design]", 1)[1]
    study = tmp_path / "k24.toml"
    study.write_text(body.replace('solve = "acceleration"\n', "").replace(
        "limit_checks = [[30.0, 30.0], [20.0, 25.0], [40.0, 35.0]]", ""))
    refused(["design", study, "--out", tmp_path / "out"], "[design]", "24 factors", f"{2**24 + 2 * 24 + 1:,} runs")  # 2^24 + 2 x 24 + the shipped study's one centre point


def test_max_runs_can_be_raised_on_purpose(study_file, tmp_path, capsys):
    from doe.cli import main

    # the shipped study's GP refinement would be refused at this size (docs/study_files.md):
    # the paper's quadratic refines any size
    study = study_file(('executor = "local"', 'executor = "local"\nmax_runs = 200000'),
                       ("[refine]\n", '[refine]\nkind = "quadratic"\n'),
                       design='type = "box-behnken"\ncenter = 100000')
    assert main(["design", str(study), "--out", str(tmp_path / "d")]) == 0
    assert len(pd.read_csv(tmp_path / "d" / "design.csv")) == 100_012
    # the terminal gets the design's first and last runs, not 100,012 lines
    out = capsys.readouterr().out.splitlines()
    assert out[-1].endswith("(100,012 runs; 20 of them printed)") and len(out) < 30
    assert out[1].split()[0] == "1" and out[-2].split()[0] == "100012"


def test_validation_runs_beyond_max_runs_are_refused(study_file, refused, tmp_path):
    study = study_file(("validation_runs = 20", "validation_runs = 1000000000000"))
    refused(["run", study, "--out", tmp_path / "out", "--quiet"], "[analysis.validation_runs]",
            "max_runs = 100,000")


@pytest.mark.parametrize("replace, key", [
    (("dwell = 3.0", "dwell = 1e7"), "[trajectory.dwell]"),
    (("elbow = \"right\"", "elbow = \"right\"\ntimestep = 1e-9"), "[model.timestep]"),
    (("low = 0.6", "low = 1e-300"), "[factors[2]]"),
])
def test_a_run_too_long_to_hold_is_refused_at_load(study_file, refused, tmp_path, replace, key):
    study = study_file(replace, design='type = "ccd"\nface = "faced"')
    line = refused(["run", study, "--out", tmp_path / "out", "--quiet"], str(study), key, "GiB", "time steps")
    assert "more than the 1 GiB one run may take" in line


@pytest.mark.parametrize("setting", ["timestep=1e-9", "dwell=1e7", "acceleration=1e-300"])
def test_doe_simulate_refuses_a_run_too_long_to_hold(refused, setting):
    line = refused(["simulate", STUDY, "--set", setting], setting.split("=")[0], "GiB")
    assert "more than the 1 GiB one run may take" in line


def test_run_memory_estimate_is_steps_times_bytes():
    from sim_backend.cable_lift import BYTES_PER_STEP, CableLiftBackend, move_of, resolve

    v = resolve({"timestep": 0.001, "dwell": 2.0})
    need, key, _ = CableLiftBackend()._run_bytes(v)
    assert need == pytest.approx((move_of(v).duration / 0.001 + 1) * BYTES_PER_STEP)
    assert key == "timestep"


class OutOfMemoryModel(Model):
    """Runs above x = 0.5 raise MemoryError while ``hungry`` (as a real model would on a full machine)."""

    name = "oom_model"
    parameters = {"x": Parameter("x", 0.5, "-", "the factor", low=0.0, high=1.0)}
    responses = {"y": "-"}
    capabilities = frozenset({"simulate"})
    analysis_defaults = AnalysisDefaults(target=1.0, response="y")

    def __init__(self, hungry: bool):
        self.hungry = hungry

    def run_batch(self, prepared, points, nthread=1, traces=False):
        out = []
        for p in points:
            if self.hungry and p["x"] > 0.5:
                raise MemoryError
            out.append(RunOutcome("done", {"y": 2.0 * p["x"] + 1.0}, "", 1))
        return out


OOM_STUDY = """\
[study]
name = "oom"
model = "oom_model"

[[factors]]
name = "x"
low = 0.0
high = 1.0

[design]
type = "full-factorial"
levels = 5

[[responses]]
name = "y"

[analysis]
fit = false

[execution]
batch_size = 1
"""


def test_memory_exhaustion_stops_the_campaign_and_stores_nothing_for_the_run(tmp_path, capsys):
    from doe.runner import run_campaign

    study = tmp_path / "oom.toml"
    study.write_text(OOM_STUDY)
    out = tmp_path / "out"
    with pytest.raises(ResourceError, match="out of memory"):
        run_campaign(study, out=out, backend=OutOfMemoryModel(hungry=True), workers=1)
    assert not (out / "results.csv").exists()
    # the machine has memory again: the runs that ran out are simulated, none was stored as failed
    summary = run_campaign(study, out=out, backend=OutOfMemoryModel(hungry=False), workers=1)
    res = pd.read_csv(out / "results.csv")
    assert (res["status"] == "done").all()
    assert res["y"].tolist() == [2.0 * x + 1.0 for x in (0.0, 0.25, 0.5, 0.75, 1.0)]
    assert summary.runs_simulated == 2  # x = 0.75 and 1.0: the three below were stored the first time
    assert not math.isnan(res["y"].iloc[-1])


def test_memory_exhaustion_is_one_line_on_the_command_line(tmp_path, capsys, monkeypatch):
    from doe.cli import main
    from sim_backend import registry

    monkeypatch.setattr(registry, "get_backend", lambda name: OutOfMemoryModel(hungry=True))
    study = tmp_path / "oom.toml"
    study.write_text(OOM_STUDY)
    assert main(["run", str(study), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "out of memory" in err[0]


# -- a fit made impossible by failed runs is still reported ---------------
class MostlyFailingModel(OutOfMemoryModel):
    """Runs above x = 0.3 fail (a diverged simulation, say): two of five remain for a three-term fit."""

    name = "failing_model"

    def run_batch(self, prepared, points, nthread=1, traces=False):
        return [RunOutcome("failed", {"y": math.nan}, f"diverged at x = {p['x']:g} <b>", 1) if p["x"] > 0.3
                else RunOutcome("done", {"y": 2.0 * p["x"] + 1.0}, "", 1) for p in points]


def test_a_fit_made_impossible_by_failures_still_writes_results_and_report(tmp_path, capsys, monkeypatch):
    from doe.cli import main
    from sim_backend import registry

    monkeypatch.setattr(registry, "get_backend", lambda name: MostlyFailingModel(hungry=False))
    study = tmp_path / "fail.toml"
    study.write_text(OOM_STUDY.replace("fit = false", "fit = true\nvalidation_runs = 0"))
    out = tmp_path / "o"
    assert main(["run", str(study), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fit impossible" in err[0] and "report.html" in err[0]
    res = pd.read_csv(out / "results.csv")
    assert res["status"].tolist() == ["done", "done", "failed", "failed", "failed"]
    assert not (out / "surrogate.json").exists()
    html = (out / "report.html").read_text()
    assert 'id="failures"' in html
    for x in ("0.5", "0.75", "1"):
        assert f"diverged at x = {x} &lt;b&gt;" in html  # each failure and its reason, escaped
