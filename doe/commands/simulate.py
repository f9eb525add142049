"""``doe simulate STUDY.toml --set NAME=VALUE ...``: one point of a study, its peak efforts.

--set takes a factor name of the study (friction, mass, ...) or any model
parameter (link1_mass, dwell, start=[1.3,1.2,1.0]). The point is the study's
fixed parameters, the factors at their centre, then the --set values. A value
given as a list (mass=20,30,40) or a range (mass=20:40:3) simulates every point
of the grid and prints a table. --trace writes the sampled time history as CSV
and --export-mjcf the point's model as a self-contained MJCF file.
"""

from __future__ import annotations

import sys
from pathlib import Path

from doe.cli_values import fmt, grid_points, is_grid_value, parse_grid, parse_sets, to_json
from doe.errors import CapabilityError, ParameterError
from doe.folder.atomic import _same_file as check_same
from doe.folder.atomic import atomic_path, check_output_file, write_csv


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name,
        help="simulate one point of a study and print its peak efforts",
        description="Simulate one point of a study (or every point of a grid) and print its peak efforts. "
                    + " ".join(__doc__.split("\n\n")[1].split()),
    )
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument(
        "--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
        help="a factor or model parameter; repeatable (vectors as [x,y,z]; a list v1,v2,... or a "
             "range lo:hi:n for a table over the grid)",
    )
    p.add_argument("--json", action="store_true",
                   help="print the responses as JSON (a list over a grid) instead of text")
    p.add_argument("--trace", type=Path, metavar="CSV", help="write the time history here")
    p.add_argument("--export-mjcf", type=Path, metavar="XML", help="write this point's model here")
    p.add_argument("--force", action="store_true",
                   help="overwrite an existing --trace or --export-mjcf file (never the study file)")
    p.set_defaults(func=run)


def point_for(study, sets: dict[str, object]) -> dict[str, object]:
    """The study's fixed parameters, factors at their centre, overridden by ``sets``.

    Factor names are translated to the model parameters they set.
    """
    point: dict[str, object] = dict(study.fixed)
    by_name = {f.name: f for f in study.factors}
    for f in study.factors:
        point[f.parameter] = 0.5 * (f.low + f.high)
    given: dict[str, str] = {}
    for name, value in sets.items():
        param = by_name[name].parameter if name in by_name else name
        if param in given:  # a factor and the parameter it sets: which would win is a guess
            raise ParameterError(f"--set {given[param]} and --set {name} both set model parameter "
                                 f"{param!r}; give it once")
        given[param] = name
        point[param] = value
    return point


def run(args) -> int:
    from sim_backend.model import CAPABILITIES, Prepared
    from doe.study import load_study
    from sim_backend.registry import get_backend

    study = load_study(args.study)
    backend = get_backend(study.model)
    grid_items = [i for i in args.sets if is_grid_value(i.partition("=")[2])]
    sets = parse_sets([i for i in args.sets if i not in grid_items])
    grid, _ = parse_grid(grid_items)
    twice = [n for n in grid if n in sets]
    if twice:
        raise ParameterError(f"--set gives {twice[0]!r} twice")
    names = [*sets, *grid]
    unknown = [n for n in names if n not in backend.parameters and n not in {f.name for f in study.factors}]
    if unknown:
        allowed = sorted({f.name for f in study.factors} | set(backend.parameters))
        raise ParameterError(
            f"--set {unknown[0]}: not a factor of {args.study} nor a parameter of model "
            f"{study.model!r}; allowed: {', '.join(allowed)}"
        )
    if args.trace is not None and args.export_mjcf is not None and (
            args.trace == args.export_mjcf or check_same(args.trace, args.export_mjcf)):
        raise ParameterError(f"--trace and --export-mjcf are both {args.trace}; give two files")
    for opt, path in (("--trace", args.trace), ("--export-mjcf", args.export_mjcf)):
        if path is not None:
            check_output_file(path, opt, inputs=(args.study,), force=args.force)
        if path is not None and not path.resolve().parent.is_dir():
            raise ParameterError(f"{opt} {path}: folder {path.resolve().parent} does not exist")
        if path is not None and grid:
            raise ParameterError(f"{opt} writes one point's file: give every --set a single value")
    # what this command needs of the model, refused in one line before anything runs
    for capability, wanted in (("simulate", True), ("trace", args.trace is not None),
                               ("export_mjcf", args.export_mjcf is not None)):
        if wanted and not capability in backend.capabilities:
            raise CapabilityError(f"{args.study}: model {study.model!r} cannot "
                                  f"{CAPABILITIES[capability]}")
    if grid:
        return _run_grid(args, study, backend, sets, grid)
    point = point_for(study, sets)
    outcome = backend.simulate(point)
    if args.export_mjcf:
        with atomic_path(args.export_mjcf) as tmp:
            backend.export_mjcf(point, tmp)
    events = (backend.events(Prepared({}, {}, ""), point)
              if outcome.status == "done" and "events" in backend.capabilities else {})
    if args.json:
        print(to_json(_document(study, backend, sets, outcome, events)), end="")
        return 0 if outcome.status == "done" else 1
    if outcome.status != "done":
        print(f"doe simulate: run failed: {outcome.reason}", file=sys.stderr)
        return 1
    if args.trace:
        write_csv(outcome.extra["trace"], args.trace)
    from surrogate.units import display_unit as shown  # here: only text output needs it

    width = max(len(k) for k in outcome.responses)
    for name, value in outcome.responses.items():
        unit = shown(backend.responses.get(name, ""))
        print(f"{name:<{width}}  {fmt(value, '10.3f')} {unit}")
    for name, value in events.items():
        print(f"{name:<{width}}  {fmt(value, '10.3f')} s")
    return 0


def _document(study, backend, sets, outcome, events) -> dict:
    """One point's --json answer: what was set, the responses with their units, the events [s]."""
    return {"study": study.name, "model": study.model, "set": dict(sets), "status": outcome.status,
            "reason": outcome.reason, "responses": dict(outcome.responses),
            "units": {k: backend.responses.get(k, "") for k in outcome.responses},
            "events": dict(events)}


def _run_grid(args, study, backend, sets, grid) -> int:
    """Every point of the --set grid: a table of responses (--json: a list), exit 1 if any run failed."""
    import pandas as pd

    from sim_backend.model import Prepared

    docs, rows = [], []
    for values in grid_points(grid):
        given = {**sets, **values}
        point = point_for(study, given)
        outcome = backend.simulate(point)
        events = (backend.events(Prepared({}, {}, ""), point)
                  if outcome.status == "done" and "events" in backend.capabilities else {})
        docs.append(_document(study, backend, given, outcome, events))
        rows.append({**values, **outcome.responses, **events, "status": outcome.status})
    if args.json:
        print(to_json(docs), end="")
    else:
        from surrogate.units import display_unit as shown

        def u(name):
            unit = backend.responses.get(name) or ("s" if name not in grid else "")
            if name in grid:
                f = next((f for f in study.factors if f.name == name), None)
                unit = f.units if f is not None else getattr(backend.parameters.get(name), "unit", "")
            return f"{name} [{shown(unit)}]" if unit and unit != "-" else name

        frame = pd.DataFrame(rows)
        frame.columns = [c if c == "status" else u(c) for c in frame.columns]
        print(frame.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        for d in docs:
            if d["status"] != "done":
                print(f"doe simulate: run at {fmt(d['set'], 'g')} failed: {d['reason']}", file=sys.stderr)
    return 0 if all(d["status"] == "done" for d in docs) else 1
