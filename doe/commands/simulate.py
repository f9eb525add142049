"""``doe simulate STUDY.toml --set NAME=VALUE ...``: one point of a study, its peak efforts.

``--set`` takes a factor name of the study (``friction``, ``mass``, ...) or any
model parameter (``link1_mass``, ``dwell``, ``start=[1.3, 1.2, 1.0]``). The
point is the study's fixed parameters, the factors at their centre, then the
``--set`` values. ``--trace`` writes the sampled time history as CSV and
``--export-mjcf`` the point's model as a self-contained MJCF file.
"""

from __future__ import annotations

import sys
from pathlib import Path

from doe.cli_values import fmt, parse_sets
from doe.errors import CapabilityError, ParameterError
from doe.outputs import atomic_path, write_csv
from sim_backend.model import CAPABILITIES, Prepared, has_capability


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name,
        help="simulate one point of a study and print its peak efforts",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument(
        "--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
        help="a factor or model parameter; repeatable (vectors as [x, y, z])",
    )
    p.add_argument("--trace", type=Path, metavar="CSV", help="write the time history here")
    p.add_argument("--export-mjcf", type=Path, metavar="XML", help="write this point's model here")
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
    from doe.study import load_study
    from sim_backend.registry import get_backend

    study = load_study(args.study)
    backend = get_backend(study.model)
    sets = parse_sets(args.sets)
    unknown = [n for n in sets if n not in backend.parameters and n not in {f.name for f in study.factors}]
    if unknown:
        allowed = sorted({f.name for f in study.factors} | set(backend.parameters))
        raise ParameterError(
            f"--set {unknown[0]}: not a factor of {args.study} nor a parameter of model "
            f"{study.model!r}; allowed: {', '.join(allowed)}"
        )
    for opt, path in (("--trace", args.trace), ("--export-mjcf", args.export_mjcf)):
        if path is not None and not path.resolve().parent.is_dir():
            raise ParameterError(f"{opt} {path}: folder {path.resolve().parent} does not exist")
    # what this command needs of the model, refused in one line before anything runs
    for capability, wanted in (("simulate", True), ("trace", args.trace is not None),
                               ("export_mjcf", args.export_mjcf is not None)):
        if wanted and not has_capability(backend, capability):
            raise CapabilityError(f"{args.study}: model {study.model!r} cannot "
                                  f"{CAPABILITIES[capability]}")
    point = point_for(study, sets)
    outcome = backend.simulate(point)
    if args.export_mjcf:
        with atomic_path(args.export_mjcf) as tmp:
            backend.export_mjcf(point, tmp)
    if outcome.status != "done":
        print(f"doe simulate: run failed: {outcome.reason}", file=sys.stderr)
        return 1
    if args.trace:
        write_csv(outcome.extra["trace"], args.trace)
    width = max(len(k) for k in outcome.responses)
    for name, value in outcome.responses.items():
        unit = backend.responses.get(name, "")
        print(f"{name:<{width}}  {fmt(value, '10.3f')} {unit}")
    if has_capability(backend, "events"):
        for name, value in backend.events(Prepared({}, {}, ""), point).items():
            print(f"{name:<{width}}  {fmt(value, '10.3f')} s")
    return 0
