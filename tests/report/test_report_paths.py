"""The steepest-path tables say where the path leaves the design range: coded |x| > 1 for any factor."""

from __future__ import annotations

import numpy as np

from doe.report.sections_rsm import PATH_DIST, path_frame
from report_folders import FACTORS, fit_surrogate, make_ccd_folder


def test_path_rows_outside_the_coded_cube_are_marked_and_natural_columns_carry_units(tmp_path):
    rs = fit_surrogate(make_ccd_folder(tmp_path / "ccd"))
    units = {n: u for n, u, *_ in FACTORS} | {"peak_effort": "N"}
    for ascent in (True, False):
        raw = rs.steepest(dist=list(PATH_DIST), ascent=ascent)
        df = path_frame(rs, raw, units)
        # the coding of the surrogate, applied here: natural -> coded, outside when any |coded| > 1
        coded = np.column_stack([(raw[f] - 0.5 * (lo + hi)) / (0.5 * (hi - lo)) for f, (lo, hi) in rs.coding.items()])
        outside = (np.abs(coded) > 1 + 1e-9).any(axis=1)
        assert list(df["design range"] == "inside") == list(~outside)
        assert outside.any() and not outside[0]  # the path starts at the centre and leaves the cube by dist 2
        assert {"friction [N·m]", "mass [kg]", "acceleration [m/s²]", "predicted peak_effort [N]"} <= set(df.columns)
