"""Small prepared results folders shaped like the shipped studies' (their factors, ranges, design,
roles and model), with responses from a known smooth function: nothing is simulated.

Used by the figure checks, which must see every figure a shipped study's report draws.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[2]


def _response(coded: pd.DataFrame, study, scale: float) -> np.ndarray:
    """A quadratic in coded units that crosses the target inside the region, rising with the
    solve factor for ``side = "upper"`` and falling with it for ``"lower"``."""
    an = study.analysis
    target = float(an.target)
    names = list(coded.columns)
    solve = an.solve if an.solve in names else names[-1]
    sign = 1.0 if an.side == "upper" else -1.0
    y = np.full(len(coded), target)
    y += sign * 0.3 * target * coded[solve].to_numpy(float)
    for k, n in enumerate(x for x in names if x != solve):
        c = coded[n].to_numpy(float)
        y += (0.08 + 0.04 * k) * target * c + 0.06 * target * c * c
    if len(names) > 1:
        y += 0.03 * target * coded[names[0]].to_numpy(float) * coded[names[1]].to_numpy(float)
    return scale * y


def shipped_like_folder(study_name: str, out: Path) -> Path:
    """``out`` laid out as ``doe run studies/<study_name>.toml`` writes it, minus the simulation.

    design.csv from the study's own design, results.csv with every listed response,
    study.json, and surrogate.json fitted (quadratic) to the first response with the
    study's question; for a coupled study also torques.csv.
    """
    import surrogate
    from doe.design import design_table, make_design
    from doe.study import load_study

    study = load_study(ROOT / "studies" / f"{study_name}.toml")
    out.mkdir(parents=True, exist_ok=True)
    coded = make_design(study.design, study.factors, study.seed)
    design = design_table(coded, study.factors)
    design.to_csv(out / "design.csv", index=False)
    res = design[["run_id", *study.factor_names]].copy()
    responses = list(study.responses)
    for j, r in enumerate(responses):
        res[r] = _response(coded, study, 1.0 - 0.1 * j)
    from sim_backend.registry import get_backend

    # a response the model declares the largest of others is exactly that, as the model reports it
    for r, parts in getattr(get_backend(study.model), "maxima", {}).items():
        if r in res and all(c in res for c in parts):
            res[r] = res[list(parts)].max(axis=1)
    res["status"] = "done"
    res["reason"] = ""
    res.to_csv(out / "results.csv", index=False)
    (out / "study.json").write_text(json.dumps({"study": study.to_dict(), "fingerprint": "f" * 64,
                                                "study_hash": study.hash("f" * 64)}))
    an = study.analysis
    if an.fit:
        rs = surrogate.fit(res, study.factor_names, an.response,
                           coding={f.name: (f.low, f.high) for f in study.factors},
                           units={f.name: f.units for f in study.factors}, target=an.target,
                           solve=an.solve, side=an.side)
        rs.save(out / "surrogate.json")
    if study.model == "coupled_lwr":
        t = np.linspace(0.0, 2.0, 201)
        shape = np.sin(np.pi * t / 2.0)
        cols = {"t": t, **{f"tau{i}": i * shape for i in range(1, 7)},
                **{f"tau{i}_hobm": -3.0 * i * shape for i in range(1, 7)}}
        pd.DataFrame(cols).to_csv(out / "torques.csv", index=False)
    return out


def workspace_analysis(study_name: str):
    """The shipped study's cooperative-workspace analysis (what ``doe workspace`` draws)."""
    from doe.commands.workspace import task_of
    from doe.study import load_study
    from sim_backend import workspace as ws

    study = load_study(ROOT / "studies" / f"{study_name}.toml")
    return ws.analyse_workspace(ws.CooperativeTask.from_dict(task_of(study)))
