"""What was run: the campaign's runs, failures and timings, and the workspace maps the run drew."""

from __future__ import annotations

import pandas as pd

from doe.report.html import Page, esc, p, table
from doe.report.inputs import StudyFolder
from doe.report.words import _unit_headers


#: what each workspace map shows (doe.report.fig_workspace draws them)
WORKSPACE_CAPTIONS = {
    "workspace_top": "top view at the task height: the HOBM's singularity margin |sin φ2| (colour; dashed "
                     "where it falls to the threshold), the LWR's reach (blue), the cooperative workspace both "
                     "reach (dotted, white outline), the payload path with its smallest HOBM and LWR margins, and "
                     "the best column placement with the HOBM's reach from there.",
    "workspace_side": "side view through the HOBM column towards the LWR (s: signed distance from the column): "
                      "the HOBM's margin, the LWR's reach and the cooperative workspace against height.",
}


def workspace_section(page: Page, sf: StudyFolder) -> None:
    import base64

    sec = page.section("workspace", "Cooperative workspace")
    w = sf.workspace
    if w is not None:
        def where(t, xyz):
            return "" if t is None else f"t = {t:.3f} s at [{', '.join(f'{v:.3f}' for v in xyz)}] m"

        pl = w["placement"]
        rows = [
            ("HOBM smallest |sin φ2|", w["hobm_min_margin"], where(w["hobm_min_time"], w["hobm_min_xyz"]),
             w["hobm_threshold"]),
            ("LWR smallest inverse condition number", w["lwr_min_margin"],
             where(w["lwr_min_time"], w["lwr_min_xyz"] or []), w["lwr_threshold"]),
            ("flagged segments", len(w["segments"]),
             "; ".join(f"{g['machine']} {g['kind']} t = {g['t_start']:.3f} to {g['t_end']:.3f} s"
                       for g in w["segments"]), ""),
            ("cooperative area at the task height [m²]", w["cooperative_area"], f"z = {w['z']:.3f} m", ""),
            (f"best column placement ({pl['objective']})", pl["best_value"],
             f"column [{', '.join(f'{v:.3f}' for v in pl['best_base'])}] m, gain "
             f"{'–' if pl['gain'] is None else format(pl['gain'], '+.3f')} over "
             f"[{', '.join(f'{v:.3f}' for v in pl['naive_base'])}] m", ""),
        ]
        sec.parts.append(table(pd.DataFrame(rows, columns=["quantity", "value", "where", "threshold"]),
                               table_id="workspace-margins",
                               caption="Singularity margins along the path (workspace/workspace.json)"))
    for img in sf.workspace_images:
        b64 = base64.b64encode(img.read_bytes()).decode("ascii")
        sec.parts.append(f'<figure><img alt="{esc(img.stem)}" src="data:image/png;base64,{b64}">'
                         f"<figcaption><b>{esc(img.stem)}</b> (workspace/{esc(img.name)})"
                         + (f": {esc(WORKSPACE_CAPTIONS[img.stem])}" if img.stem in WORKSPACE_CAPTIONS else "")
                         + "</figcaption></figure>")


def campaign_section(page: Page, sf: StudyFolder, units: dict) -> None:
    sec = page.section("campaign", "The campaign")
    res, des = sf.results, sf.design
    nf = len(sf.failed)
    sec.parts.append(p(f"{len(res)} design runs: {len(res) - nf} done, {nf} failed."))
    if nf:
        sec.parts.append("<h3>Failed runs</h3>")
        fcols = ["run_id", *[f for f in sf.factor_names if f in res.columns], "reason"]
        sec.parts.append(table(_unit_headers(sf.failed[fcols], units), table_id="failures", caption="Runs that failed and why"))
    coded = [c for c in des.columns if c.endswith("_coded")]
    merged = des[["run_id", *[f for f in sf.factor_names if f in des.columns], *coded]].merge(
        res.drop(columns=[c for c in sf.factor_names if c in res.columns]), on="run_id", how="left")
    merged["status"] = merged["status"].fillna("not run")
    merged["reason"] = merged["reason"].fillna("")
    sec.parts.append("<h3>Design and results</h3>")
    sec.parts.append(table(_unit_headers(merged, units), table_id="design-results", scroll=True,
                           row_class=lambda r: "failed" if r["status"] != "done" else "",
                           caption="Each design run (design.csv) with its status and responses (results.csv)"))
    if sf.validation is not None:
        sec.parts.append("<h3>Validation runs</h3>")
        sec.parts.append(table(_unit_headers(sf.validation, units), table_id="validation-runs", scroll=True,
                               row_class=lambda r: "failed" if r["status"] != "done" else "",
                               caption="Seeded Latin-hypercube validation runs (validation.csv)"))
    if sf.timings:
        t = sf.timings
        rows = [{"phase": k, "seconds": float(v)} for k, v in dict(t.get("phases", {})).items()]
        sec.parts.append("<h3>Timings</h3>")
        th = t.get("study_hash")
        if th and sf.study_hash and th != sf.study_hash:
            sec.parts.append('<p class="warn">timings.json belongs to another version of the study '
                             "(its study_hash differs from study.json's).</p>")
        if rows:
            left_out = "report" not in dict(t.get("phases", {}))
            cap = "Seconds per phase (timings.json)"
            if left_out:
                # the page is drawn from the timings.json written just before it: its own phase is not
                # there yet, so this total is short of the terminal's by the report's time
                cap += ("; written just before this page was drawn, so it leaves out the report's own "
                        "phase, and total [s] below is short of the run's by it (timings.json in the "
                        "folder holds the whole run)")
            sec.parts.append(table(pd.DataFrame(rows), table_id="timings", caption=cap))
        notes = [str(n) for n in t.get("notes", []) if n]
        if notes:
            sec.parts.append("<ul>" + "".join(f"<li>{esc(n)}</li>" for n in notes) + "</ul>")
        other = {k: v for k, v in t.items() if k != "phases" and not isinstance(v, (dict, list))}
        if other:
            # timings.json's "total" is the invocation's wall time in seconds
            shown = ["total [s]" if k == "total" else k for k in other]
            sec.parts.append(table(pd.DataFrame({"quantity": shown, "value": list(other.values())}),
                                   table_id="timings-counts", caption="Work done in this invocation (timings.json)"))
