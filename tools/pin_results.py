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


def study_model(path: Path) -> str | None:
    """The model a study file names ([study] model)."""
    import tomllib

    return tomllib.loads(path.read_text()).get("study", {}).get("model")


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


#: the tests that hold each model's simulation to outside truths: a moved simulated value
#: should have failed one of them first
PHYSICS_TESTS = {
    "cable_lift_hobm": ("tests/sim/test_cable_lift_responses.py", "tests/sim/test_cable_lift.py",
                        "tests/sim/test_physics_properties.py", "tests/sim/test_trajectory.py"),
    "coupled_lwr": ("tests/coupled/test_coupled.py", "tests/coupled/test_coupled_model.py"),
    "cable_lift_lwr": ("tests/lwr_cable/test_torques.py", "tests/lwr_cable/test_forward.py",
                       "tests/sim/test_cable_lift_responses.py"),
}
#: layer of the pipeline -> (what it means, the tests that should have caught a change there),
#: in pipeline order: a change upstream moves everything after it
LAYERS = {
    "design": ("the design (its runs) changed", ("tests/doe/test_design.py",)),
    "simulation": ("the simulation changed", ()),  # the model's PHYSICS_TESTS
    "simulator limit": ("the simulator's own limit (root finding on the model) changed",
                        ("tests/refine/test_true_limit.py",)),
    "statistics": ("the quadratic's fit statistics changed",
                   ("tests/surrogate/test_surrogate_textbook.py", "tests/surrogate/test_coefficient_intervals.py",
                    "tests/surrogate/test_surrogate_rsm_orders_blocks.py",
                    "tests/surrogate/test_validation_adequacy.py")),
    "inversion": ("the surrogate's limit changed",
                  ("tests/surrogate/test_surrogate_inversion.py", "tests/surrogate/test_conservative_lower.py",
                   "tests/surrogate/test_surrogate_kinds.py")),
    "refinement": ("the refined surrogate changed",
                   ("tests/refine/test_refine.py", "tests/surrogate/test_gp_closed_form.py",
                    "tests/surrogate/test_maximum_kind.py")),
}


def layer_of(key: str) -> str:
    """The pipeline layer a pinned value comes out of (a key of :data:`LAYERS`)."""
    if key == "design_runs_done":
        return "design"
    if key.startswith(("results.", "run[", "torques.", "best_")):
        return "simulation"
    if key.startswith("limit_check[") and ".true_" in key:
        return "simulator limit"
    if key.startswith(("fit.", "validation.")):
        return "statistics"
    if key.startswith(("refined_limit", "refine.")):
        return "refinement"
    return "inversion"  # nominal_limit[...] and limit_check[...].surrogate_*


def describe(key: str, n_runs=None) -> str:
    """Which response and which runs a pinned value is made of, in words."""
    runs = f"the {n_runs} design runs" if n_runs else "the design runs"
    for agg, word in (("results.mean(", "the mean"), ("results.max(", "the largest value")):
        if key.startswith(agg):
            return f"response {key[len(agg):-1]}: {word} over {runs}"
    if key.startswith("run["):
        point, _, response = key[4:].partition("].")
        return f"response {response} of the run at {point}"
    if key.startswith("torques."):
        return f"{key[len('torques.'):]}: the nominal run's peak joint torque"
    if key.startswith("limit_check["):
        point, _, what = key[len("limit_check["):].partition("].")
        who = "the simulator's" if what.startswith("true_") else "the surrogate's"
        return f"{who} limit at {point} ({what})"
    if key.startswith(("nominal_limit[", "refined_limit[")):
        point = key[key.index("[") + 1:key.index("]")]
        return f"the {'refined' if key.startswith('refined') else 'quadratic'} surrogate's limit at {point}"
    return ""


def compare(name: str, pinned: dict, values: dict[str, dict], study_changed: bool,
            model: str | None = None) -> list[str]:
    """Every difference between a pinned study and fresh values, one readable line each.

    Each line names the value, the response and the runs it is made of, its pinned and new
    value and by how much it moved; then, layer by layer in pipeline order (design,
    simulation, the simulator's limit, statistics, inversion, refinement), what moved and
    the tests that hold that layer to outside truths and should have failed first
    (``model`` picks the physics tests).
    """
    lines = []
    moved: dict[str, list[tuple[str, float]]] = {}
    n_runs = (values.get("design_runs_done") or {}).get("value")

    def note(key, rel):
        moved.setdefault(layer_of(key), []).append((key, rel))

    for key in sorted(set(pinned) - set(values)):
        lines.append(f"{key}: pinned {pinned[key]['value']!r}, no longer produced")
        note(key, math.nan)
    for key in sorted(set(values) - set(pinned)):
        lines.append(f"{key}: new value {values[key]['value']!r} {values[key]['unit']}, not pinned")
    for key in sorted(set(pinned) & set(values)):
        p, now = pinned[key], values[key]["value"]
        want = p["value"]
        what = describe(key, n_runs)
        if "rtol" not in p or want is None or now is None or isinstance(want, str):
            if now != want:
                lines.append(f"{key}: pinned {want!r}, now {now!r}" + (f" [{what}]" if what else ""))
                note(key, math.nan)
            continue
        tol = p["atol"] + p["rtol"] * abs(want)
        if not abs(now - want) <= tol:
            rel = f", {100 * (now - want) / abs(want):+.4g} %" if want else ""
            lines.append(f"{key}: pinned {want:.10g} {p['unit']}, now {now:.10g} (moved {now - want:+.4g}"
                         f"{rel}; tolerance {tol:.3g} = atol {p['atol']:g} + rtol {p['rtol']:g} x |pinned|)"
                         + (f" [{what}]" if what else ""))
            note(key, (now - want) / abs(want) if want else math.nan)
    if lines:
        head = (f"{name}: {len(lines)} headline value(s) differ from {RECORD.relative_to(REPO)}"
                + (" (the study file changed since it was pinned)" if study_changed else "") + ":")
        lines = [head] + ["  " + ln for ln in lines] + _where_to_look(moved, model)
        if moved and not study_changed:
            lines.append("If none of those tests fails, the change is a blind spot: add the test that "
                         "catches it before re-pinning.")
        lines.append(f"If the change is deliberate, re-pin with `{COMMAND} {name}` and let the diff be reviewed.")
    return lines


def _where_to_look(moved: dict[str, list[tuple[str, float]]], model: str | None) -> list[str]:
    """Per moved layer, in pipeline order: how many values, the largest change, the tests to look at."""
    out = []
    first = next((layer for layer in LAYERS if layer in moved), None)
    for layer, (meaning, tests) in LAYERS.items():
        if layer not in moved:
            continue
        items = moved[layer]
        finite = [(k, r) for k, r in items if math.isfinite(r)]
        size = ""
        if finite:
            k, r = max(finite, key=lambda kr: abs(kr[1]))
            size = f", largest {100 * r:+.3g} % ({k})"
        if layer == "simulation":
            tests = PHYSICS_TESTS.get(model, ("tests/sim/",))
        downstream = "" if layer == first else f" (downstream of {first}: it may only follow it)"
        out.append(f"  {meaning}: {len(items)} value(s){size}{downstream}; the tests that should have "
                   f"caught it: {', '.join(tests)}")
    return out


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
                    problems += compare(name, old["values"], values, old["study_sha256"] != study_sha256(paths[name]),
                                        model=study_model(paths[name]))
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
