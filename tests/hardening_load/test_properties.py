"""Property-based hardening (Hypothesis): generated study files and tables against the CLI.

Every generated input must end in one of two ways: exit 0 with a correct
table, or exit 2 with one line on stderr and nothing written. Any other
exception (a traceback) fails the test. Only cheap paths run: the loader and
``doe design`` (no simulation), and ``doe fit`` on generated CSVs.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from doe.cli import main  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
BASE = tomllib.loads((REPO / "studies" / "cable_lift_ccd.toml").read_text())

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

# -- values a user might type, nasty ones included ----------------------------------------
texts = st.text(st.characters(codec="utf-8"), max_size=12)
names = st.one_of(st.sampled_from(["friction", "mass", "acceleration", "peak_effort", "run_id", "x_coded",
                                   "status", "a b", "1x", "friction\n", "<script>", "name", "target"]), texts)
numbers = st.one_of(st.floats(allow_nan=False, allow_infinity=False, width=64),
                    st.integers(min_value=-(2**70), max_value=2**70),
                    st.sampled_from([0.0, 0.6, 1.0, 2.0, 15.0, 45.0, 1e308, -1e308, 1e-300]))
anything = st.one_of(numbers, texts, st.booleans(), st.lists(numbers, max_size=3),
                     st.dictionaries(texts, numbers, max_size=2))


def _toml(value) -> str:
    """A TOML literal of ``value`` (strings with every escape TOML knows)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else
                                                         ("inf" if value > 0 else "-inf"))
    if isinstance(value, str):
        return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}"
                             if ord(c) < 0x10000 else f"\\U{ord(c):08x}" for c in value) + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml(str(k))} = {_toml(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def _dump(doc: dict) -> str:
    """The study document as TOML: tables, then arrays of tables (enough for study files)."""
    out = []
    for table, body in doc.items():
        if isinstance(body, list):
            for item in body:
                out.append(f"[[{table}]]")
                out.extend(f"{_toml(k)} = {_toml(v)}" for k, v in item.items())
        else:
            out.append(f"[{table}]")
            out.extend(f"{_toml(k)} = {_toml(v)}" for k, v in body.items())
    return "\n".join(out) + "\n"


@st.composite
def studies(draw) -> dict:
    """The shipped CCD study with a few keys replaced by generated values."""
    doc = {k: (list(map(dict, v)) if isinstance(v, list) else dict(v)) for k, v in BASE.items()}
    doc["analysis"].pop("limit_checks", None)  # tied to the factors; the loader's own tests cover it
    edits = draw(st.lists(st.sampled_from([
        "study.seed", "study.name", "study.description", "study.output", "factor.name", "factor.units",
        "factor.low", "factor.high", "factor.bounds", "design", "analysis.validation_runs",
        "analysis.target", "analysis.response", "analysis.solve", "execution.max_runs", "trajectory.dwell",
        "model.timestep", "responses", "extra key",
    ]), min_size=1, max_size=3, unique=True))
    for e in edits:
        if e == "design":
            doc["design"] = draw(st.one_of(
                st.fixed_dictionaries({"type": st.just("ccd"), "center": st.one_of(
                    st.integers(-1, 10**10), st.lists(st.integers(-1, 10**10), min_size=2, max_size=2))}),
                st.fixed_dictionaries({"type": st.just("full-factorial"), "levels": st.one_of(
                    st.integers(-1, 10**7), st.lists(st.integers(0, 10**6), min_size=3, max_size=3), numbers)}),
                st.fixed_dictionaries({"type": st.just("lhs"), "runs": st.one_of(st.integers(-1, 10**13), numbers)}),
                st.fixed_dictionaries({"type": st.just("box-behnken"), "center": st.integers(-1, 10**6)}),
                st.fixed_dictionaries({"type": anything}),
            ))
        elif e == "responses":
            doc["responses"] = [{"name": draw(names)}]
        elif e == "extra key":
            doc["study"][draw(texts)] = draw(anything)
        elif e.startswith("factor."):
            key = e.split(".")[1]
            i = draw(st.integers(0, 2))
            doc["factors"][i][key] = draw(names if key == "name" else anything if key == "bounds" else
                                          texts if key == "units" else numbers)
        else:
            table, key = e.split(".")
            doc.setdefault(table, {})
            doc[table][key] = draw(st.one_of(texts, anything) if key in ("output", "name", "solve", "response",
                                                                         "description") else
                                   st.one_of(numbers, texts))
    return doc


def _one_line_refusal(code: int, err: str, out: Path) -> None:
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("doe ") and "Traceback" not in err, err
    assert not out.exists()


@SETTINGS
@given(doc=studies())
def test_generated_study_files_design_or_refuse(doc, tmp_path_factory, capsys):
    tmp = tmp_path_factory.mktemp("study")
    study, out = tmp / "study.toml", tmp / "out"
    study.write_text(_dump(doc), encoding="utf-8")
    capsys.readouterr()
    code = main(["design", str(study), "--out", str(out)])
    err = capsys.readouterr().err
    if code != 0:
        _one_line_refusal(code, err, out)
        return
    # exit 0: the table is the design the study asks for
    from doe.designs import design_runs
    from doe.study import load_study

    s = load_study(study)
    table = pd.read_csv(out / "design.csv")
    assert len(table) == design_runs(s.design, len(s.factors)) <= s.execution.max_runs
    assert list(table.columns) == ["run_id", *s.factor_names, *(f"{n}_coded" for n in s.factor_names)]
    for f in s.factors:
        nat, coded = table[f.name].to_numpy(float), table[f"{f.name}_coded"].to_numpy(float)
        assert np.allclose(nat, f.center + coded * f.half_range, rtol=1e-9, atol=1e-12 * max(1.0, abs(f.center)))


tables_of_anything = st.dictionaries(
    st.sampled_from(["study", "factors", "design", "model", "trajectory", "responses", "analysis",
                     "execution", "x"]),
    st.one_of(st.dictionaries(texts, anything, max_size=3), st.lists(st.dictionaries(texts, anything, max_size=3),
                                                                      max_size=2), anything),
    max_size=5)


@SETTINGS
@given(raw=tables_of_anything)
def test_the_loader_refuses_any_shape_with_a_study_error(raw, tmp_path_factory):
    """Whatever the parsed TOML holds, load_study returns a Study or raises a user error naming the file."""
    from doe.errors import USER_ERRORS
    from doe.study import load_study

    path = tmp_path_factory.mktemp("raw") / "s.toml"
    text = "\n".join(f"{_toml(k)} = {_toml(v)}" for k, v in raw.items())
    path.write_text(text, encoding="utf-8")
    try:
        load_study(path)
    except USER_ERRORS as exc:
        assert str(path) in str(exc)


# -- generated tables for doe fit ---------------------------------------------------------
cells = st.one_of(st.floats(-1e3, 1e3), st.floats(allow_nan=True, allow_infinity=True),
                  st.sampled_from([1e200, -1e200, 1e-300, 0.0]), st.just("abc"), st.just(""))


@st.composite
def tables(draw) -> pd.DataFrame:
    n = draw(st.integers(0, 14))
    clean = draw(st.booleans())
    cell = st.floats(-10.0, 10.0) if clean else cells
    cols = {c: draw(st.lists(cell, min_size=n, max_size=n)) for c in ("a", "b", "y")}
    return pd.DataFrame(cols)


def _basis(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.column_stack([np.ones_like(a), a, b, a * b, a * a, b * b])


@SETTINGS
@given(df=tables())
def test_generated_tables_fit_or_refuse(df, tmp_path_factory, capsys):
    import surrogate

    tmp = tmp_path_factory.mktemp("fit")
    table, out = tmp / "t.csv", tmp / "out.json"
    df.to_csv(table, index=False)
    capsys.readouterr()
    code = main(["fit", str(table), "--factors", "a,b", "--response", "y", "--out", str(out)])
    err = capsys.readouterr().err
    if code != 0:
        _one_line_refusal(code, err, out)
        return
    # exit 0: the surface is the least-squares quadratic of the complete rows
    data = df.apply(pd.to_numeric, errors="coerce").dropna()
    a, b, y = (data[c].to_numpy(float) for c in ("a", "b", "y"))
    X = _basis(a, b)
    rs = surrogate.load(out)
    fitted = np.asarray(rs.predict(a=a, b=b), dtype=float)
    assert np.isfinite(fitted).all()
    if np.linalg.cond(X) < 1e6:
        beta = np.linalg.lstsq(X, y, rcond=None)[0]
        assert np.allclose(fitted, X @ beta, rtol=1e-6, atol=1e-6 * (1.0 + np.abs(y).max()))


@st.composite
def plausible_studies(draw) -> dict:
    """Studies a user would write (any seed, design and range inside the domain): mostly designed."""
    doc = {k: (list(map(dict, v)) if isinstance(v, list) else dict(v)) for k, v in BASE.items()}
    doc["analysis"].pop("limit_checks", None)
    doc["study"]["seed"] = draw(st.integers(0, 2**70))
    for f, (lo, hi) in zip(doc["factors"], [(0.0, 60.0), (1.0, 60.0), (0.3, 3.0)]):
        a, b = sorted(draw(st.lists(st.floats(lo, hi), min_size=2, max_size=2, unique=True)))
        f["low"], f["high"] = a, b
    doc["design"] = draw(st.one_of(
        st.fixed_dictionaries({"type": st.just("ccd"), "face": st.sampled_from(["faced", "inscribed"]),
                               "center": st.integers(0, 5)}),
        st.fixed_dictionaries({"type": st.just("full-factorial"), "levels": st.integers(2, 6)}),
        st.fixed_dictionaries({"type": st.just("lhs"), "runs": st.integers(2, 60),
                               "criterion": st.sampled_from(["center", "maximin", "correlation"])}),
        st.fixed_dictionaries({"type": st.just("box-behnken"), "center": st.integers(0, 4)}),
    ))
    return doc


@SETTINGS
@given(doc=plausible_studies())
def test_plausible_study_files_give_the_design_they_ask_for(doc, tmp_path_factory, capsys):
    test_generated_study_files_design_or_refuse.hypothesis.inner_test(doc, tmp_path_factory, capsys)
