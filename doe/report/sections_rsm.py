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

from doe.report.html import p, table

#: distances [coded units] the path tables list (rsm's default step of 0.5)
PATH_DIST = (0.0, 0.5, 1.0, 1.5, 2.0)


def rsm_tables(sec, rs, units: dict) -> None:
    """Append the tables that apply to ``rs`` to the section ``sec``."""
    seq = getattr(rs, "sequential_anova", None)
    if isinstance(seq, pd.DataFrame) and len(seq):
        sec.parts.append("<h3>Sequential analysis of variance</h3>")
        sec.parts.append(table(seq, table_id="anova-sequential", index=True,
                               caption="Sequential (Type I) ANOVA in rsm's order: first-order terms, two-way "
                                       "interactions, pure quadratic, each given the earlier ones"))
    can = getattr(rs, "canonical", None) or {}
    order = getattr(rs, "model_order", "quadratic")
    outside = can.get("kind") != "ridge" and can.get("inside") is False
    if not (outside or order == "first-order") or not hasattr(rs, "steepest"):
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
        sec.parts.append(table(pd.DataFrame(t).reset_index(drop=True), table_id=f"steepest-{name}",
                               caption=f"Path of steepest {name} from the centre, by distance in coded units"))
