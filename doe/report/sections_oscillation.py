"""The ``oscillation`` report section: the HOBM's links swinging after the robot stops (paper Fig. 10).

A model that records traces of the swing declares it (``ReportSection("oscillation")``);
:data:`SECTION` is its plug-in (:mod:`doe.report.sections`).
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from doe.report import fig_oscillation as fo
from doe.report.figure_keys import TRACE_INPUTS, figure_key
from doe.report.html import Page, table
from doe.report.inputs import StudyFolder, stop_time
from doe.report.sections import ReportSectionPlugin
from doe.report.summary import _responses, _varying
from doe.report.words import _unit_headers


def oscillation_section(page: Page, sf: StudyFolder, units: dict) -> None:
    res = sf.results
    factors = _varying(sf) or sf.factor_names
    sec = page.section("oscillation", "Oscillation of the HOBM after the robot stops")
    runs = []
    order = res.sort_values(factors) if factors else res
    for _, row in order.iterrows():
        tr = sf.traces.get(str(row["run_id"]))
        if tr is None or row["status"] != "done":
            continue
        ts, how = run_stop_time(sf, row, tr)
        runs.append((row, tr, ts))
    if runs:
        page.figure(sec, "fig10_oscillation", functools.partial(fo.fig10, runs, factors, units),
                    "Angles of link 1 (a) and link 2 (b) of the HOBM after the robot stops, one curve per run "
                    f"(paper Fig. 10); the stop time is taken from {how}.",
                    key=figure_key(sf, "fig10_oscillation", TRACE_INPUTS))
    declared = (sf.section("oscillation") or {}).get("responses", [])
    resp = [r for r in _responses(sf) if r in declared] or _responses(sf)
    if factors and resp:
        page.figure(sec, f"effort_vs_{factors[0]}",
                    functools.partial(fo.effort_vs_factor, res, factors[0], resp, units, sf.target),
                    f"Peak robot effort of each run against {factors[0]}.",
                    key=figure_key(sf, f"effort_vs_{factors[0]}", TRACE_INPUTS))
        cols = ["run_id", *factors, *resp]
        sec.parts.append(table(_unit_headers(res[res["status"] == "done"][cols].sort_values(factors[0]), units),
                               table_id="oscillation-results", caption="Peak efforts per run (results.csv)"))


def run_stop_time(sf: StudyFolder, row: pd.Series, trace: pd.DataFrame) -> tuple[float, str]:
    """The run's stop time [s] and where it came from.

    The model's own ``stop_time`` of the run (``traces/events.csv``, computed by
    the model from the run's parameters) when the folder has it; otherwise
    from the trace, where the payload stops moving.
    """
    ev = sf.events
    if ev is not None and "stop_time" in ev.columns:
        match = ev[ev["run_id"] == str(row["run_id"])]
        if len(match) and np.isfinite(float(match["stop_time"].iloc[0])):
            return float(match["stop_time"].iloc[0]), "the model (traces/events.csv)"
    return stop_time(trace), "the trace, where the payload stops moving"



#: the plug-in: traces to draw, and the model's ``oscillation`` declaration
SECTION = ReportSectionPlugin("oscillation", applies=lambda sf: bool(sf.traces) and sf.results is not None,
                              render=oscillation_section)
