"""RSM tables of the diagnostics section where they help: rsm's sequential ANOVA and the paths.

* The sequential (FO / TWI / PQ) ANOVA, when the fit carries it (model orders
  other than the plain quadratic, blocked fits: ``rs.sequential_anova``).
* The path of steepest ascent and descent (``rs.steepest``, rsm's rule: the
  ridge-analysis path with curvature) when the stationary point lies outside the
  coded region or the model is first-order: then the region's best lies on its
  edge and the path says which way to move the design.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from doe.report._style import pretty_unit
from doe.report.html import p, table

#: distances [coded units] the path tables list (rsm's default step of 0.5)
PATH_DIST = (0.0, 0.5, 1.0, 1.5, 2.0)


def rsm_tables(sec, rs, units: dict) -> None:
    """Append the tables that apply to ``rs`` to the section ``sec``."""
    if not rs.supports["closed_form"]:  # rsm's tables are a polynomial's
        return
    seq = rs.sequential_anova
    if isinstance(seq, pd.DataFrame) and len(seq):
        sec.parts.append("<h3>Sequential analysis of variance</h3>")
        sec.parts.append(table(seq, table_id="anova-sequential", index=True,
                               caption="Sequential (Type I) ANOVA in rsm's order: first-order terms, two-way "
                                       "interactions, pure quadratic, each given the earlier ones"))
    can = rs.canonical or {}
    order = rs.model_order
    outside = can.get("kind") != "ridge" and can.get("inside") is False
    if not (outside or order == "first-order"):
        return
    try:
        up, down = rs.steepest(dist=list(PATH_DIST)), rs.steepest(dist=list(PATH_DIST), ascent=False)
    except Exception:  # noqa: BLE001 - a path that cannot be computed is left out of the report
        return
    sec.parts.append("<h3>Paths of steepest ascent and descent</h3>")
    why = ("the model is first-order" if order == "first-order"
           else "the stationary point lies outside the coded region")
    sec.parts.append(p(f"Shown because {why}: the best of the region lies on its edge, and these paths "
                       "(rsm's steepest: ridge analysis with curvature) say which way to move the design."))
    for name, t in (("ascent", up), ("descent", down)):
        sec.parts.append(table(path_frame(rs, t, units), table_id=f"steepest-{name}",
                               caption=f"Path of steepest {name} from the centre, by distance in coded units; "
                                       "beyond the design range (any |coded| > 1) the quadratic extrapolates and "
                                       "a setting may be physically impossible (negative, say)"))


def path_frame(rs, path, units: dict) -> pd.DataFrame:
    """A steepest path for the page: units on the natural columns and whether each point is inside the design range."""
    df = pd.DataFrame(path).reset_index(drop=True)
    coded = [c for c in (f"{f}_coded" for f in rs.factors) if c in df.columns]
    if coded:
        inside = (df[coded].abs() <= 1.0 + 1e-9).all(axis=1)
        df["design range"] = np.where(inside, "inside", "outside: extrapolated")

    def head(name: str, key: str) -> str:
        u = units.get(key, "")
        return f"{name} [{pretty_unit(u)}]" if u and u not in ("-", "1") else name

    ren = {f: head(f, f) for f in rs.factors if f in df.columns}
    if "yhat" in df.columns:
        ren["yhat"] = head(f"predicted {rs.response}", rs.response)
    return df.rename(columns=ren)
