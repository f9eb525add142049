"""``simulation_seconds`` counts the executor's batches only, never the fits between them.

The executor is wrapped so that each batch sleeps a known time, and
``surrogate.fit`` so that each fit sleeps a known time. Whatever the machine's
speed, the executor's sleeps are simulation (a lower bound of
``simulation_seconds``) and the fits' sleeps are not (``total`` minus them is
an upper bound, and so is the wall time of the phases that hold both). Counting
whole phases as simulation, as ``refine`` once was, puts the refinement's fits
inside and breaks that bound.
"""

from __future__ import annotations

import json
import time

import pytest

from doe.pipeline import run_study
from refine_cases import study_text

BATCH_SLEEP = 0.05  # [s] per executor batch
FIT_SLEEP = 0.1  # [s] per surrogate fit


class SlowExecutor:
    """An executor that sleeps ``BATCH_SLEEP`` in each batch, then delegates."""

    def __init__(self, inner, counter):
        self.inner, self.counter = inner, counter
        self.name, self.workers = inner.name, inner.workers

    def default_batch_size(self, n):
        return self.inner.default_batch_size(n)

    def map(self, chunks, traces=False):
        for i, outcomes in self.inner.map(chunks, traces=traces):
            time.sleep(BATCH_SLEEP)
            self.counter["batches"] += 1
            yield i, outcomes

    def close(self):
        self.inner.close()


@pytest.fixture
def slow(monkeypatch):
    import doe.execution
    import surrogate

    counter = {"batches": 0, "fits": 0}
    make = doe.execution.make_executor
    monkeypatch.setattr(doe.execution, "make_executor", lambda *a, **k: SlowExecutor(make(*a, **k), counter))
    fit = surrogate.fit

    def slow_fit(*a, **k):
        time.sleep(FIT_SLEEP)
        counter["fits"] += 1
        return fit(*a, **k)

    monkeypatch.setattr(surrogate, "fit", slow_fit)
    return counter


def test_simulation_seconds_holds_the_batches_and_not_the_refinement_fits(tmp_path, slow):
    study = tmp_path / "s.toml"
    study.write_text(study_text(shape="max2", friction_high=30.0, validation=10,
                                tail='\n[refine]\nkind = "quadratic"\nbudget = 12\nbatch = 6\n'))
    out = tmp_path / "out"
    run_study(study, out=out, workers=2, report=False)
    t = json.loads((out / "timings.json").read_text())
    sim, total = t["simulation_seconds"], t["total"]
    # design, validation, limit checks and two refinement rounds each ran batches, and fits ran between
    assert slow["batches"] >= 5 and slow["fits"] >= 3
    assert t["runs_simulated"] > 0
    # every batch's sleep is simulation ...
    assert sim >= slow["batches"] * BATCH_SLEEP
    # ... every fit's sleep is not: it lies outside, inside the same total
    assert sim + slow["fits"] * FIT_SLEEP <= total
    # every batch and every fit ran inside these four phases, so both sleeps fit in their sum;
    # counting the refine phase whole as simulation would count its fits' sleeps twice
    ph = t["phases"]
    assert sim + slow["fits"] * FIT_SLEEP <= ph["simulate"] + ph["fit"] + ph["limit_check"] + ph["refine"]

    # a rerun of the finished folder simulates nothing, and says so
    run_study(study, out=out, workers=2, report=False)
    t2 = json.loads((out / "timings.json").read_text())
    assert t2["runs_simulated"] == 0 and t2["simulation_seconds"] == 0.0
