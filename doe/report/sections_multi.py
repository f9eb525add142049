"""The report's several-responses section: ``[[constraints]]`` overlay and ``[[desirability]]``.

Reads the study's constraints and desirabilities from ``study.json`` and the
surrogates of their responses (``surrogate*.json``, one per response), and
shows the feasible region of all constraints at once (shaded, each
constraint's contour drawn), the limits of the solve factor that honour every
constraint (:func:`surrogate.multi.constrained_limit`) and the Derringer–Suich
optimum (:func:`surrogate.multi.desirability`). User text (response names) is
escaped by the table and figure helpers.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from doe.report._style import new_figure
from doe.report.html import p, table


def _surfaces(sf, responses):
    have = {r: sf.surrogates[r] for r in responses if r in sf.surrogates}
    missing = [r for r in responses if r not in have]
    return have, missing


def multi_section(page, sf, units: dict) -> None:
    """Add the section when the study has ``[[constraints]]`` or ``[[desirability]]``."""
    from surrogate.multi import Constraint, Desirability, constrained_limit, desirability, overlay

    cons_raw = list(sf.study.get("constraints") or [])
    des_raw = list(sf.study.get("desirability") or [])
    if not (cons_raw or des_raw) or not sf.surrogates:
        return
    sec = page.section("several-responses", "Several responses: constraints and desirability")
    if cons_raw:
        cons = [Constraint(c["response"], c["op"], float(c["value"])) for c in cons_raw]
        surf, missing = _surfaces(sf, [c.response for c in cons])
        if missing:
            sec.parts.append(p(f"No surrogate of {', '.join(missing)} in the folder: the constraints "
                               "cannot be shown."))
        else:
            rs0 = next(iter(surf.values()))
            solve = sf.solve_for if sf.solve_for in rs0.factors else rs0.factors[0]
            other = [f for f in rs0.factors if f != solve]
            sec.parts.append(p("Constraints: " + "; ".join(
                f"{c}{units.get(c.response, '') and ' ' + units.get(c.response, '')}" for c in cons)
                + ". Shaded: where every constraint holds; each constraint's boundary is drawn."))
            if other:
                x = sf.tune if sf.tune in other else other[0]
                ov = overlay(surf, cons, x=x, y=solve, n=121)
                fig = new_figure(height=4.2)
                ax = fig.add_subplot()
                X, Y = np.meshgrid(ov.xs, ov.ys)
                ax.contourf(X, Y, ov.feasible.astype(float), levels=[0.5, 1.5], colors=["#9fd8a0"], alpha=0.7)
                for i, c in enumerate(cons):
                    cs = ax.contour(X, Y, ov.predictions[c.response], levels=[c.value], colors=[f"C{i}"])
                    ax.clabel(cs, fmt={c.value: str(c)}, fontsize=8)
                ax.set_xlabel(x)
                ax.set_ylabel(solve)
                fixed = ", ".join(f"{k} = {v:.4g}" for k, v in ov.fixed.items())
                ax.set_title(f"feasible region of every constraint{' at ' + fixed if fixed else ''}", fontsize=9)
                page.figure(sec, "constraints_overlay", fig,
                            f"Overlay of the constraints over {x} and {solve}"
                            + (f" ({fixed})" if fixed else "") + f"; {100 * ov.fraction:.3g} % of the plane is feasible.")
            rows = []
            grid = _grid(rs0, other)
            for pt in grid:
                t = constrained_limit(surf, cons, solve, side=sf.side, **pt)
                row = dict(pt)
                for r in t.itertuples():
                    if r.constraint != "all":
                        row[f"limit by {r.constraint}"] = r.limit
                row[f"{solve} limit (all)"] = float(t.limit.iloc[-1])
                row["status"] = str(t.status.iloc[-1])
                bind = t.constraint[t.binding].tolist()
                row["binding"] = ", ".join(bind) or "none"
                rows.append(row)
            sec.parts.append(table(pd.DataFrame(rows), table_id="constrained-limits",
                                   caption=f"Limit of {solve} ({sf.side} side) honouring every constraint: the "
                                           "smallest first crossing (largest for the lower side)"))
    if des_raw:
        specs = [Desirability(d["response"], d["goal"], float(d["low"]), float(d["high"]),
                              None if d.get("target") is None else float(d["target"]),
                              float(d.get("weight", 1.0)), float(d.get("importance", 1.0))) for d in des_raw]
        surf, missing = _surfaces(sf, [s.response for s in specs])
        if missing:
            sec.parts.append(p(f"No surrogate of {', '.join(missing)} in the folder: no desirability."))
            return
        res = desirability(surf, specs)
        spec_t = pd.DataFrame([{"response": s.response, "goal": s.goal, "low": s.low, "high": s.high,
                                "target": s.target if s.target is not None else float("nan"),
                                "weight": s.weight, "importance": s.importance,
                                "predicted at the optimum": res.predicted[s.response],
                                "desirability d": res.individual[s.response]} for s in specs])
        sec.parts.append(table(spec_t, table_id="desirability",
                               caption="Derringer–Suich desirability of each response at the optimum"))
        pt = pd.DataFrame({"factor": list(res.point), "value": list(res.point.values())})
        sec.parts.append(table(pt, table_id="desirability-optimum",
                               caption=f"Point of the largest overall desirability D = {res.overall:.4g} "
                                       "(grid of the region, then bounded Powell; deterministic)"))


def _grid(rs, others, levels: int = 3):
    """Points over the other factors (``levels`` each, low..high) for the limits table."""
    import itertools

    if not others:
        return [{}]
    axes = [np.linspace(*rs.coding[f], levels) for f in others]
    return [{f: float(v) for f, v in zip(others, combo)} for combo in itertools.product(*axes)]
