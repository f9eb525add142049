"""Where a limit jumps, and the check on both sides of each jump (``doe.limit_jumps``, ``verify_jumps.csv``).

Truths from outside the code: limit functions given in closed form, with a jump
along a known line (its position and size exact) and a smooth part whose change
over a lattice edge exceeds the tolerance without any jump. The simulator's
limits beside the ``dip`` backend's jumps are checked against its closed form in
``test_verification.py``.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from doe.limit_jumps import BISECTIONS, OFFSET, find_jumps, straddling_points
from doe.study.schema import Analysis, Factor, Refine

F = Factor("friction", "N*m", 15.0, 45.0, "friction")
M = Factor("mass", "kg", 20.0, 40.0, "payload_mass")
S = Factor("acceleration", "m/s^2", 0.6, 2.0, "acceleration")
AN = Analysis(target=120.0, solve="acceleration", response="peak_effort", side="upper")


def line(f):
    """[kg] where the closed-form limit jumps: the mass above which it is on the lower branch."""
    return 27.0 + 0.1 * (f - 15.0)


def closed_limit(f, m, shift=0.0):
    """[m/s^2] a smooth decline in mass with a 25 % drop across ``line`` (moved by ``shift`` kg)."""
    f, m = np.asarray(f, float), np.asarray(m, float)
    smooth = 1.8 - 0.01 * (m - 20.0) - 0.004 * (f - 15.0)
    return np.where(m > line(f) + shift, 0.75 * smooth, smooth)


class ClosedForm:
    """A surrogate whose limit is a closed form (every point inside the range)."""

    def __init__(self, fn):
        self.fn = fn

    def limit(self, solve, target, side, at, confidence=None):
        v = self.fn(at["friction"], at["mass"])
        return SimpleNamespace(value=v, status=np.array(["inside"] * v.size, dtype=object))


def test_every_jump_is_found_on_the_line_and_the_smooth_part_is_not_one():
    jumps = find_jumps(ClosedForm(closed_limit), AN, [F, M], S, (5, 5), tolerance=0.01)
    # the 9-level lattice's edges the line crosses: a mass edge at each of the 9 friction levels, and
    # the friction edges where it passes a mass level (27.5 kg at 20 N*m, 30 kg at 45 N*m)
    along = sorted(j.factor for j in jumps)
    assert along == ["friction"] * 2 + ["mass"] * 9
    for j in jumps:
        f, m = j.point["friction"], j.point["mass"]
        if j.factor == "mass":  # located to within the bisection's last interval of the line
            assert abs(m - line(f)) <= (M.high - M.low) / 8 / 2 ** BISECTIONS
        else:
            assert abs(f - (15.0 + (m - 27.0) / 0.1)) <= (F.high - F.low) / 8 / 2 ** BISECTIONS
        assert j.size == pytest.approx(1 / 0.75 - 1, rel=2e-3)  # the drop, relative to the lower side
    # a smooth decline that changes by more than the tolerance over an edge, without a jump
    steep = ClosedForm(lambda f, m: 2.0 - 0.05 * (np.asarray(m, float) - 20.0))
    assert find_jumps(steep, AN, [F, M], S, (5, 5), tolerance=0.01) == []


def test_a_limit_without_an_other_factor_has_no_jump():
    assert find_jumps(ClosedForm(closed_limit), AN, [], S, (), tolerance=0.01) == []


def test_the_straddling_points_are_the_largest_jump_first_then_the_farthest_offset_either_side():
    from doe.limit_jumps import Jump

    jumps = [Jump({"friction": 30.0, "mass": 30.0}, "mass", 0.2),
             Jump({"friction": 16.0, "mass": 21.0}, "friction", 0.1),  # a corner: farthest from the centre
             Jump({"friction": 31.0, "mass": 30.0}, "mass", 0.5),  # the largest
             Jump({"friction": 44.0, "mass": 39.0}, "mass", 0.1),
             Jump({"friction": 30.0, "mass": 39.95}, "mass", 0.9)]  # its points would leave the range
    pts = straddling_points(jumps, [F, M], 3)
    assert [(n, side) for _, n, side in pts] == [(0, -1), (0, 1), (1, -1), (1, 1), (2, -1), (2, 1)]
    # the largest usable first (31, 30); then the farthest from it in coded units, (16, 21) at
    # hypot(1.0, 0.9) against (44, 39) at hypot(0.867, 0.9); then the farthest from both, (44, 39)
    # (at least 1.25 coded away, where (30, 30) is 0.067 from the first)
    expect = [jumps[2], jumps[1], jumps[3]]
    for k, j in enumerate(expect):
        below, above = pts[2 * k][0], pts[2 * k + 1][0]
        assert {n for n in below if below[n] != above[n]} == {j.factor}
        half = (F if j.factor == "friction" else M).half_range
        assert above[j.factor] - j.point[j.factor] == pytest.approx(OFFSET * half)
        assert j.point[j.factor] - below[j.factor] == pytest.approx(OFFSET * half)
        other = "mass" if j.factor == "friction" else "friction"
        assert below[other] == above[other] == j.point[other]
    assert straddling_points(jumps, [F, M], 0) == []
    assert len(straddling_points(jumps, [F, M], 10)) == 2 * 4  # the one leaving the range is passed over


def _verify_setup(monkeypatch, surrogate_shift):
    """``doe.refine_verify.verify`` on a closed-form surrogate against the closed form's truth."""
    import doe.refine as refine_mod
    from doe.grids import grid_points

    rf = Refine(tolerance=0.01, grid=grid_points([F, M], (5, 5)), grid_levels=(5, 5), kind="gp", verify=10)
    study = SimpleNamespace(analysis=AN, refine=rf, factors=[F, M, S], seed=7,
                            factor={"friction": F, "mass": M, "acceleration": S}.__getitem__)
    plan = SimpleNamespace(study=study, fingerprint="fp")

    def truth(points, hints, hint_width, scan, xtol, plan_=None, sim_=None):
        v = closed_limit([p["friction"] for p in points], [p["mass"] for p in points])
        return [{"true_limit": float(x), "true_status": "inside", "keys": {f"t{p}"}} for p, x in zip(points, v)]

    monkeypatch.setattr(refine_mod, "true_limits", lambda plan_, sim_, points, **kw: truth(points, **kw))
    grid = pd.DataFrame(list(rf.grid))
    grid["nominal_limit"] = grid["simulator_limit"] = closed_limit(grid.friction, grid.mass)
    res = SimpleNamespace(keys=set(), limits=grid, stop="tolerance")
    rs = ClosedForm(lambda f, m: closed_limit(f, m, shift=surrogate_shift))
    return plan, rs, res


def test_a_jump_where_the_simulator_has_it_is_verified_on_both_sides(monkeypatch):
    from doe.refine_verify import verify

    plan, rs, res = _verify_setup(monkeypatch, 0.0)
    fresh, record, truths, jumps = verify(plan, None, rs, res)
    assert record["status"] == "verified" and record["jumps"]["ok"]
    assert record["jumps"]["n_found"] == 11 and record["jumps"]["n_jumps"] == 6
    assert len(jumps) == 12 and jumps.within_tolerance.all()
    assert list(jumps.columns[:4]) == ["friction", "mass", "jump", "side"]
    assert len(fresh) == 10 and "jump" not in fresh.columns
    assert "of its 11 jumps" in record["jumps"]["claim"]


def test_a_jump_the_surrogate_puts_a_little_early_leaves_the_limit_unverified(monkeypatch):
    """Moved by 0.3 kg (0.03 of the mass's half-range): farther than the check's offset."""
    from doe.refine_verify import verify
    from surrogate.verification import statement

    plan, rs, res = _verify_setup(monkeypatch, -0.3)
    fresh, record, truths, jumps = verify(plan, None, rs, res)
    assert record["status"] == "unverified" and not record["jumps"]["ok"]
    # the point just above the surrogate's jump has the lower branch where the simulator has the upper
    wrong = jumps[~jumps.within_tolerance]
    assert len(wrong) == 6 and (wrong.side == 1).all()
    assert wrong.rel_error.to_numpy() == pytest.approx(0.25, rel=1e-9)
    assert record["jumps"]["max_rel_error"] == pytest.approx(0.25, rel=1e-9)
    said = statement(record)
    assert said.startswith("unverified: beside 6 of its 10 jumps, 6 of 12 points (0.02 of") and "25.00%" in said
    # the fresh points keep their own claim beside it
    assert record["n_fresh"] == len(fresh) == 10 and "at 10 fresh points" in said


def test_verify_jumps_zero_checks_no_jump(monkeypatch):
    from dataclasses import replace

    from doe.refine_verify import verify

    plan, rs, res = _verify_setup(monkeypatch, -0.3)
    plan.study.refine = replace(plan.study.refine, verify_jumps=0)
    fresh, record, truths, jumps = verify(plan, None, rs, res)
    assert "jumps" not in record and len(jumps) == 0 and record["status"] == "verified"


def _rounds_like(err_at=None):
    """What ``doe.refine._jump_probes`` reads of a refinement's state: a 5 x 5 check grid over F x M."""
    from doe.grids import grid_points
    from doe.refine import _grids

    rf = Refine(tolerance=0.01, grid=grid_points([F, M], (5, 5)), grid_levels=(5, 5), kind="gp", batch=8)
    g = _grids([F, M], rf, [])
    err = np.zeros(len(g.check))
    if err_at is not None:
        err[[i for i, p in enumerate(g.check) if (p["friction"], p["mass"]) == err_at]] = 0.3
    r = SimpleNamespace(an=AN, rf=rf, g=g, others=[F, M], solve=S, rs=ClosedForm(closed_limit), keys=set())
    return r, err


def test_after_the_check_a_failing_point_beside_a_jump_gets_runs_either_side_of_it_on_the_inner_branch():
    from doe.refine import PROBE_OFFSET, _jump_probes

    plan = SimpleNamespace(fingerprint="fp")
    r, err = _rounds_like(err_at=(15.0, 25.0))  # a check point 2 kg below the jump at friction 15 (27 kg)
    pts, keys = _jump_probes(plan, r, err, 4)
    assert len(pts) == len(keys) == 4 and len(set(keys)) == 4
    # the jumps within one check-grid step of (15, 25): at friction 15 and 18.75 N*m, along mass
    for p_ in pts:
        f, m, a = p_["friction"], p_["payload_mass"], p_["acceleration"]
        assert f in (15.0, 18.75)
        assert abs(abs(m - line(f)) - PROBE_OFFSET * M.half_range) <= (M.high - M.low) / 8 / 2 ** BISECTIONS
        # at the lower branch's limit (side upper: the inner one, nearer the feasible end)
        assert a == pytest.approx(float(closed_limit(f, line(f) + 1e-9)), rel=1e-3)
    # nothing before the check, nothing when every check point is within the stopping rule's bound,
    # at most as many as asked
    assert _jump_probes(plan, r, None, 4) == ([], [])
    assert _jump_probes(plan, _rounds_like()[0], _rounds_like()[1], 4) == ([], [])
    assert len(_jump_probes(plan, r, err, 3)[0]) == 3
    # a failing point far from every jump gets none
    far, err_far = _rounds_like(err_at=(45.0, 20.0))
    assert _jump_probes(plan, far, err_far, 4) == ([], [])


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(c=st.floats(21.0, 39.0), k=st.floats(-0.2, 0.2), drop=st.floats(0.5, 0.95))
def test_every_jump_found_lies_on_the_line_and_every_crossed_mass_edge_has_one(c, k, drop):
    """A limit that drops by ``1 - drop`` across the line m = c + k (f - 15), on a gentle slope."""
    def fn(f, m):
        f, m = np.asarray(f, float), np.asarray(m, float)
        smooth = 1.8 - 0.005 * (m - 20.0)
        return np.where(m > c + k * (f - 15.0), drop * smooth, smooth)

    jumps = find_jumps(ClosedForm(fn), AN, [F, M], S, (5, 5), tolerance=0.01)
    res = {"mass": (M.high - M.low) / 8 / 2 ** BISECTIONS, "friction": (F.high - F.low) / 8 / 2 ** BISECTIONS}
    for j in jumps:
        f, m = j.point["friction"], j.point["mass"]
        if j.factor == "mass":
            assert abs(m - (c + k * (f - 15.0))) <= res["mass"] * (1 + 1e-9)
        else:
            assert abs(f - (15.0 + (m - c) / k)) <= res["friction"] * (1 + 1e-9)
        assert j.size == pytest.approx(1 / drop - 1, rel=0.02)
    # each friction level of the lattice where the line lies inside the mass range has its jump
    crossed = [f for f in np.linspace(F.low, F.high, 9) if M.low < c + k * (f - 15.0) < M.high]
    found = {round(j.point["friction"], 9) for j in jumps if j.factor == "mass"}
    assert found == {round(float(f), 9) for f in crossed}


@pytest.mark.parametrize("edit, needle", [
    (lambda j: j.pop("n_jumps"), "verification.jumps.n_jumps is missing"),
    (lambda j: j.update(ok="yes"), "verification.jumps.ok must be true or false"),
    (lambda j: j.update(n_within=9, n_points=4), "verification.jumps.n_within must be at most n_points"),
    (lambda j: j.update(claim=3), "verification.jumps.claim"),
])
def test_a_damaged_jumps_record_is_a_one_line_error_on_load(tmp_path, capsys, edit, needle):
    """surrogate.json is a file a user may edit: its jumps record is checked when it loads, before use."""
    import json

    import surrogate
    from doe.cli import main
    from surrogate.errors import SurrogateError

    from scipy.stats import qmc

    x = qmc.scale(qmc.LatinHypercube(d=3, seed=1).random(20), [15.0, 20.0, 0.6], [45.0, 40.0, 2.0])
    d = pd.DataFrame(x, columns=["friction", "mass", "acceleration"])
    d["peak_effort"] = 60.0 + 20.0 * d.acceleration + 0.5 * d.mass
    rs = surrogate.fit(d, ["friction", "mass", "acceleration"], "peak_effort", target=120.0, solve="acceleration")
    path = tmp_path / "surrogate.json"
    rs.save(path)
    doc = json.loads(path.read_text())
    jumps = {"n_found": 2, "n_jumps": 2, "n_points": 4, "n_within": 4, "max_rel_error": 0.003,
             "offset": 0.02, "ok": True, "claim": "on both sides of 2 of its 2 jumps"}
    doc["verification"] = {"status": "verified", "tolerance": 0.01, "safe_margin": 0.004, "n_fresh": 25,
                           "n_counted": 25, "n_within": 25, "claim": "c", "jumps": jumps}
    path.write_text(json.dumps(doc))
    assert surrogate.load(path).verification["jumps"] == jumps  # the intact record loads as written
    edit(jumps)
    path.write_text(json.dumps(doc))
    with pytest.raises(SurrogateError, match=needle.replace(".", r"\.")):
        surrogate.load(path)
    assert main(["limit", str(path), "--set", "friction=20", "--set", "mass=30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle.split(" ")[0] in err[0] and "Traceback" not in err[0]
