"""The campaign's two engines on their own: the simulation service (a fake model, no campaign)
and the step loop (toy steps over a manifest, no model)."""

from __future__ import annotations

import math
import time

import pytest

from doe.campaign.simulation import SimulationService
from doe.campaign.steps import Context, Step, run_steps
from doe.errors import ResourceError
from doe.execution import LocalExecutor
from doe.folder.manifest import Manifest
from doe.folder.store import ResultStore
from doe.summary import Timings
from fakebackend import FakeBackend

POINTS = [{"friction": f, "payload_mass": 30.0, "acceleration": 1.5} for f in (4.0, 8.0, 8.0, 12.0)]


@pytest.fixture
def service(tmp_path):
    model = FakeBackend()
    prepared = model.prepare({})
    events = []
    with ResultStore(tmp_path) as store:
        yield SimulationService(store, LocalExecutor(model, prepared, 1), model.fingerprint(prepared),
                                require=("peak_force",), batch_size=2, progress=events.append), events


def test_the_service_simulates_what_is_missing_once_and_returns_what_is_stored(service):
    sim, events = service
    runs = sim.ensure(POINTS, "design")
    keys = sim.keys(POINTS)
    assert keys[1] == keys[2] and set(runs) == set(keys)  # a repeated point is one run
    assert sim.runs_simulated == 3 and sim.steps_simulated == 3000
    assert [r.responses["peak_force"] for r in map(runs.get, keys)] == [
        FakeBackend.force(p["friction"], 30.0, 1.5) for p in POINTS]
    assert [(e.phase, e.done, e.total) for e in events] == [("design", 0, 3), ("design", 2, 3), ("design", 3, 3)]
    again = sim.ensure(POINTS, "validation")
    assert sim.runs_simulated == 3 and again == runs and len(events) == 3  # stored: nothing simulated, told
    sim.ensure(POINTS[:1], "design", force=[True])
    assert sim.runs_simulated == 4
    sim.ensure(POINTS[3:], "limit", quiet=True, force=[True])
    assert len(events) == 5  # the forced design run told two events; the quiet one none


def test_a_stored_run_lacking_a_required_response_is_simulated_again(service):
    sim, _ = service
    sim.ensure(POINTS[:1], "design")
    sim.require = ("peak_force", "not_stored")
    sim.ensure(POINTS[:1], "design")
    assert sim.runs_simulated == 2


def test_running_out_of_memory_stores_nothing_and_says_so_in_one_line(service):
    sim, _ = service

    def oom(chunks, traces=False):
        raise MemoryError
        yield  # a generator, as every executor's map is

    sim.executor.map = oom
    with pytest.raises(ResourceError, match="out of memory while simulating: nothing was stored"):
        sim.ensure(POINTS, "design")
    assert sim.store.count() == 0 and sim.runs_simulated == 0


def test_the_wall_time_counted_is_the_executors(service):
    sim, _ = service
    sim.ensure(POINTS, "design")
    assert 0.0 < sim.simulation_seconds < math.inf


# -- the step loop --------------------------------------------------------------------------

def _context(tmp_path):
    return Context(tmp_path, Manifest(tmp_path, study="s1"), Timings(0.0), "s1")


def _writer(name, text, calls):
    def run(ctx, key):
        calls.append(name)
        (ctx.out / name).write_text(text)
        return [ctx.out / name]
    return run


def test_a_step_runs_then_is_kept_while_its_key_and_files_are_unchanged(tmp_path):
    calls = []
    key = {"value": "k1"}
    step = Step("a", _writer("a.csv", "1\n", calls), key=lambda ctx: key["value"],
                writes=lambda ctx: ["a.csv"], kept=lambda ctx, names: f"{names[0]} kept", phase="a")
    ctx = _context(tmp_path)
    run_steps([step], ctx)
    ctx.manifest.save()
    assert calls == ["a.csv"] and ctx.manifest.key("a.csv") == "k1" and "a" in ctx.clock.phases
    ctx = _context(tmp_path)
    run_steps([step], ctx)
    assert calls == ["a.csv"] and ctx.clock.notes == ["a.csv kept"] and ctx.files == []
    (tmp_path / "a.csv").write_text("2\n")  # edited by hand: made again
    run_steps([step], _context(tmp_path))
    assert calls == ["a.csv"] * 2
    key["value"] = "k2"  # what it reads changed: made again
    ctx = _context(tmp_path)
    run_steps([step], ctx)
    assert calls == ["a.csv"] * 3 and ctx.manifest.key("a.csv") == "k2"


def test_a_step_without_a_key_always_runs_and_records_under_the_study_hash(tmp_path):
    calls = []
    step = Step("b", _writer("b.csv", "1\n", calls), writes=lambda ctx: ["b.csv"])
    for _ in range(2):
        ctx = _context(tmp_path)
        run_steps([step], ctx)
        ctx.manifest.save()
    assert calls == ["b.csv"] * 2 and ctx.manifest.key("b.csv") == "s1"


def test_a_step_the_study_lacks_is_skipped_and_subphases_are_not_counted_twice(tmp_path):
    calls = []

    def timed(ctx, key):
        t = time.perf_counter()
        time.sleep(0.2)  # the step times a part of itself
        ctx.clock.phases["inner"] = time.perf_counter() - t
        return _writer("c.csv", "1\n", calls)(ctx, key)

    ctx = _context(tmp_path)
    run_steps([Step("off", _writer("d.csv", "", calls), when=lambda ctx: False),
               Step("c", timed, key=lambda ctx: "k", writes=lambda ctx: ["c.csv"], phase="c",
                    subphases=lambda ctx: ["inner"])], ctx)
    assert calls == ["c.csv"] and 0.0 <= ctx.clock.phases["c"] < 0.2 <= ctx.clock.phases["inner"]
    ctx.manifest.save()
    ctx = _context(tmp_path)
    run_steps([Step("c", timed, key=lambda ctx: "k", writes=lambda ctx: ["c.csv"], phase="c",
                    subphases=lambda ctx: ["inner"])], ctx)
    assert ctx.clock.phases["inner"] == 0.0 and calls == ["c.csv"]  # kept: its parts took no time
