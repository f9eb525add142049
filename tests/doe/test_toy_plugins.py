"""A new design type, executor, model and surrogate kind are each one object and one registry line:
a toy of each, registered here, runs a whole ``doe run`` campaign together."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from doe.designs import DESIGNS, DesignType, Option
from doe.execution import EXECUTORS, Executor, LocalExecutor
from doe.runner import run_campaign
from fakebackend import FakeBackend
from sim_backend import registry
from surrogate import KINDS
from toykind import PLANE_KIND


def _corners_design() -> DesignType:
    """The 2^k corners of the box, then ``center`` centre points."""

    def read(t, k):
        return {"center": t.int("center", 1, minimum=0)}

    def coded(options, k, seed):
        corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * k, indexing="ij")).reshape(k, -1).T
        return np.vstack([corners, np.zeros((options["center"], k))])

    return DesignType("a corner design", 1, (Option("center", "integer >= 0", 1, (), "centre points last"),),
                      read, coded, runs=lambda options, k: 2**k + options["center"])


class CountingExecutor(LocalExecutor):
    """One thread, counting the chunks it runs."""

    name = "counting"
    chunks = 0

    @classmethod
    def from_options(cls, model, prepared, workers, scheduler):
        return cls(model, prepared, 1)

    def map(self, chunks, traces=False):
        for i, outcomes in super().map(chunks, traces):
            type(self).chunks += 1
            yield i, outcomes


class ToyModel(FakeBackend):
    """The fake model under another name, with a response of its own."""

    name = "toy_model"
    responses = {**FakeBackend.responses, "twice": "N"}

    def run_batch(self, prepared, points, nthread=1, traces=False):
        out = super().run_batch(prepared, points, nthread, traces)
        for o in out:
            o.responses["twice"] = 2.0 * o.responses["peak_force"]
        return out


@pytest.fixture
def toys(monkeypatch):
    monkeypatch.setitem(DESIGNS, "corners", _corners_design())
    monkeypatch.setitem(EXECUTORS, "counting", CountingExecutor)
    monkeypatch.setitem(registry.BACKENDS, "toy_model", "test_toy_plugins:ToyModel")
    CountingExecutor.chunks = 0


def test_the_built_ins_are_registered():
    assert {"ccd", "box-behnken", "full-factorial", "lhs"} <= set(DESIGNS)
    assert {"local", "dask"} <= set(EXECUTORS)
    assert {"cable_lift_hobm", "coupled_lwr"} <= set(registry.BACKENDS)
    assert isinstance(EXECUTORS["local"](FakeBackend(), None, 1), Executor)


def test_a_study_runs_with_a_toy_design_executor_and_model(toys, write_study, tmp_path):
    path = write_study(replace=[
        ('model = "fake_hobm"', 'model = "toy_model"'),
        ('type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\ncenter = 1', 'type = "corners"\ncenter = 2'),
        ('name = "peak_force"', 'name = "peak_force"\n\n[[responses]]\nname = "twice"'),
        ("fit = false", "fit = false\n\n[execution]\nexecutor = \"counting\"\nbatch_size = 4")])
    s = run_campaign(path, out=tmp_path / "out")
    results = pd.read_csv(tmp_path / "out" / "results.csv")
    assert len(results) == 2**3 + 2 and (results.status == "done").all()
    np.testing.assert_array_equal(results.twice, 2.0 * results.peak_force)
    assert s.runs_simulated == 9  # the two centre points are one run
    assert CountingExecutor.chunks == 3 and s.timings["executor"] == "counting"


def test_a_study_fits_and_answers_with_a_toy_surrogate_kind(toys, write_study, tmp_path, monkeypatch):
    import surrogate

    monkeypatch.setitem(KINDS, "plane", PLANE_KIND)
    path = write_study(replace=[
        ('model = "fake_hobm"', 'model = "toy_model"'),
        ('type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\ncenter = 1', 'type = "corners"\ncenter = 1'),
        ("fit = false", 'solve = "acceleration"\nsurrogate = "plane"\nlimit_checks = [[8.0, 35.0]]')])
    run_campaign(path, out=tmp_path / "out")
    rs = surrogate.load(tmp_path / "out" / "surrogate.json")
    assert rs.kind == "plane"
    # the plane is the least-squares fit of the corner runs (and centres): its coefficients are
    # numpy's lstsq of the coded design against the results, recomputed here
    res = pd.read_csv(tmp_path / "out" / "results.csv")
    coded = np.column_stack([(res[f] - 0.5 * sum(rs.coding[f])) / (0.5 * (rs.coding[f][1] - rs.coding[f][0]))
                             for f in rs.factors])
    beta, *_ = np.linalg.lstsq(np.column_stack([np.ones(len(res)), coded]), res["peak_force"], rcond=None)
    np.testing.assert_allclose(rs.beta, beta, rtol=1e-12)
    # the limit check compared the plane's own limit with the simulator's at the point asked
    check = pd.read_csv(tmp_path / "out" / "limit_check.csv")
    assert check[["friction", "mass"]].values.tolist() == [[8.0, 35.0]]
    assert check["surrogate_limit"].iloc[0] == pytest.approx(
        rs.limit("acceleration", target=120.0, at={"friction": 8.0, "mass": 35.0}).value, rel=1e-9)


def test_an_unknown_name_lists_the_registered_ones_closest_first(toys):
    from doe.errors import DesignError, HobmError

    with pytest.raises(DesignError, match=r"unknown design type 'corner'; did you mean 'corners'\?"):
        DESIGNS.load("corner")
    with pytest.raises(HobmError, match=r"unknown executor 'countin'; did you mean 'counting'\?.*'local'"):
        EXECUTORS.load("countin")
