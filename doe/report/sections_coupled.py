"""The ``coupled_torques`` report section: the LWR's input torques with and without the HOBM (paper Fig. 9).

:data:`SECTION` is its plug-in (:mod:`doe.report.sections`): it applies when the folder
holds the model's ``torques.csv``.
"""

from __future__ import annotations

import functools

import pandas as pd

from doe.report.figure_keys import TORQUE_INPUTS, figure_key
from doe.report.html import Page, table
from doe.report.inputs import ReportError, StudyFolder
from doe.report.sections import ReportSectionPlugin


def coupled_section(page: Page, sf: StudyFolder, units: dict) -> None:
    sec = page.section("coupled", "LWR input torques with and without the HOBM")
    from doe.report import fig_coupled

    try:
        page.figure(sec, "fig9_torques", functools.partial(fig_coupled.fig9, sf.torques),
                    "Input torques of the LWR (a) without the HOBM and (b) with the HOBM's inertia "
                    "(paper Fig. 9).", key=figure_key(sf, "fig9_torques", TORQUE_INPUTS))
        peaks = fig_coupled.peak_table(sf.torques)
    except (ValueError, KeyError) as exc:
        raise ReportError(f"{sf.path / 'torques.csv'}: {exc}") from None
    peaks = peaks.rename(columns={"peak_without [N*m]": "peak without the HOBM [N·m]",
                                  "peak_with [N*m]": "peak with the HOBM [N·m]", "ratio [-]": "ratio with / without [-]"})
    sec.parts.append(table(peaks, table_id="peak-torques", index=not isinstance(peaks.index, pd.RangeIndex),
                           caption="Peak |torque| per joint without and with the HOBM (torques.csv); the ratio is "
                                   "omitted (–) where the joint carries under 1 % of the largest torque without "
                                   "the HOBM, and round-off below 1e-9 of the largest is shown as 0"))


SECTION = ReportSectionPlugin("coupled_torques", applies=lambda sf: sf.torques is not None,
                              render=coupled_section)
