"""The response-surface JSON file: writing and reading (format in docs/surrogate.md).

The file is self-describing and sufficient: predicting, intervals and inversion
need only the coded coefficients, their covariance, the residual variance and its
degrees of freedom, the coding and the transform, all stored here. Floats are
written with ``repr`` precision, so a loaded surface predicts bit for bit like the
fitted one. NaN and infinities, which JSON lacks, are written as ``null``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from surrogate.errors import SurrogateError
from surrogate._polynomial import term_names
from surrogate.surface import ResponseSurface

FORMAT_NAME = "hobm-doe.response-surface"
FORMAT_VERSION = 1
CODING_RULE = "coded = (natural - (low + high) / 2) / ((high - low) / 2)"


def _clean(obj: Any) -> Any:
    """Plain-JSON version of ``obj``: numpy scalars to Python, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def _table(df: pd.DataFrame) -> dict:
    # run labels are usually ints or strings; anything else is kept as its text
    index = [v.item() if isinstance(v, np.generic) else v for v in df.index]
    index = [v if isinstance(v, (int, str)) else str(v) for v in index]
    return {"index": index, "columns": [str(c) for c in df.columns],
            "data": df.to_numpy(dtype=float).tolist()}


def _untable(d: dict, index_name: str) -> pd.DataFrame:
    data = np.array([[np.nan if v is None else v for v in row] for row in d["data"]], dtype=float)
    data = data.reshape(len(d["index"]), len(d["columns"]))
    return pd.DataFrame(data, index=pd.Index(d["index"], name=index_name), columns=d["columns"])


# Statistics that are floats (null in the file means NaN); others may be null.
_FLOAT_STATS = ("r2", "adj_r2", "pred_r2", "press", "rmse", "mean", "cv_percent",
                "f_value", "f_pvalue", "alpha")


def _nan(v):
    return float("nan") if v is None else v


def to_dict(rs: ResponseSurface) -> dict:
    """The JSON document of a surface, as plain Python objects."""
    doc = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "created": rs.created,
        "study_hash": rs.study_hash,
        "response": {
            "name": rs.response,
            "unit": rs.response_unit,
            "transform": rs.transform,
            "boxcox_lambda": rs.boxcox_lambda,
            "observed_range": list(rs.response_range),
        },
        "factors": [
            {"name": f, "unit": rs.units[f], "low": rs.coding[f][0], "high": rs.coding[f][1]}
            for f in rs.factors
        ],
        "coding": {"source": rs.coding_source, "rule": CODING_RULE},
        "model": {
            "terms": rs.terms,
            "exponents": rs.exponents.tolist(),
            "coefficients_coded": rs.params.tolist(),
            "covariance_coded": rs.cov_params.tolist(),
            "residual_variance": rs.scale,
            "df_resid": rs.df_resid,
            "reduction": rs.reduction,
        },
        "coefficients": _table(rs.coefficients),
        "natural_coefficients": _table(rs.natural_coefficients),
        "anova": _table(rs.anova),
        "statistics": rs.stats,
        "influence": _table(rs.influence),
        "canonical": rs.canonical,
        "validation": rs.validation,
        "limit_check": rs.limit_check,
    }
    return _clean(doc)


def save(rs: ResponseSurface, path) -> None:
    """Write ``rs`` to ``path`` as JSON (UTF-8, indented)."""
    path = Path(path)
    try:
        path.write_text(json.dumps(to_dict(rs), indent=1, allow_nan=False) + "\n", encoding="utf-8")
    except OSError as exc:
        raise SurrogateError(f"{path}: cannot write the surrogate file: {exc.strerror}") from None


def from_dict(doc: dict, source: str = "<dict>") -> ResponseSurface:
    """Rebuild a surface from :func:`to_dict` output; ``source`` names it in errors."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise SurrogateError(f"{source}: not a {FORMAT_NAME} file (format: {found!r})")
    if doc.get("version") != FORMAT_VERSION:
        raise SurrogateError(
            f"{source}: {FORMAT_NAME} version {doc.get('version')!r} is not supported "
            f"(this hobm-doe reads version {FORMAT_VERSION})"
        )
    try:
        resp, model = doc["response"], doc["model"]
        factors = [f["name"] for f in doc["factors"]]
        coding = {f["name"]: (float(f["low"]), float(f["high"])) for f in doc["factors"]}
        units = {f["name"]: f.get("unit") or "" for f in doc["factors"]}
        exps = np.asarray(model["exponents"], dtype=int).reshape(-1, len(factors))
        params = np.asarray(model["coefficients_coded"], dtype=float)
        cov = np.asarray(model["covariance_coded"], dtype=float)
        if params.shape != (len(exps),) or cov.shape != (len(exps), len(exps)):
            raise ValueError("coefficient and covariance shapes do not match the terms")
        if term_names(exps, factors) != list(model["terms"]):
            raise ValueError("terms do not match their exponents")
        stats = {k: (_nan(v) if k in _FLOAT_STATS else v) for k, v in doc["statistics"].items()}
        canonical = dict(doc["canonical"])
        for key in ("stationary_coded", "stationary_natural"):
            canonical[key] = {k: _nan(v) for k, v in canonical[key].items()}
        canonical["predicted"] = _nan(canonical.get("predicted"))
        validation = doc.get("validation")
        if validation:
            validation = {k: _nan(v) for k, v in validation.items()}
        return ResponseSurface(
            factors=factors,
            response=resp["name"],
            response_unit=resp.get("unit", ""),
            coding=coding,
            units=units,
            exponents=exps,
            params=params,
            cov_params=cov,
            scale=_nan(model["residual_variance"]),
            df_resid=int(model["df_resid"]),
            transform=resp.get("transform"),
            boxcox_lambda=resp.get("boxcox_lambda"),
            coefficients=_untable(doc["coefficients"], "term"),
            natural_coefficients=_untable(doc["natural_coefficients"], "term"),
            anova=_untable(doc["anova"], "source"),
            stats=stats,
            influence=_untable(doc["influence"], "run"),
            canonical=canonical,
            response_range=tuple(resp["observed_range"]),
            coding_source=doc.get("coding", {}).get("source", "given"),
            reduction=model.get("reduction"),
            study_hash=doc.get("study_hash"),
            created=doc.get("created"),
            validation=validation,
            limit_check=doc.get("limit_check"),
        )
    except (KeyError, TypeError, ValueError) as exc:
        what = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc)
        raise SurrogateError(f"{source}: invalid {FORMAT_NAME} file: {what}") from None


def load(path) -> ResponseSurface:
    """Read a surface written by :meth:`ResponseSurface.save`.

    Needs neither statsmodels refitting, the simulator nor the study.

    Raises
    ------
    SurrogateError
        The file is missing, unreadable, not JSON, or not a valid surrogate file;
        the message names the file.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SurrogateError(f"{path}: surrogate file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SurrogateError(f"{path}: cannot read the surrogate file: {exc}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SurrogateError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    return from_dict(doc, str(path))
