"""Coupled study (torques.csv) and workspace maps in the report."""

from __future__ import annotations

import base64
import re

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from doe.report import ReportError, build_report
from figchecks import check_figure
from htmltables import frame, number, parse


def _torques(folder, n=201):
    """Torques with known peaks: joint i peaks at i N*m alone and 3 i N*m with the HOBM."""
    t = np.linspace(0.0, 2.0, n)
    shape = np.sin(np.pi * t / 2.0)  # peak 1 at t = 1 s
    cols = {"t": t}
    for i in range(1, 7):
        cols[f"tau{i}"] = i * shape
    for i in range(1, 7):
        cols[f"tau{i}_hobm"] = -3.0 * i * shape
    folder.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(cols).to_csv(folder / "torques.csv", index=False)


def test_peak_torques_and_fig9(tmp_path):
    folder = tmp_path / "coupled"
    _torques(folder)
    html = build_report(folder, svg=True).read_text()  # the labels are read from the SVG
    check_figure(folder, "fig9_torques", ("joint torque [N·m]", "time t [s]", "input torques of the LWR"),
                 dict(re.findall(r'<figure id="fig-([^"]+)"><img alt="[^"]*" src="([^"]+)"', html)))
    peaks = frame(html, "peak-torques")
    assert list(peaks["joint"]) == [str(i) for i in range(1, 7)]
    np.testing.assert_allclose(peaks["peak without the HOBM [N·m]"].map(number), np.arange(1, 7), rtol=1e-5)
    np.testing.assert_allclose(peaks["peak with the HOBM [N·m]"].map(number), 3 * np.arange(1, 7), rtol=1e-5)
    np.testing.assert_allclose(peaks["ratio with / without [-]"].map(number), 3.0, rtol=1e-5)


def test_torques_without_hobm_columns_is_named(tmp_path):
    folder = tmp_path / "coupled"
    _torques(folder)
    df = pd.read_csv(folder / "torques.csv").drop(columns=["tau3_hobm"])
    df.to_csv(folder / "torques.csv", index=False)
    with pytest.raises(ReportError, match=r"torques.csv: .*tau3_hobm"):
        build_report(folder)


def test_workspace_maps_embedded(tmp_path, osc_folder):
    folder, _ = osc_folder
    (folder / "workspace").mkdir()
    Image.new("RGB", (40, 30), (200, 30, 30)).save(folder / "workspace" / "workspace_top.png")
    html = build_report(folder).read_text()
    imgs = [i for i in parse(html).images if i["alt"] == "workspace_top"]
    assert len(imgs) == 1
    raw = base64.b64decode(imgs[0]["src"].split(",", 1)[1])
    assert raw == (folder / "workspace" / "workspace_top.png").read_bytes()
