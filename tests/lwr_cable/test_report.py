"""cable_lift_lwr's report section, on a small study run end to end."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from doe.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_report_sets_each_run_against_the_force_proxy(tmp_path):
    text = (ROOT / "studies" / "cable_lift_lwr.toml").read_text()
    # the shipped study, smaller: mass x acceleration (friction fixed at 30 N*m), no validation runs,
    # no refinement, 1 s dwell
    text = re.sub(r'(?ms)^\[\[factors\]\]\nname = "friction".*?^$', "", text)
    text = text.replace("[model]\n", "[model]\nfriction = 30.0\n")
    text = text.replace("validation_runs = 20", "validation_runs = 0").replace("dwell = 3.0", "dwell = 1.0")
    text = re.sub(r"(?ms)^\[refine\]$.*?^$", "", text)
    study = tmp_path / "small.toml"
    study.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(study), "--out", str(out), "--quiet"]) == 0
    html = (out / "report.html").read_text()
    assert "The robot&#x27;s joints against their ratings" in html or "The robot's joints against their ratings" in html
    assert (out / "figures" / "utilisation_vs_proxy.png").is_file()
    # the counts the section states, recomputed from results.csv
    res = pd.read_csv(out / "results.csv")
    res = res[res["status"] == "done"]
    u, f = res["peak_torque_utilisation"], res["proxy_utilisation"]
    assert (f == res["peak_effort"] / 120.0).all()
    conservative = int(((f > 1) & (u <= 1)).sum())
    unsafe = int(((f <= 1) & (u > 1)).sum())
    assert f"{len(res)} simulated design and validation runs: {conservative} exceed the proxy" in html
    assert f"{unsafe} keep to the proxy with a joint over it" in html
    assert conservative > 0 and unsafe == 0  # the UR10 is within its ratings wherever 120 N is exceeded here
