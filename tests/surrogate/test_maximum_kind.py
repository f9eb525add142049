"""The maximum kind: the largest of component surrogates, for a response declared their maximum.

Outside facts used: on a response that is exactly the larger of two smooth
surfaces, the exact first-crossing limit is the smaller of the two components'
roots (closed form); a GP interpolates each component at its runs, so their
maximum interpolates the response; interval arithmetic bounds a maximum by the
maxima of the bounds.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.stats import qmc

import surrogate
from surrogate.errors import SurrogateError

RANGES = {"f": (5.0, 30.0), "m": (20.0, 40.0), "a": (0.5, 3.0)}


def mech_accel(f, m, a):
    """[N] dominates at high friction (a smooth surface)."""
    return 30.0 + 0.9 * m * a + 1.2 * f + 0.002 * f * f


def mech_brake(f, m, a):
    """[N] dominates at low friction."""
    return 25.0 + 40.0 / (f + 15.0) * m * a


def exact_limit(f, m, target=120.0):
    """Largest a with max(accel, brake) <= target: the smaller component root, in [0.5, 3]."""
    a1 = (target - 30.0 - 1.2 * f - 0.002 * f * f) / (0.9 * m)
    a2 = (target - 25.0) / (40.0 / (f + 15.0) * m)
    return np.clip(np.minimum(a1, a2), 0.5, 3.0)


def table(n, seed=4):
    u = qmc.LatinHypercube(d=3, seed=seed).random(n)
    lo = np.array([r[0] for r in RANGES.values()])
    hi = np.array([r[1] for r in RANGES.values()])
    x = qmc.scale(u, lo, hi)
    d = pd.DataFrame(x, columns=list(RANGES))
    d["accel"] = mech_accel(d.f, d.m, d.a)
    d["brake"] = mech_brake(d.f, d.m, d.a)
    d["peak"] = np.maximum(d.accel, d.brake)
    return d


def fit(d, **kw):
    return surrogate.fit(d, list(RANGES), "peak", kind="maximum", components=["accel", "brake"],
                         coding=RANGES, target=120.0, solve="a", **kw)


@pytest.fixture(scope="module")
def data():
    return table(60)


@pytest.fixture(scope="module")
def rs(data):
    return fit(data)


def test_the_maximum_interpolates_the_response_at_its_runs(rs, data):
    # each GP interpolates its component, so the largest of them is the response there
    assert np.max(np.abs(rs.predict(data[list(RANGES)]) - data.peak)) < 1e-3
    assert rs.stats["largest_on_training_runs"]["accel"] + rs.stats["largest_on_training_runs"]["brake"] == 60
    for c, name in zip(rs.components, ("accel", "brake")):
        assert c.response == name and c.kind == "gp"


def test_components_follow_the_ridge_a_direct_fit_cannot(data, rs):
    f, m = np.meshgrid(np.linspace(5.0, 30.0, 7), np.linspace(20.0, 40.0, 7))
    want = exact_limit(f, m)
    got = np.asarray(rs.limit(f=f, m=m).value)
    direct = surrogate.fit(data, list(RANGES), "peak", kind="gp", coding=RANGES, target=120.0, solve="a")
    err_max = np.max(np.abs(got - want) / want)
    err_direct = np.max(np.abs(np.asarray(direct.limit(f=f, m=m).value) - want) / want)
    assert err_max < 0.01  # two smooth components: inside 1 % (the direct fit: several %)
    assert err_max < 0.5 * err_direct


def test_intervals_are_interval_arithmetic_on_the_components(rs):
    rng = np.random.default_rng(0)
    pts = {k: rng.uniform(*r, 200) for k, r in RANGES.items()}
    lo, hi = rs.predict_interval(kind="prediction", level=0.9, **pts)
    # Bonferroni: each of the two components at 1 - 0.1 / 2
    parts = [c.predict_interval(kind="prediction", level=0.95, **pts) for c in rs.components]
    assert np.array_equal(lo, np.maximum(parts[0][0], parts[1][0]))
    assert np.array_equal(hi, np.maximum(parts[0][1], parts[1][1]))
    assert np.all(lo <= rs.predict(**pts)) and np.all(rs.predict(**pts) <= hi)
    # the conservative limit is below the nominal one and its bound meets the target there
    r = rs.limit(f=10.0, m=30.0, confidence=0.95)
    assert r.value < rs.limit(f=10.0, m=30.0).value and r.bound == pytest.approx(120.0, abs=1e-6)


def test_the_page_description_takes_each_component_at_the_bonferroni_level(rs):
    # the report evaluates the maximum from its components: each GP's normal quantiles at
    # 1 - (1 - level) / 2 for two components (scipy's norm, not the code's own table)
    from scipy.stats import norm

    d = rs.evaluable([0.9, 0.95])
    assert d["type"] == "maximum" and [p["type"] for p in d["parts"]] == ["gp", "gp"]
    for part, c in zip(d["parts"], rs.components):
        assert part["train"] == c.evaluable([0.9])["train"]  # the component's own posterior
        for lv in (0.9, 0.95):
            assert part["q1"][f"{lv:g}"] == pytest.approx(norm.ppf(1 - (1 - lv) / 2), rel=1e-9)
            assert part["q2"][f"{lv:g}"] == pytest.approx(norm.ppf(1 - (1 - lv) / 4), rel=1e-9)


def test_no_page_description_when_a_component_has_none(rs, monkeypatch):
    # a GP on more rows than a page evaluates has none, and then neither has the maximum
    monkeypatch.setattr(rs.components[1], "EVALUABLE_ROWS", 0)
    assert rs.components[0].evaluable([0.9]) is not None and rs.evaluable([0.9]) is None


def test_the_std_is_the_std_of_the_component_that_attains_the_maximum(rs):
    rng = np.random.default_rng(1)
    pts = {k: rng.uniform(*r, 300) for k, r in RANGES.items()}
    means = np.stack([c.predict(**pts) for c in rs.components])
    stds = np.stack([c.predict_std(**pts) for c in rs.components])
    top = means.argmax(axis=0)
    assert np.array_equal(rs.predict(**pts), means.max(axis=0))
    assert np.array_equal(rs.predict_std(**pts), stds[top, np.arange(300)])
    assert 0 < top.sum() < 300  # both components attain it somewhere: the choice is tested
    # one point at a time (the scalar broadcast) gives the same values
    p0 = {k: float(v[0]) for k, v in pts.items()}
    assert float(rs.predict_std(**p0)) == pytest.approx(stds[top[0], 0], rel=1e-4)  # rounding of one row vs many


def test_reloads_bit_for_bit(rs, tmp_path):
    rs.save(tmp_path / "max.json")
    back = surrogate.load(tmp_path / "max.json")
    assert type(back) is surrogate.MaximumSurrogate and back.component_names == ["accel", "brake"]
    rng = np.random.default_rng(1)
    pts = {k: rng.uniform(*r, 300) for k, r in RANGES.items()}
    assert np.array_equal(back.predict(**pts), rs.predict(**pts))
    assert np.array_equal(back.predict_std(**pts), rs.predict_std(**pts))
    f = np.linspace(5.0, 30.0, 9)
    assert np.array_equal(back.limit(f=f, m=30.0).value, rs.limit(f=f, m=30.0).value)
    assert back.to_json() == rs.to_json() and back.summary() == rs.summary()


def test_refit_options_keep_or_warm_start_the_hyperparameters(rs, data):
    more = table(70, seed=9)
    kept = fit(more, **{k: v for k, v in rs.refit_options(optimize=False).items() if k.startswith("component_")})
    for a, b in zip(kept.components, rs.components):
        assert np.array_equal(a.model.theta, b.model.theta)
    warm = fit(more, **{k: v for k, v in rs.refit_options(optimize=True).items() if k.startswith("component_")})
    # a warm start converges to an optimum at least as likely as the kept hyperparameters
    for a, b in zip(warm.components, kept.components):
        assert a.model.log_marginal_likelihood >= b.model.log_marginal_likelihood - 1e-6


@pytest.mark.parametrize("kw, words", [
    ({"components": ["accel"]}, "at least two"),
    ({"components": ["accel", "accel"]}, "distinct"),
    ({"components": ["accel", "nope"]}, "'nope' not in the data"),
    ({"components": ["accel", "brake"], "component_kind": "maximum"}, "component_kind"),
])
def test_bad_options_are_one_line_errors(data, kw, words):
    with pytest.raises(SurrogateError, match=words):
        surrogate.fit(data, list(RANGES), "peak", kind="maximum", coding=RANGES, **kw)


def test_a_response_that_is_not_the_maximum_is_refused(data):
    bad = data.assign(peak=data.peak + 1.0)
    with pytest.raises(SurrogateError, match="is not the largest of"):
        fit(bad)


def test_components_on_threads_give_the_same_bits_as_one_after_another(rs, monkeypatch):
    import surrogate.maximum as mx

    f, m = np.meshgrid(np.linspace(5.0, 30.0, 12), np.linspace(20.0, 40.0, 11))
    grid = {"f": f.ravel(), "m": m.ravel()}
    rng = np.random.default_rng(3)
    X = {k: rng.uniform(lo, hi, 3000) for k, (lo, hi) in RANGES.items()}

    def answers():
        return (rs.limit(at=grid), rs.limit(at=grid, confidence=0.95), rs.predict(**X), rs.predict_std(**X),
                rs.predict_interval(**X, level=0.9))

    monkeypatch.setattr(mx, "PARALLEL_WORK", 10 ** 18)  # never on threads
    one = answers()
    monkeypatch.setattr(mx, "PARALLEL_WORK", 0)  # always (on a machine of two cores or more)
    calls = []
    real = mx.MaximumSurrogate._each

    def counted(self, fn, coded):
        calls.append(mx._threads() is not None)
        return real(self, fn, coded)

    monkeypatch.setattr(mx.MaximumSurrogate, "_each", counted)
    threaded = answers()
    assert calls and (all(calls) or mx._threads() is None)
    for a, b in zip(one[:2], threaded[:2]):
        assert np.array_equal(a.value, b.value, equal_nan=True) and list(a.status) == list(b.status)
    for a, b in zip(one[2:4], threaded[2:4]):
        assert np.array_equal(a, b)
    assert all(np.array_equal(x, y) for x, y in zip(one[4], threaded[4]))
