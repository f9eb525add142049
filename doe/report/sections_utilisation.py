"""The report's joint-utilisation section: a robot's joints against their ratings, beside a force proxy.

Drawn for a model that registers a ``joint_utilisation`` section
(:class:`sim_backend.model.ReportSection`). Everything it names comes from the
section's declaration, never from this module:

* ``responses``: the per-joint utilisations (one per joint, in joint order);
* roles ``overall`` (the largest utilisation, the study's response), ``joint``
  (the coded limiting joint, 1 to the number of joints) and ``proxy`` (the force
  proxy as a utilisation: its threshold is 1);
* the model's ``maxima`` entry of ``overall``: its per-joint, per-phase components,
  each named ``<joint's response>_<phase>``.

It reads ``limits.csv`` (the simulator's own limits on the refinement grid) and
the refined surrogate's components (``surrogate.json``, kind ``maximum``) to say
which joint limits at each grid point and how loaded every joint is there, and
``results.csv`` / ``validation.csv`` to set every simulated run's utilisation
against its proxy force.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from doe.report._style import new_figure, style, unit_label
from doe.report.html import esc, p, table
from doe.report.sections import ReportSectionPlugin

KIND = "joint_utilisation"


def utilisation_section(page, sf, units: dict, figure_key) -> None:
    """Add the section when the folder's model declares it and results.csv has its responses."""
    decl = sf.section(KIND) if sf.model else None
    if not decl or sf.results is None:
        return
    roles = dict(decl.get("roles") or {})
    joints = list(decl.get("responses") or [])
    overall, proxy = roles.get("overall"), roles.get("proxy")
    runs = pd.concat([d for d in (sf.results, sf.validation) if d is not None], ignore_index=True)
    runs = runs[runs.get("status", "done") == "done"] if "status" in runs else runs
    need = [c for c in (overall, proxy, roles.get("joint")) if c]
    if not need or any(c not in runs.columns for c in need):
        return
    target = float(sf.target) if sf.target is not None else 1.0
    proxy_target = 1.0 if proxy else None
    sec = page.section("joint-utilisation", "The robot's joints against their ratings")
    inputs = ("study.json", "results.csv", "validation.csv", "limits.csv", "surrogate.json")

    components = list((sf.model.get("maxima") or {}).get(overall, []))
    at_limit = _at_limit(sf, joints, components)
    if at_limit is not None:
        solve = sf.solve_for
        inside = at_limit["status"] == "inside"
        sec.parts.append(p(
            f"The simulator's own {esc(solve)} limit keeping every joint at or below {target:g} × its rating, "
            f"on the refinement grid (limits.csv): {int(inside.sum())} of {len(at_limit)} points have a limit "
            "inside the range" + (f", from {at_limit.loc[inside, 'limit'].min():.4g} to "
                                  f"{at_limit.loc[inside, 'limit'].max():.4g}{_u(units, solve)}" if inside.any() else "")
            + f"; at the others every joint stays within its rating up to the top of the range. The limiting "
              "joint, its phase and every joint's utilisation at the limit (at the top of the range where there "
              "is none) are the refined surrogate's components there."))
        others = [c for c in at_limit.columns[:2]]
        page.figure(sec, "utilisation_limit_map",
                    functools.partial(limit_map, at_limit, others, solve, units),
                    f"Limit map: the simulator's {solve} limit over {others[0]} × {others[1]} (limits.csv), "
                    "each point labelled with the joint (J) and phase that limit there; ≥ marks no limit "
                    "inside the range.", key=figure_key(sf, "utilisation_limit_map", inputs))
        shown = at_limit.rename(columns={"limit": f"{solve} limit{_u(units, solve)}"})
        sec.parts.append(table(shown, table_id="utilisation-at-limit",
                               caption="At each grid point: the simulator's limit and its status, the limiting "
                                       "joint and phase, and each joint's utilisation |τ_i| / rating at the limit"))
    if proxy_target is not None:
        u, f = runs[overall].to_numpy(float), runs[proxy].to_numpy(float)
        over_proxy_ok = int(((f > proxy_target) & (u <= target)).sum())
        under_proxy_bad = int(((f <= proxy_target) & (u > target)).sum())
        sec.parts.append(p(
            f"Against the force proxy ({esc(proxy)} = 1), over the {len(runs)} simulated design and "
            f"validation runs: {over_proxy_ok} exceed the proxy with every joint within {target:g} × its rating "
            f"(the proxy is conservative there), {under_proxy_bad} keep to the proxy with a joint over it (the "
            f"proxy is unsafe there). The largest utilisation of a run within the proxy is "
            f"{_max(u[f <= proxy_target])}; the largest {esc(proxy)} of a run within the ratings is "
            f"{_max(f[u <= target])}."))
        page.figure(sec, "utilisation_vs_proxy",
                    functools.partial(against_proxy, runs, overall, proxy, roles.get("joint"), target,
                                      proxy_target, units),
                    f"Each simulated run's largest joint utilisation against its {proxy}, coloured by the "
                    "limiting joint; the lines are the utilisation target and the proxy's threshold.",
                    key=figure_key(sf, "utilisation_vs_proxy", inputs))


def _u(units: dict, name: str) -> str:
    u = units.get(name, "")
    return f" {u}" if u and u not in ("-", "1") else ""


def _max(x) -> str:
    return f"{np.max(x):.3g}" if np.size(x) else "–"


def _at_limit(sf, joints: list[str], components: list[str]) -> pd.DataFrame | None:
    """limits.csv with the limiting joint, phase and per-joint utilisation at each point's limit."""
    lim, rs = sf.limits, sf.refined
    if lim is None or rs is None or not components or rs.kind != "maximum":
        return None
    # each component belongs to the joint whose response its name extends: "<joint>_<phase>"
    names = {}
    for c in components:
        owner = [j for j, r in enumerate(joints, start=1) if c.startswith(r + "_")]
        if len(owner) != 1:
            return None
        names[(owner[0], c[len(joints[owner[0] - 1]) + 1:])] = c
    phases = list(dict.fromkeys(ph for _, ph in names))
    solve = sf.solve_for
    others = [f for f in rs.factors if f != solve]
    if solve not in rs.factors or any(o not in lim.columns for o in others):
        return None
    parts = {c.response: c for c in rs.components}
    if any(n not in parts for n in names.values()) or len(names) != len(joints) * len(phases):
        return None
    top = next((float(f["high"]) for f in sf.study.get("factors", []) if f.get("name") == solve), None)
    at = lim[others].copy()
    limit = pd.to_numeric(lim["simulator_limit"], errors="coerce").to_numpy(float)
    status = lim["simulator_status"].astype(str).to_numpy()
    if top is None:
        top = float(np.nanmax(limit))
    a = np.where(np.isfinite(limit), limit, top)
    x = at.copy()
    x[solve] = a
    pred = {k: np.asarray(parts[n].predict(x), dtype=float).reshape(-1) for k, n in names.items()}
    stack = np.stack([pred[k] for k in names], axis=1)  # (points, joints x phases), joint-major
    best = np.argmax(stack, axis=1)
    keys = list(names)
    out = at.reset_index(drop=True)
    out["limit"] = a
    out["status"] = status
    out["limiting joint"] = [keys[b][0] for b in best]
    out["phase"] = [keys[b][1].replace("_", " ") for b in best]
    for j in range(1, len(joints) + 1):
        out[f"u{j} at the limit"] = np.max(np.stack([pred[(j, ph)] for ph in phases], axis=1), axis=1)
    return out


def limit_map(at_limit: pd.DataFrame, others: list[str], solve: str, units: dict):
    """Heat map of the limit over the two other factors, each cell labelled with its joint and phase."""
    xs = np.unique(at_limit[others[0]].to_numpy(float))
    ys = np.unique(at_limit[others[1]].to_numpy(float))
    z = np.full((ys.size, xs.size), np.nan)
    with style():
        fig = new_figure(height=4.2)
        ax = fig.add_subplot()
        for _, r in at_limit.iterrows():
            i, j = np.searchsorted(ys, r[others[1]]), np.searchsorted(xs, r[others[0]])
            z[i, j] = r["limit"]
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=unit_label(f"{solve} limit", units.get(solve)))
        for _, r in at_limit.iterrows():
            mark = "" if r["status"] == "inside" else "≥"
            ax.text(r[others[0]], r[others[1]], f"{mark}{r['limit']:.3g}\nJ{int(r['limiting joint'])} {r['phase']}",
                    ha="center", va="center", fontsize=7, color="white")
        ax.set_xlabel(unit_label(others[0], units.get(others[0])))
        ax.set_ylabel(unit_label(others[1], units.get(others[1])))
        ax.set_title("limit and limiting joint", loc="left")
    return fig


def against_proxy(runs: pd.DataFrame, overall: str, proxy: str, joint: str | None, target: float,
                  proxy_target: float, units: dict):
    """Scatter of each run's largest utilisation against its proxy force, by limiting joint."""
    with style():
        fig = new_figure(height=4.0)
        ax = fig.add_subplot()
        codes = runs[joint].to_numpy(float) if joint else np.zeros(len(runs))
        for c in np.unique(codes[np.isfinite(codes)]):
            sel = codes == c
            ax.scatter(runs.loc[sel, proxy], runs.loc[sel, overall], s=14, label=f"joint {int(c)}")
        ax.axhline(target, color="k", lw=1, ls="--")
        ax.axvline(proxy_target, color="0.4", lw=1, ls=":")
        ax.set_xlabel(unit_label(proxy, units.get(proxy)))
        ax.set_ylabel(unit_label(overall, units.get(overall)))
        ax.legend(title="limiting", fontsize=7)
    return fig


def _render(page, sf, units: dict) -> None:
    from doe.report.build import figure_key

    utilisation_section(page, sf, units, figure_key)


#: the plug-in (doe.report.sections): results.csv with the model's declared responses
SECTION = ReportSectionPlugin(KIND, applies=lambda sf: sf.results is not None, render=_render)
