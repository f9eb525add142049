"""Every size is bounded before it is built: augmentations, fits, GP documents; running out of memory is one line."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from doe.cli import main
from folder_checks import one_line, tree


@pytest.fixture
def finished(write_study, tmp_path, doe):
    out = tmp_path / "out"
    study = write_study()
    code, _, err = doe("run", study, "--out", out, "--quiet")
    assert code == 0, err
    return study, out


@pytest.mark.parametrize("add", ["lhs:200000", "lhs:1000000000", "center:99990"])
def test_augment_counts_its_runs_against_max_runs_before_making_them(finished, doe, add):
    study, out = finished
    before = tree(out)
    code, _, err = doe("augment", out, "--add", add, "--study", study)
    line = one_line(err)
    assert code == 2 and f"--add {add}: the design would have" in line and "max_runs = 100,000" in line, line
    assert tree(out) == before


def test_augment_within_max_runs_still_adds(finished, doe):
    study, out = finished
    code, _, err = doe("augment", out, "--add", "center:2", "--study", study)
    assert code == 0, err


def _table(path, n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (n, 2))
    pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "y": 1 + x[:, 0] + x[:, 1] ** 2}).to_csv(path, index=False)
    return path


def test_doe_fit_refuses_more_rows_than_its_bound(tmp_path, doe):
    table = _table(tmp_path / "t.csv", 100_001)
    code, _, err = doe("fit", table, "--factors", "a,b", "--response", "y", "--out", tmp_path / "s.json")
    assert code == 2 and f"{table}: more than 100,000 rows" in one_line(err)
    assert not (tmp_path / "s.json").exists()


def test_a_gp_fit_refuses_more_runs_than_its_bound(tmp_path, doe):
    table = _table(tmp_path / "t.csv", 5_001)
    code, _, err = doe("fit", table, "--factors", "a,b", "--response", "y", "--kind", "gp",
                       "--out", tmp_path / "s.json")
    line = one_line(err)
    assert code == 2 and "5,001 training runs; a Gaussian process takes at most 5,000" in line, line
    assert not (tmp_path / "s.json").exists()


def test_a_crafted_gp_document_is_refused_by_its_size_before_it_is_read(tmp_path, doe):
    table = _table(tmp_path / "t.csv", 20)
    doc_path = tmp_path / "s.json"
    code, _, err = doe("fit", table, "--factors", "a,b", "--response", "y", "--kind", "gp", "--out", doc_path)
    assert code == 0, err
    doc = json.loads(doc_path.read_text())
    doc["model"]["X_train_coded"] = doc["model"]["X_train_coded"] * 2000
    doc["model"]["y_train"] = doc["model"]["y_train"] * 2000
    doc_path.write_text(json.dumps(doc))
    code, _, err = doe("limit", doc_path, "--solve", "a", "--target", "2", "--set", "b=0")
    line = one_line(err)
    assert code == 2 and "40,000 training runs; a Gaussian process takes at most 5,000" in line, line


def test_running_out_of_memory_anyway_is_one_line(write_study, tmp_path, capsys, monkeypatch):
    import doe.campaign.plan as plan

    def no_memory(*a, **k):
        raise MemoryError

    monkeypatch.setattr(plan, "prepare_design", no_memory)
    code = main(["design", str(write_study()), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and one_line(err).startswith("doe design: error: out of memory")
    assert not (tmp_path / "out").exists()


def _factors(k: int) -> str:
    return "".join(f'[[factors]]\nname = "f{i}"\nparameter = "p{i}"\nlow = 1.0\nhigh = 2.0\n\n'
                   for i in range(k))


@pytest.mark.parametrize("k", [17, 27])
def test_a_ccd_of_many_factors_is_refused_from_its_run_count_at_once(write_study, doe, tmp_path, k):
    text = ('[study]\nname = "many"\nmodel = "fake_hobm"\n\n' + _factors(k)
            + '[design]\ntype = "ccd"\n\n[analysis]\ntarget = 1.0\nsolve = "f0"\n')
    study = write_study(text)
    code, _, err = doe("design", study, "--out", tmp_path / "out")
    line = one_line(err)
    assert code == 2 and f"ccd with {k} factors makes" in line and "max_runs = 100,000" in line, line
    assert not (tmp_path / "out").exists()


def test_limit_checks_of_many_other_factors_are_refused_before_the_grid_is_made(write_study, doe, tmp_path):
    text = ('[study]\nname = "many"\nmodel = "fake_hobm"\n\n' + _factors(8)
            + '[design]\ntype = "lhs"\nruns = 20\n\n[analysis]\ntarget = 1.0\nsolve = "f0"\n')
    code, _, err = doe("design", write_study(text), "--out", tmp_path / "out")
    line = one_line(err)
    assert code == 2 and "[analysis.limit_checks]" in line and "78,125 points, more than 10,000" in line, line


def test_a_refine_grid_is_refused_from_its_levels_alone(doe, tmp_path):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "studies" / "cable_lift_ccd.toml").read_text()
    study = tmp_path / "grid.toml"
    study.write_text(text.replace("grid = 5   ", "grid = 3000", 1))
    code, _, err = doe("design", study, "--out", tmp_path / "out")
    line = one_line(err)
    assert code == 2 and "[refine.grid]" in line and "3000 x 3000 = 9,000,000 points, more than 10,000" in line, line
