"""A hand-edited or damaged surrogate.json: one line naming the file and the field, or a working surrogate.

Each variant below is an edit a person could make (or a disk could), with the field
the error must name; a Hypothesis property then mutates the documents at random and
checks that loading either gives a surrogate whose predictions are finite and whose
methods work, or one SurrogateError line, never another exception.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import surrogate
from surrogate._persistence import from_dict
from surrogate.errors import SurrogateError
from surrogate_cases import HOBM_CODING, hobm_truth


@pytest.fixture(scope="module")
def docs(hobm_fit):
    rng = np.random.default_rng(4)
    d = pd.DataFrame({f: rng.uniform(*HOBM_CODING[f], 14) for f in HOBM_CODING})
    d["peak_force"] = hobm_truth(d.friction, d.mass, d.acceleration)
    gp = surrogate.fit(d, list(HOBM_CODING), "peak_force", kind="gp", coding=HOBM_CODING, restarts=0,
                       target=120.0, solve="acceleration")
    q = copy.deepcopy(hobm_fit)
    q.validate(d)
    # the kind the shipped study writes: the largest of GPs of two component responses
    d["accel_phase"] = d["peak_force"]
    d["brake_phase"] = 0.8 * d["peak_force"] - 0.1 * d["friction"]
    mx = surrogate.fit(d, list(HOBM_CODING), "peak_force", kind="maximum",
                       components=["accel_phase", "brake_phase"], component_options={"restarts": 0},
                       coding=HOBM_CODING, target=120.0, solve="acceleration")
    return {"quadratic": q.to_dict(), "gp": gp.to_dict(), "maximum": mx.to_dict()}


def _set(path, value):
    def edit(doc):
        node = doc
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return edit


def _delete(path):
    def edit(doc):
        node = doc
        for k in path[:-1]:
            node = node[k]
        del node[path[-1]]
    return edit


# (kind, edit, the field named in the one-line error)
VARIANTS = [
    ("quadratic", _set(["validation"], [1.0, 2.0]), "validation must be an object"),
    ("quadratic", _set(["model", "df_resid"], float("inf")), "model.df_resid must be an integer"),
    ("quadratic", _set(["model", "df_resid"], 7.5), "model.df_resid must be an integer"),
    ("quadratic", _set(["model", "coefficients_coded", 3], None), "model.coefficients_coded[3] must be a number"),
    ("quadratic", _set(["response", "transform"], "sqrt"), "response.transform must be null, 'log' or 'boxcox'"),
    ("quadratic", _set(["response", "transform"], "boxcox"), "response.boxcox_lambda must be a number"),
    ("quadratic", _set(["factors", 1, "low"], 60.0), "factors[1] ('mass') needs low < high"),
    ("quadratic", _set(["factors", 1, "low"], 50.0), "factors[1] ('mass') needs low < high"),
    ("quadratic", _set(["factors", 0, "high"], float("nan")), "factors[0].high must be a finite number"),
    ("quadratic", _set(["factors", 2, "name"], "friction"), "factors[2].name repeats an earlier factor"),
    ("quadratic", _set(["model", "exponents", 1, 0], -1), "model.exponents[1][0] must be an integer >= 0"),
    ("quadratic", _set(["model", "exponents", 1, 0], 1.5), "model.exponents[1][0] must be an integer >= 0"),
    ("quadratic", _set(["model", "exponents", 1, 0], True), "model.exponents[1][0] must be an integer >= 0"),
    ("quadratic", _set(["model", "covariance_coded", 2, 2], -1e-3), "model.covariance_coded[2][2] is a variance"),
    ("quadratic", _set(["model", "residual_variance"], -1.0), "model.residual_variance must be >= 0"),
    ("quadratic", _set(["model", "residual_variance"], None), "model.residual_variance must be a number"),
    ("quadratic", _set(["model", "coefficients_coded"], [1e308] * 10), "model.coefficients_coded overflow"),
    ("quadratic", _delete(["model", "covariance_coded", 4]), "model.covariance_coded must have 10 entries"),
    ("quadratic", _delete(["statistics", "n"]), "statistics.n is missing"),
    ("quadratic", _set(["validation", "rmse"], "small"), "validation.rmse must be a number or null"),
    ("quadratic", _set(["limit_check"], {"a": 1}), "limit_check must be a list or null"),
    ("quadratic", _set(["question"], {"solve": "speed"}), "question.solve must be a factor"),
    ("quadratic", _set(["question"], {"target": "high"}), "question.target must be a number"),
    ("quadratic", _set(["kind"], "spline"), "surrogate kind 'spline' is unknown"),
    ("quadratic", _set(["kind"], ["gp"]), "surrogate kind ['gp'] is unknown"),
    ("quadratic", _set(["canonical", "eigenvectors", 0], [1.0]), "canonical.eigenvectors[0] must have 3 entries"),
    ("quadratic", _set(["influence", "data", 0, 0], "x"), "influence.data[0][0] must be a number or null"),
    # cases of the property test below: a term name edited into a number must not load (summary() reads it)
    ("quadratic", _set(["coefficients", "index", 0], 0), "coefficients.index must be a list of strings"),
    ("quadratic", _set(["anova", "index", 1], 2), "anova.index must be a list of strings"),
    # nor a column the summary reads, renamed away
    ("quadratic", _set(["natural_coefficients", "columns", 0], ""),
     "natural_coefficients.columns must include 'coef'"),
    ("quadratic", _set(["anova", "columns", 4], "PR(>F)"), "anova.columns must include 'sum_sq'"),
    ("quadratic", _set(["influence", "columns", 3], "hat"), "(missing 'leverage')"),
    ("quadratic", _set(["coefficients", "columns", 1], "coef"), "coefficients.columns names a column twice"),
    ("gp", _set(["model", "theta", 1], 800.0), "model.theta[1] must lie in the kernel's bounds"),
    ("gp", _set(["model", "X_train_coded", 3, 1], None), "model.X_train_coded[3][1] must be a number"),
    ("gp", _set(["model", "nugget"], 0.0), "model.nugget must be > 0"),
    # the property test found it: a run 7e154 half-ranges out overflowed the kernel into NaN predictions
    ("gp", _set(["model", "X_train_coded", 0, 0], 6.829243384077829e+154),
     "model.X_train_coded[0][0] must lie within ±1e+06 coded units"),
    ("gp", _set(["model", "y_train", 2], -3e200), "model.y_train[2] must lie within ±1e+150"),
    ("gp", _set(["model", "normalize_y"], False), "model.normalize_y must be true"),
    ("gp", _delete(["model", "y_train", 0]), "model.y_train must have 14 entries"),
    ("gp", _set(["statistics", "y_std"], -2.0), "statistics.y_std must be > 0"),
    # the kind the shipped study writes; the property test found the first three (a crash in summary())
    ("maximum", _set(["statistics"], None), "statistics must be an object"),
    ("maximum", _set(["statistics", "pred_r2_min"], []), "statistics.pred_r2_min must be a number or null"),
    ("maximum", _set(["statistics", "largest_on_training_runs"], True),
     "statistics.largest_on_training_runs must be an object"),
    ("maximum", _set(["statistics", "largest_on_training_runs", "accel_phase"], 2.5),
     "statistics.largest_on_training_runs.accel_phase must be an integer"),
    ("maximum", _set(["statistics", "component_pred_r2"], {"nope": 0.9}), "names 'nope', which is not a component"),
    ("maximum", _set(["components", 1, "model", "nugget"], 0.0), "components[1]: model.nugget must be > 0"),
    ("maximum", _set(["component_kind"], "maximum"), "component_kind 'maximum' is unknown"),
]


@pytest.mark.parametrize("kind, edit, field", VARIANTS, ids=[v[2][:40] for v in VARIANTS])
def test_hand_edited_file_names_file_and_field(tmp_path, docs, kind, edit, field):
    doc = copy.deepcopy(docs[kind])
    edit(doc)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(doc, allow_nan=True))  # NaN/Infinity as a hand edit would write them
    with pytest.raises(SurrogateError) as info:
        surrogate.load(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: ")
    assert field in msg


def test_deep_nesting_is_one_line(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(SurrogateError, match="deep.json: .*nested too deeply"):
        surrogate.load(path)
    path.write_text('{"format": "hobm-doe.response-surface", "version": 1, "validation": '
                    + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(SurrogateError, match="deep.json: .*nested too deeply"):
        surrogate.load(path)


def test_cli_refuses_an_edited_file_in_one_line(tmp_path, docs, capsys):
    from doe.cli import main

    doc = copy.deepcopy(docs["quadratic"])
    doc["factors"][0]["low"], doc["factors"][0]["high"] = 20.0, 0.0
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(doc))
    assert main(["limit", str(path), "--solve", "acceleration", "--target", "120", "--set", "friction=10",
                 "--set", "mass=30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "edited.json" in err[0] and "factors[0] ('friction') needs low < high" in err[0]


def test_unmodified_documents_load(docs):
    for doc in docs.values():
        rs = from_dict(copy.deepcopy(doc))
        assert rs.to_dict()["factors"] == doc["factors"]


# ------------------------------------------------------------------ property
_JSON_LEAF = (st.none() | st.booleans() | st.integers(-10**6, 10**6)
              | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8))
_JSON = st.recursive(_JSON_LEAF, lambda inner: st.lists(inner, max_size=3)
                     | st.dictionaries(st.text(max_size=5), inner, max_size=3), max_leaves=6)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node[:4]):  # the first rows of long tables are enough
            yield from _paths(v, prefix + (i,))


def _mutate(doc, path, how, value):
    if not path:
        return value
    node = doc
    for k in path[:-1]:
        node = node[k]
    last = path[-1]
    if how == "delete" and isinstance(node, dict):
        del node[last]
    elif how == "wrap":
        node[last] = [node[last]]
    elif how == "scale" and isinstance(node[last], (int, float)) and not isinstance(node[last], bool):
        node[last] = node[last] * -1e3
    else:
        node[last] = value
    return doc


def _exercise(rs):
    """What a user does with a loaded surrogate; only SurrogateError may come out."""
    corners = {f: np.array([rs.coding[f][0], np.mean(rs.coding[f]), rs.coding[f][1]]) for f in rs.factors}
    pred = rs.predict(**corners)
    assert np.all(np.isfinite(pred)), pred
    name = rs.factors[-1]
    target = float(np.mean(rs.response_range))
    rs.limit(name, target, at={f: np.mean(rs.coding[f]) for f in rs.factors if f != name})
    rs.summary()
    rs._repr_html_()
    rs.to_json()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                   HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_documents_load_or_fail_in_one_line(docs, data):
    kind = data.draw(st.sampled_from(sorted(docs)))
    doc = copy.deepcopy(docs[kind])
    path = data.draw(st.sampled_from(list(_paths(doc))))
    how = data.draw(st.sampled_from(["set", "delete", "wrap", "scale"]))
    value = data.draw(_JSON)
    doc = _mutate(doc, path, how, value)
    try:
        rs = from_dict(doc, "mutated.json")
    except SurrogateError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("mutated.json: ")
        return
    try:
        _exercise(rs)
    except SurrogateError as exc:
        assert "\n" not in str(exc)


@pytest.mark.parametrize("column, value, needle", [
    ("a", 3e6, "coded units from its range's centre"),
    ("y", 1e200, "within ±1e+150"),  # the table's reader, as for any kind
])
def test_a_gp_fit_refuses_what_its_saved_file_could_not_load(column, value, needle):
    """The bounds surrogate._schema.check_gp puts on a GP document hold at the fit, in one line."""
    from surrogate_cases import GP_CODING, gp_data

    data = gp_data(12, 1)
    data.loc[3, column] = value
    with pytest.raises(SurrogateError) as info:
        surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=GP_CODING, restarts=0)
    msg = str(info.value)
    assert "\n" not in msg and needle in msg and ("run 3" in msg or "row 3" in msg)
