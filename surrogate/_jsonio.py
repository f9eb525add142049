"""Plain-JSON helpers shared by every surrogate kind: cleaning, tables, file I/O.

The lowest module of the package: it imports no surrogate kind, so kinds write
their documents with it and :mod:`surrogate._persistence` reads them back
without an import circle. Floats are written with ``repr`` precision, so a
loaded surrogate predicts bit for bit like the fitted one. NaN and infinities,
which JSON lacks, are written as ``null``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from surrogate.errors import SurrogateError

FORMAT_NAME = "hobm-doe.response-surface"
FORMAT_VERSION = 1


def clean(obj: Any) -> Any:
    """Plain-JSON version of ``obj``: numpy scalars to Python, NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def table(df: pd.DataFrame) -> dict:
    """A float DataFrame as ``{"index", "columns", "data"}``."""
    # run labels are usually ints or strings; anything else is kept as its text
    index = [v.item() if isinstance(v, np.generic) else v for v in df.index]
    index = [v if isinstance(v, (int, str)) else str(v) for v in index]
    return {"index": index, "columns": [str(c) for c in df.columns],
            "data": df.to_numpy(dtype=float).tolist()}


def untable(d: dict, index_name: str) -> pd.DataFrame:
    """Inverse of :func:`table` (``null`` back to NaN)."""
    data = np.array([[np.nan if v is None else v for v in row] for row in d["data"]], dtype=float)
    data = data.reshape(len(d["index"]), len(d["columns"]))
    return pd.DataFrame(data, index=pd.Index(d["index"], name=index_name), columns=d["columns"])


def nan(v):
    """``None`` (JSON ``null``) back to NaN."""
    return float("nan") if v is None else v


def floats(v, shape=None) -> np.ndarray:
    """A JSON list of numbers (``null`` = NaN) as a float array, optionally reshaped."""
    a = np.array(v, dtype=float) if v is not None else np.array([], dtype=float)
    return a if shape is None else a.reshape(shape)


def write(doc: dict, path) -> None:
    """Write a document (already :func:`clean`) to ``path`` as indented UTF-8 JSON."""
    path = Path(path)
    try:
        path.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    except OSError as exc:
        raise SurrogateError(f"{path}: cannot write the surrogate file: {exc.strerror}") from None


def read(path) -> dict:
    """The JSON document of ``path``; every failure is a :class:`SurrogateError` naming it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SurrogateError(f"{path}: surrogate file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SurrogateError(f"{path}: cannot read the surrogate file: {exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise SurrogateError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise SurrogateError(f"{path}: not a surrogate file: JSON nested too deeply to read") from None
