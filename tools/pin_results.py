"""Pin the headline results of the shipped studies: run them, record the numbers, or check them.

    python tools/pin_results.py                    # run every shipped study, rewrite the record
    python tools/pin_results.py cable_lift_ccd     # re-pin one study only (the others are kept)
    python tools/pin_results.py --check            # run and compare with the record, write nothing

The record is ``tests/pinned/shipped_results.json``; ``tests/pinned/test_shipped_results.py``
runs every shipped study (``studies/*.toml`` except ``annotated_example.toml``) and
compares with it. Re-pinning is deliberate: the diff of the JSON file shows in review
which headline moved. Each value carries its unit, its tolerance and why that
tolerance (:data:`TOLERANCES`).

What is pinned, per study (whatever of it the study writes):

* the limit at each ``[analysis] limit_checks`` point, the simulator's (root-finding on
  the model) and the surrogate's, with their statuses;
* the surrogate's limit at the nominal point (every other factor at its centre), as the
  report's summary states it;
* the fit statistics R², adjusted and predicted R², RMSE, and the held-out validation RMSE
  and largest error;
* the mean and the largest value of every response over the design runs;
* studies with traces (oscillation_vs_friction): every run's responses and the best
  simulated level of the factor (lowest ``[analysis] response``);
* studies with ``torques.csv`` (coupled_torques): each joint's peak torque with and
  without the HOBM (docs/coupled.md's table).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RECORD = REPO / "tests" / "pinned" / "shipped_results.json"
COMMAND = "python tools/pin_results.py"

#: tolerance of each kind of value: (rtol, atol, why)
TOLERANCES = {
    "simulated": (1e-6, 1e-9, "a deterministic simulation, bit-identical for any worker count on one "
                              "machine; 1e-6 relative leaves room for another libm/BLAS/CPU and is far "
                              "below any change of the model (1 % more friction moves these by > 1e-3)"),
    "limit": (1e-6, 1e-9, "a root of the simulator or of the surrogate, found to ~1e-10; 1e-6 relative "
                          "as for the simulated values it comes from"),
    "statistic": (0.0, 1e-6, "a fit statistic of the simulated runs: 1e-6 absolute, far below what a "
                             "changed design or model moves"),
    "gp_limit": (1e-4, 1e-9, "a limit of the refined Gaussian process: its hyperparameters come from "
                             "L-BFGS-B restarts, whose last digits can follow the BLAS; 1e-4 relative is "
                             "still 100x below the refinement's 1 % tolerance"),
    "level": (0.0, 0.0, "a design level chosen by comparing simulated values: exact"),
    "status": (None, None, "a word: exact"),
}


def shipped_studies() -> list[Path]:
    """The shipped studies a user runs (the annotated example documents keys, it is no study)."""
    return sorted(p for p in (REPO / "studies").glob("*.toml") if p.stem != "annotated_example")


def study_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _fmt_point(row, names) -> str:
    return ", ".join(f"{n}={float(row[n]):g}" for n in names)


def headlines(folder: Path) -> dict[str, dict]:
    """The headline values of a finished ``doe run`` folder: key -> {value, unit, kind}."""
    import numpy as np
    import pandas as pd

    study = json.loads((folder / "study.json").read_text())["study"]
    analysis = study.get("analysis", {})
    factors = [f["name"] for f in study["factors"]]
    units = {f["name"]: f.get("units", "-") for f in study["factors"]}
    out: dict[str, dict] = {}

    def put(key, value, unit, kind):
        if isinstance(value, (float, np.floating)):
            value = float(value)
            value = None if math.isnan(value) else value  # JSON has no NaN
        elif isinstance(value, (np.integer,)):
            value = int(value)
        out[key] = {"value": value, "unit": unit, "kind": kind}

    from sim_backend.registry import get_backend

    runits = dict(get_backend(study["model"]).responses)
    res = pd.read_csv(folder / "results.csv")
    done = res[res.status == "done"]
    put("design_runs_done", int(len(done)), "-", "level")
    responses = [c for c in res.columns if c in runits]
    for r in responses:
        put(f"results.mean({r})", done[r].mean(), runits[r], "simulated")
        put(f"results.max({r})", done[r].max(), runits[r], "simulated")

    def put_centre_limit(rs, name, kind):
        """The surrogate's limit of the solve factor with the other factors at their centres."""
        solve = analysis.get("solve")
        if solve not in rs.factors:
            return
        fixed = {f: 0.5 * sum(rs.coding[f]) for f in rs.factors if f != solve}
        lim = rs.limit(solve, target=analysis["target"], side=analysis.get("side", "upper"), at=fixed)
        key = f"{name}[{', '.join(f'{f}={v:g}' for f, v in fixed.items())}]"
        put(key + ".value", float(np.ravel(lim.value)[0]), units.get(solve, "-"), kind)
        put(key + ".status", str(np.ravel(lim.status)[0]), "-", "status")

    sur = folder / "surrogate.json"
    # with [refine], surrogate.json is the refined surrogate and the paper's quadratic sits in
    # surrogate_quadratic.json: its fit statistics are the ones pinned
    quad = folder / "surrogate_quadratic.json"
    if quad.exists():
        import surrogate

        put_centre_limit(surrogate.load(sur), "refined_limit", "gp_limit")
        rounds = pd.read_csv(folder / "refine.csv")
        put("refine.max_rel_error", float(rounds["max_rel_error"].iloc[-1]), "-", "gp_limit")
        sur = quad
    if sur.exists():
        import surrogate

        doc = json.loads(sur.read_text())
        for k in ("r2", "adj_r2", "pred_r2"):
            put(f"fit.{k}", doc["statistics"][k], "-", "statistic")
        resp = doc["response"]["name"] if isinstance(doc["response"], dict) else analysis.get("response")
        put("fit.rmse", doc["statistics"]["rmse"], runits.get(resp, "-"), "statistic")
        for k in ("rmse", "max_abs_error"):
            if doc.get("validation"):
                put(f"validation.{k}", doc["validation"][k], runits.get(resp, "-"), "statistic")
        put_centre_limit(surrogate.load(sur), "nominal_limit", "limit")

    lc = folder / "limit_check.csv"
    if lc.exists():
        checks = pd.read_csv(lc)
        where = [f for f in factors if f in checks.columns]
        for _, row in checks.iterrows():
            key = f"limit_check[{_fmt_point(row, where)}]"
            for col in ("true_limit", "surrogate_limit"):
                put(f"{key}.{col}", row[col], units.get(analysis.get("solve"), "-"), "limit")
            for col in ("true_status", "surrogate_status"):
                put(f"{key}.{col}", str(row[col]), "-", "status")

    if analysis.get("traces") and len(factors) == 1:
        f = factors[0]
        for _, row in done.iterrows():
            for r in responses:
                put(f"run[{f}={row[f]:g}].{r}", row[r], runits[r], "simulated")
        best = done.loc[done[analysis.get("response", responses[0])].idxmin(), f]
        put(f"best_{f}", float(best), units[f], "level")

    tq = folder / "torques.csv"
    if tq.exists():
        t = pd.read_csv(tq)
        for i in range(1, 7):
            put(f"torques.peak_tau{i}", np.abs(t[f"tau{i}"]).max(), "N*m", "simulated")
            put(f"torques.peak_tau{i}_hobm", np.abs(t[f"tau{i}_hobm"]).max(), "N*m", "simulated")
    return out


def run_and_extract(path: Path, tmp: Path) -> dict[str, dict]:
    """Run study ``path`` to completion into ``tmp/<stem>`` and return its headline values."""
    from doe.pipeline import run_study

    out = tmp / path.stem
    run_study(path, out=out)
    return headlines(out)


def entry(values: dict[str, dict]) -> dict:
    """Values with their tolerances, as stored."""
    pinned = {}
    for key, v in sorted(values.items()):
        rtol, atol, _ = TOLERANCES[v["kind"]]
        pinned[key] = {"value": v["value"], "unit": v["unit"], "kind": v["kind"]}
        if rtol is not None:
            pinned[key].update(rtol=rtol, atol=atol)
    return pinned


def compare(name: str, pinned: dict, values: dict[str, dict], study_changed: bool) -> list[str]:
    """Every difference between a pinned study and fresh values, one readable line each."""
    lines = []
    for key in sorted(set(pinned) - set(values)):
        lines.append(f"{key}: pinned {pinned[key]['value']!r}, no longer produced")
    for key in sorted(set(values) - set(pinned)):
        lines.append(f"{key}: new value {values[key]['value']!r} {values[key]['unit']}, not pinned")
    for key in sorted(set(pinned) & set(values)):
        p, now = pinned[key], values[key]["value"]
        want = p["value"]
        if "rtol" not in p or want is None or now is None or isinstance(want, str):
            if now != want:
                lines.append(f"{key}: pinned {want!r}, now {now!r}")
            continue
        tol = p["atol"] + p["rtol"] * abs(want)
        if not abs(now - want) <= tol:
            rel = f", {100 * (now - want) / abs(want):+.4g} %" if want else ""
            lines.append(f"{key}: pinned {want:.10g} {p['unit']}, now {now:.10g} (moved {now - want:+.4g}"
                         f"{rel}; tolerance {tol:.3g} = atol {p['atol']:g} + rtol {p['rtol']:g} x |pinned|)")
    if lines:
        head = (f"{name}: {len(lines)} headline value(s) differ from {RECORD.relative_to(REPO)}"
                + (" (the study file changed since it was pinned)" if study_changed else "") + ":")
        lines = [head] + ["  " + ln for ln in lines] + [
            f"If the change is deliberate, re-pin with `{COMMAND} {name}` and let the diff be reviewed."]
    return lines


def load_record() -> dict:
    if RECORD.exists():
        return json.loads(RECORD.read_text())
    return {"studies": {}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("studies", nargs="*", help="study names to (re-)pin (default: every shipped study)")
    ap.add_argument("--check", action="store_true", help="compare with the record, write nothing")
    args = ap.parse_args(argv)
    paths = {p.stem: p for p in shipped_studies()}
    unknown = [s for s in args.studies if s not in paths]
    if unknown:
        print(f"pin_results: error: {unknown[0]!r} is not a shipped study; allowed: {', '.join(paths)}",
              file=sys.stderr)
        return 2
    names = args.studies or list(paths)
    record = load_record()
    if not args.studies:  # a full re-pin drops studies that are no longer shipped
        record["studies"] = {k: v for k, v in record["studies"].items() if k in paths}
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            values = run_and_extract(paths[name], Path(tmp))
            old = record["studies"].get(name)
            if args.check:
                if old is None:
                    problems.append(f"{name}: not pinned")
                else:
                    problems += compare(name, old["values"], values, old["study_sha256"] != study_sha256(paths[name]))
                continue
            record["studies"][name] = {"study": f"studies/{name}.toml", "study_sha256": study_sha256(paths[name]),
                                       "values": entry(values)}
            print(f"pinned {name}: {len(values)} values")
    if args.check:
        print("\n".join(problems) if problems else "every pinned value holds")
        return 1 if problems else 0
    record = {
        "about": ("Headline results of the shipped studies, checked by tests/pinned/test_shipped_results.py. "
                  f"Rewrite with `{COMMAND}` (or `{COMMAND} STUDY`) when a change is deliberate."),
        "tolerances": {k: {"rtol": v[0], "atol": v[1], "why": v[2]} for k, v in TOLERANCES.items()},
        "studies": dict(sorted(record["studies"].items())),
    }
    RECORD.parent.mkdir(parents=True, exist_ok=True)
    RECORD.write_text(json.dumps(record, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {RECORD.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    raise SystemExit(main())
