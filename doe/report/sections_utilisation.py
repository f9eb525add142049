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
which joint limits at each grid point and how loaded every joint is there,
``proxy_limits.csv`` (the proxy's own simulator limit on the same grid) to set
the two limits side by side, ``limit_trace.csv`` (one run at the nominal point's
simulator limit) for every joint's utilisation over time there, and
``results.csv`` / ``validation.csv`` to set every simulated run's utilisation
against its proxy force.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from doe.report._style import new_figure, pretty_unit, style, unit_label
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
    _trace_at_limit(page, sec, sf, decl, units, target, figure_key)
    _proxy_limits(page, sec, sf, proxy, units, figure_key)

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


def _read(sf, name: str) -> pd.DataFrame | None:
    path = sf.path / name
    if not path.is_file():
        return None
    try:
        return pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError):
        return None


def _trace_at_limit(page, sec, sf, decl: dict, units: dict, target: float, figure_key) -> None:
    """Every joint's utilisation over the cycle at the nominal point's simulator limit (limit_trace.csv).

    The columns are named as the campaign writes them (``doe.campaign.comparisons``):
    the declared trace columns ``<name> [<unit>]`` (the dimensionless ones, the
    utilisations, are plotted), the study's factors ``<factor> [<unit>]`` (the point
    and the limit), ``limit_status`` and the model's instants ``<event> [s]``.
    """
    tr = _read(sf, "limit_trace.csv")
    if tr is None or "t [s]" not in tr.columns or tr.empty:
        return
    declared = {f"{c} [{u}]": u for c, u in dict(decl.get("trace") or {}).items()}
    cols = [c for c, u in declared.items() if u in ("-", "1", "") and c in tr.columns]
    named = {f"{f.get('name')} [{f.get('units', '')}]": str(f.get("name")) for f in sf.study.get("factors", [])}
    factors = list(named)
    point = [c for c in factors if c in tr.columns]
    solve = sf.solve_for
    if not cols or not point:
        return
    at = {named[c]: float(tr[c].iloc[0]) for c in point}
    status = str(tr["limit_status"].iloc[0]) if "limit_status" in tr.columns else ""
    where = ", ".join(f"{n} {v:.4g}{_u(units, n)}" for n, v in at.items())
    u = tr[cols].to_numpy(float)
    j, k = np.unravel_index(int(np.argmax(u)), u.shape)
    t_peak = float(tr["t [s]"].iloc[j])
    peak_name = cols[k].split(" [")[0]
    peak_name = f"joint {peak_name[-1]}" if peak_name[-1].isdigit() else peak_name
    why = {"all_feasible": f"the top of the {esc(solve)} range: no joint reaches {target:g} × its rating below it",
           "none_feasible": f"the low end of the {esc(solve)} range: a joint exceeds {target:g} × its rating "
                            "already there"}.get(status, f"the simulator's {esc(solve)} limit")
    sec.parts.append(p(
        f"At the nominal point ({esc(where)}; {why}), the simulator's run gives every joint's utilisation "
        f"|τ_i(t)| / τ_max,i over the whole cycle (limit_trace.csv). The largest is {np.max(u):.3g}, of "
        f"{esc(peak_name)} at t = {t_peak:.3g} s."))
    taken = {"t [s]", "limit_status", *declared, *factors}
    events = {c[:-len(" [s]")]: float(tr[c].iloc[0]) for c in tr.columns if c.endswith(" [s]") and c not in taken}
    page.figure(sec, "utilisation_trace_at_limit",
                functools.partial(trace_figure, tr, cols, events, target),
                f"Each joint's torque over its rating, |τ_i(t)| / τ_max,i, at the nominal point's simulator "
                f"limit ({where}); the dashed line is the target ({target:g}), the dotted ones the instants "
                "the model names.",
                key=figure_key(sf, "utilisation_trace_at_limit", ("limit_trace.csv", "study.json")))


def trace_figure(tr: pd.DataFrame, cols: list[str], events: dict, target: float):
    """The utilisation columns of ``limit_trace.csv`` against time."""
    with style():
        fig = new_figure(height=3.8)
        ax = fig.add_subplot()
        t = tr["t [s]"].to_numpy(float)
        for c in cols:
            name = c.split(" [")[0]
            ax.plot(t, tr[c].to_numpy(float), lw=1.1, label=f"joint {name[-1]}" if name[-1].isdigit() else name)
        ax.axhline(target, color="k", lw=1, ls="--")
        for name, at in events.items():
            ax.axvline(at, color="0.4", lw=1, ls=":")
            ax.annotate(name.replace("_", " "), (at, 0.98), xycoords=("data", "axes fraction"), fontsize=7,
                        ha="right", va="top", rotation=90, color="0.3")
        ax.set_ylim(bottom=0.0)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("|τ_i| / τ_max,i [-]")
        ax.legend(fontsize=7, ncol=3)
    return fig


def _proxy_limits(page, sec, sf, proxy: str | None, units: dict, figure_key) -> None:
    """The question's simulator limit beside the proxy's on the same grid (proxy_limits.csv)."""
    pl = _read(sf, "proxy_limits.csv")
    need = ("simulator_limit", "proxy_limit", "proxy_rel_difference", "difference_bound")
    if pl is None or not proxy or any(c not in pl.columns for c in need) or pl.empty:
        return
    solve = sf.solve_for
    others = [c for c in pl.columns if c not in need and not c.endswith("_status")]
    d, bound = pl["proxy_rel_difference"].to_numpy(float), pl["difference_bound"].astype(str).to_numpy()
    cons, unsafe = np.isfinite(d) & (d < 0), np.isfinite(d) & (d > 0)
    same = np.isfinite(d) & (d == 0)

    def span(sel) -> str:
        lo, hi = np.min(np.abs(d[sel])), np.max(np.abs(d[sel]))
        exact = bool(np.all(bound[sel] == "exact"))
        return f"{'' if exact else 'at least '}{100 * lo:.3g} % to {100 * hi:.3g} %"

    parts = []
    if cons.any():
        parts.append(f"conservative at {int(cons.sum())} (it allows {span(cons)} less)")
    if unsafe.any():
        parts.append(f"unsafe at {int(unsafe.sum())} (it allows {span(unsafe)} more)")
    if same.any():
        parts.append(f"equal at {int(same.sum())}")
    unknown = int((~np.isfinite(d)).sum())
    if unknown:
        parts.append(f"not comparable at {unknown} (both limits beyond the range, or a point without a limit)")
    sec.parts.append(p(
        f"Is the proxy the right stand-in? The simulator's own {esc(solve)} limit of the proxy "
        f"({esc(proxy)} ≤ 1) on the same grid (proxy_limits.csv), against the joints' limit: of "
        f"{len(pl)} points the proxy is {esc('; '.join(parts)) or 'never comparable'}. A limit at the top of "
        "the range only bounds the real one, which lies beyond it: the difference is then a bound "
        "(difference_bound)."))
    key = figure_key(sf, "utilisation_proxy_limits", ("proxy_limits.csv", "study.json"))
    if len(others) == 2:
        page.figure(sec, "utilisation_proxy_limits", functools.partial(proxy_figure, pl, others, solve, units),
                    f"The {solve} limit of the joints' ratings (left) and of the proxy {proxy} ≤ 1 (middle), both "
                    f"the simulator's own on the same grid of {others[0]} × {others[1]}, and the proxy's "
                    "difference (right: negative = conservative; ≤ / ≥ mark a bound).", key=key)
    elif len(others) == 1:
        page.figure(sec, "utilisation_proxy_limits", functools.partial(proxy_lines, pl, others[0], solve, units),
                    f"The {solve} limit of the joints' ratings and of the proxy {proxy} ≤ 1 along {others[0]}, "
                    "both the simulator's own at the same points (open marks: the top of the range, a bound).",
                    key=key)
    shown = pl.rename(columns={"simulator_limit": f"joints' limit{_u(units, solve)}",
                               "simulator_status": "joints' status",
                               "proxy_limit": f"proxy's limit{_u(units, solve)}", "proxy_status": "proxy's status"})
    shown["proxy_rel_difference"] = 100 * shown["proxy_rel_difference"]
    shown = shown.rename(columns={"proxy_rel_difference": "proxy − joints [%]"})
    sec.parts.append(table(shown, table_id="utilisation-proxy-limits",
                           caption="At each grid point: the joints' limit and the proxy's, both the simulator's "
                                   "own, and the proxy's difference relative to the joints' limit (positive: "
                                   "the proxy allows more than the joints take)"))


def proxy_lines(pl: pd.DataFrame, other: str, solve: str, units: dict):
    """The joints' limit and the proxy's along the one other factor."""
    order = np.argsort(pl[other].to_numpy(float))
    x = pl[other].to_numpy(float)[order]
    with style():
        fig = new_figure(height=3.6)
        ax = fig.add_subplot()
        for col, status, label in (("simulator_limit", "simulator_status", "joints' ratings"),
                                   ("proxy_limit", "proxy_status", "proxy")):
            y = pl[col].to_numpy(float)[order]
            bound = pl[status].astype(str).to_numpy()[order] == "all_feasible"
            line, = ax.plot(x, y, lw=1.3, label=label)
            ax.scatter(x[~bound], y[~bound], s=16, color=line.get_color())
            ax.scatter(x[bound], y[bound], s=16, facecolors="none", edgecolors=line.get_color())
        ax.set_xlabel(unit_label(other, units.get(other)))
        ax.set_ylabel(unit_label(f"{solve} limit", units.get(solve)))
        ax.legend(fontsize=7)
    return fig


def proxy_figure(pl: pd.DataFrame, others: list[str], solve: str, units: dict):
    """Three maps over the grid: the joints' limit, the proxy's, and their relative difference."""
    xs = np.unique(pl[others[0]].to_numpy(float))
    ys = np.unique(pl[others[1]].to_numpy(float))

    def grid(col):
        z = np.full((ys.size, xs.size), np.nan)
        for _, r in pl.iterrows():
            z[np.searchsorted(ys, r[others[1]]), np.searchsorted(xs, r[others[0]])] = r[col]
        return z

    a, b, d = grid("simulator_limit"), grid("proxy_limit"), 100 * grid("proxy_rel_difference")
    lo, hi = np.nanmin([np.nanmin(a), np.nanmin(b)]), np.nanmax([np.nanmax(a), np.nanmax(b)])
    with style():
        fig = new_figure(height=3.6)
        axes = fig.subplots(1, 3, sharey=True)
        for ax, z, title in ((axes[0], a, "joints' ratings"), (axes[1], b, "proxy")):
            mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis", vmin=lo, vmax=hi)
            ax.set_title(title, loc="left")
            status = "simulator_status" if z is a else "proxy_status"
            for _, r in pl.iterrows():
                lim = r["simulator_limit" if z is a else "proxy_limit"]
                mark = "≥" if str(r[status]) == "all_feasible" else ""
                if np.isfinite(lim):
                    ax.text(r[others[0]], r[others[1]], f"{mark}{lim:.3g}", ha="center", va="center",
                            fontsize=6, color="white" if lim < lo + 0.6 * (hi - lo) else "black")
        fig.colorbar(mesh, ax=axes[:2], label=unit_label(f"{solve} limit", units.get(solve)))
        m = np.nanmax(np.abs(d)) if np.isfinite(d).any() else 1.0
        mesh = axes[2].pcolormesh(xs, ys, d, shading="nearest", cmap="RdBu_r", vmin=-m, vmax=m)
        fig.colorbar(mesh, ax=axes[2], label="proxy − joints [%]")
        axes[2].set_title("difference", loc="left")
        for _, r in pl.iterrows():
            v = 100 * r["proxy_rel_difference"]
            mark = {"at most": "≤", "at least": "≥"}.get(str(r["difference_bound"]), "")
            axes[2].text(r[others[0]], r[others[1]], "–" if not np.isfinite(v) else f"{mark}{v:.0f}",
                         ha="center", va="center", fontsize=6)
        for ax in axes:
            ax.set_xlabel(unit_label(others[0], units.get(others[0])))
        axes[0].set_ylabel(unit_label(others[1], units.get(others[1])))
    return fig


def _u(units: dict, name: str) -> str:
    u = units.get(name, "")
    return f" {pretty_unit(u)}" if u and u not in ("-", "1") else ""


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
