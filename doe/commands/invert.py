"""``doe limit|window|optimum SURROGATE.json --solve F --set G=v ...``: invert a saved surface.

One module serves three subcommands; ``add_parser`` receives the name. A
``--set`` value may be a list ``v1,v2,...`` or a range ``lo:hi:n``: the command
then answers at every point of the grid they span, as a table (``--json``: a list).
"""

from __future__ import annotations

import argparse
import inspect
from pathlib import Path

from doe.cli_values import fmt, grid_points, parse_grid, parse_number, to_json

#: confidence levels --confidence takes, as [refine] confidence does: below 0.5 the "upper bound"
#: lies below the prediction, and 1 is no bound at all
CONFIDENCE_RANGE = (0.5, 1.0)
#: farthest a --set value may lie from its factor's design range, in half-ranges (coded units):
#: beyond it a quadratic's squares and a GP's distances leave the floats
MAX_CODED = 1e6

_HELP = {
    "limit": "limit of a factor (largest feasible value, or with --side lower the smallest) keeping "
             "the predicted response at or below a target",
    "window": "interval(s) of a factor where the predicted response stays at or below a target",
    "optimum": "value of a factor that minimises the predicted response",
}


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(name, help=_HELP[name], description=_HELP[name][:1].upper() + _HELP[name][1:] +
                       ", within the factor's design range, from a saved surrogate (JSON). Give a "
                       "--set value as a list v1,v2,... or a range lo:hi:n for a table over the grid.")
    p.add_argument("surrogate", type=Path,
                   help="surrogate file written by doe fit --out or doe run, or a doe run folder "
                        "(its surrogate.json: the refined surrogate when the study has [refine])")
    p.add_argument("--solve", default=None,
                   help="factor to solve for (default: the question stored in the surrogate)")
    if name != "optimum":
        p.add_argument("--target", default=None,
                       help="response threshold, e.g. 120 or -1e6 (default: the target stored in the surrogate)")
    if name == "limit":
        p.add_argument("--confidence", default=None,
                       help="use the upper one-sided prediction bound at this confidence, e.g. 0.95")
        p.add_argument("--side", choices=("upper", "lower"), default=None,
                       help="upper: the largest feasible value (an acceleration); lower: the smallest "
                            "(a factor the response falls with, e.g. a motion time); default: the side "
                            "stored in the surrogate, else upper")
    p.add_argument("--set", action="append", default=[], metavar="FACTOR=VALUE",
                   help="value of another factor, e.g. mass=30; a list mass=20,30,40 or a range "
                        "mass=20:40:5 gives a table over the grid; repeat for each factor")
    p.add_argument("--json", action="store_true",
                   help="print the answer as JSON (a list of answers over a grid) instead of text")
    p.add_argument("--digits", type=int, default=4, metavar="N",
                   help="significant digits of the printed numbers (default 4; --json prints every digit)")
    p.set_defaults(func=run, inversion=name)


def _at(method, fixed: dict) -> dict:
    """The fixed factor values as keyword arguments of ``method``: ``at={...}`` where the surrogate takes it.

    A factor may be called like one of the method's own arguments (``name``,
    ``target``); ``at=`` keeps them apart. A surrogate without ``at=`` gets
    ``**fixed``, and a clash is refused in one line instead of a TypeError.
    """
    from surrogate.errors import SurrogateError  # here: importing surrogate costs start-up

    params = inspect.signature(method).parameters
    if "at" in params:
        return {"at": dict(fixed)}
    clash = [f for f in fixed if f in params]
    if clash:
        raise SurrogateError(f"--set {clash[0]}: a factor named like an argument of {method.__name__}() "
                             "cannot be passed to this surrogate")
    return dict(fixed)


def run(args: argparse.Namespace) -> int:
    import numpy as np  # here: importing numpy costs every doe command's start-up

    import surrogate
    from surrogate.errors import SurrogateError

    path = args.surrogate
    if path.is_dir() and (path / "surrogate.json").is_file():
        path = path / "surrogate.json"
    rs = surrogate.load(path)
    values, is_grid = parse_grid(args.set)
    q = rs.question
    _check_question(args, rs, values, q)
    target, conf = _target_and_confidence(args, q)

    points = grid_points(values)
    fixed = {f: np.array([p[f] for p in points]) for f in values} if is_grid else \
        {f: v[0] for f, v in values.items()}
    if args.inversion == "optimum":
        res = rs.optimum(args.solve, **_at(rs.optimum, fixed))
    elif args.inversion == "limit":
        res = rs.limit(args.solve, target, confidence=conf, side=args.side, **_at(rs.limit, fixed))
    else:
        res = rs.window(args.solve, target, **_at(rs.window, fixed))
    if not 1 <= args.digits <= 17:
        raise SurrogateError(f"--digits {args.digits}: expected 1 to 17 significant digits")
    trust, note = _verification(args, rs, res)
    answers = [_answer(args, rs, res, points[i], i if is_grid else None, target, conf)
               for i in range(len(points) if is_grid else 1)]
    for a in answers:
        a["verification"] = {"status": trust, "note": note, "record": rs.verification}
    if trust != "verified":
        import sys

        print(f"warning: {args.surrogate}: {args.inversion} {note}", file=sys.stderr)
    if args.json:
        print(to_json(answers if is_grid else answers[0]), end="")
    elif is_grid:
        _print_table(args, rs, answers, target, conf)
    else:
        _print_one(args, rs, answers[0], target, conf)
    return 0


def _check_question(args, rs, values: dict, q) -> None:
    """The factor solved for (``--solve``, else the surrogate's own) and the ``--set`` values, checked.

    Every other factor needs a value, none far outside the design range the
    surrogate was fitted on. ``args.solve`` is filled in.
    """
    from surrogate.errors import SurrogateError

    if args.solve is None:
        # a window or an optimum is sought over the tuned factor (a friction), a limit over solve
        tuned = q.tune if q is not None and args.inversion in ("window", "optimum") else None
        args.solve = tuned or (q.solve if q is not None else None)
        if args.solve is None:
            raise SurrogateError(f"--solve FACTOR is needed: {args.surrogate} stores no solve factor; "
                                 f"factors are {rs.factors}")
    if args.solve not in rs.factors:
        raise SurrogateError(f"--solve {args.solve!r} is not a factor of {args.surrogate}; "
                             f"factors are {rs.factors}")
    for f in values:
        if f not in rs.factors:
            raise SurrogateError(f"--set {f!r} is not a factor of {args.surrogate}; factors are {rs.factors}")
        if f == args.solve:
            raise SurrogateError(f"--set {f!r}: {f!r} is the factor solved for; give the other factors")
    for f, vs in values.items():
        lo, hi = rs.coding[f]
        half = (hi - lo) / 2
        far = next((v for v in vs if not abs(v - (lo + hi) / 2) <= MAX_CODED * half), None)
        if far is not None:
            raise SurrogateError(f"--set {f}={far:g}: more than {MAX_CODED:g} half-ranges from the design range "
                                 f"[{lo:g}, {hi:g}] {args.surrogate} was fitted on; give a value near it")
    missing = [f for f in rs.factors if f != args.solve and f not in values]
    if missing:
        raise SurrogateError(f"missing --set {missing[0]}=VALUE (every factor but {args.solve!r} needs a value)")


def _target_and_confidence(args, q) -> tuple:
    """``(target, confidence)`` of the question: ``--target`` or the surrogate's own; for a limit,
    ``--confidence`` (``args.side`` is filled in)."""
    from surrogate.errors import SurrogateError

    target = conf = None
    if args.inversion != "optimum":
        if args.target is None:
            if q is None or q.target is None:
                raise SurrogateError(f"--target VALUE is needed: {args.surrogate} stores no target")
            target = float(q.target)
        else:
            target = parse_number(args.target, "--target")
    if args.inversion == "limit":
        if args.side is None:
            args.side = (q.side if q is not None else None) or "upper"
        conf = None if args.confidence is None else parse_number(args.confidence, "--confidence")
        if conf is not None and not CONFIDENCE_RANGE[0] < conf < CONFIDENCE_RANGE[1]:
            raise SurrogateError(f"--confidence {args.confidence}: expected a level in "
                                 f"({CONFIDENCE_RANGE[0]:g}, {CONFIDENCE_RANGE[1]:g}), e.g. 0.95")
    return target, conf


def _verification(args, rs, res) -> tuple[str, str]:
    """The answer's verification status and its one-line note."""
    if args.inversion == "limit":
        return res.verification, res.verification_note
    from surrogate.verification import statement

    limit = statement(rs.verification).split(":", 1)[0]
    return "unverified", (f"unverified: the simulator checks this surrogate's limit (it is {limit}), "
                          f"not its {args.inversion}")


def _pick(v, i):
    """Element ``i`` of a result field over the grid (the field itself for one point)."""
    import numpy as np  # here: importing numpy costs every doe command's start-up

    if i is None:
        return v
    a = np.asarray(v)
    return a.reshape(-1)[i] if a.ndim <= 1 else a.reshape(-1, *a.shape[-2:])[i]


def _answer(args, rs, res, point, i, target, conf) -> dict:
    """One answer as plain data (the --json document; the text output prints it)."""
    import numpy as np  # here: importing numpy costs every doe command's start-up

    out = {"command": args.inversion, "solve": args.solve, "unit": rs.units.get(args.solve, ""),
           "response": rs.response, "response_unit": rs.response_unit, "at": dict(point)}
    if target is not None:
        out["target"] = target
    if args.inversion == "limit":
        out.update(side=args.side, confidence=conf)
    if args.inversion == "window":
        iv = _pick(res.intervals, i)
        out["intervals"] = [[float(a), float(b)] for a, b in np.asarray(iv, float).reshape(-1, 2)
                            if np.isfinite(a)]
    else:
        out["value"] = float(_pick(res.value, i))
        out["predicted"] = float(_pick(res.predicted, i))
    if args.inversion == "limit" and conf is not None:
        out["bound"] = float(_pick(res.bound, i))
    if args.inversion == "limit":
        safe = float(_pick(res.safe, i))
        out["safe"] = safe if safe == safe else None
    out["status"] = str(_pick(res.status, i))
    out["reason"] = str(_pick(res.reason, i))
    return out


def _num(v, digits: int, unit: str = "", none: str = "none") -> str:
    """A number with ``digits`` significant digits and its unit; ``none`` for a missing value."""
    if v is None or v != v:
        return none
    return f"{fmt(v, f'.{digits}g')} {unit}".rstrip()


def _print_one(args, rs, a, target, conf) -> None:
    from surrogate.units import display_unit as shown

    d = args.digits
    unit, runit = shown(a["unit"]), shown(a["response_unit"])
    where = ", ".join(f"{k} = {fmt(v, 'g')} {shown(rs.units.get(k, ''))}".rstrip() for k, v in a["at"].items())
    if args.inversion == "optimum":
        print(f"optimum {args.solve} at {where}")
        print(f"value:     {_num(a['value'], d, unit)}")
    elif args.inversion == "limit":
        how = "" if conf is None else f" (upper {fmt(conf, 'g')} prediction bound)"
        which = "" if args.side == "upper" else " (smallest feasible value)"
        print(f"{args.solve} limit{which} for {rs.response} <= {fmt(target, 'g')} {runit}{how} at {where}")
        print(f"value:     {_num(a['value'], d, unit, 'none (no value of the range is feasible)')}")
        if a.get("safe") is not None:
            print(f"safe:      {_num(a['safe'], d, unit)}")
        if conf is not None:
            print(f"bound:     {_num(a['bound'], d, runit)}")
    else:
        print(f"{args.solve} window for {rs.response} <= {fmt(target, 'g')} {runit} at {where}")
        ivs = " and ".join(fmt(iv, f".{d}g") for iv in a["intervals"]) or "none"
        print(f"intervals: {ivs} {unit if a['intervals'] else ''}".rstrip())
    if "predicted" in a:
        print(f"predicted: {_num(a['predicted'], d, runit)}")
    print(f"status:    {a['status']}")
    print(f"reason:    {a['reason']}")
    print(f"check:     {a['verification']['note']}")


def _print_table(args, rs, answers, target, conf) -> None:
    import pandas as pd

    from surrogate.units import display_unit as shown

    d = args.digits
    unit, runit = answers[0]["unit"], answers[0]["response_unit"]

    def u(x):
        return f" [{shown(x)}]" if x and x != "-" else ""

    rows = []
    for a in answers:
        row = {f"{k}{u(rs.units.get(k, ''))}": v for k, v in a["at"].items()}
        if args.inversion == "window":
            row[f"{args.solve} window{u(unit)}"] = " and ".join(fmt(iv, f".{d}g") for iv in a["intervals"]) or "none"
        else:
            row[f"{args.solve}{' limit' if args.inversion == 'limit' else ''}{u(unit)}"] = _num(a["value"], d)
            if a.get("safe") is not None:
                row[f"safe{u(unit)}"] = _num(a["safe"], d)
            row[f"predicted{u(runit)}"] = _num(a["predicted"], d)
        if "bound" in a:
            row[f"bound{u(runit)}"] = _num(a["bound"], d)
        row["status"] = a["status"]
        rows.append(row)
    if args.inversion == "optimum":
        print(f"optimum {args.solve} over a grid of {len(rows)} points")
    else:
        what = "limit" if args.inversion == "limit" else "window"
        how = "" if conf is None else f" (upper {fmt(conf, 'g')} prediction bound)"
        side = " (smallest feasible value)" if args.inversion == "limit" and args.side == "lower" else ""
        print(f"{args.solve} {what}{side} for {rs.response} <= {fmt(target, 'g')} {shown(runit)}{how} "
              f"over a grid of {len(rows)} points")
    print(pd.DataFrame(rows).to_string(index=False))
    print(f"check: {answers[0]['verification']['note']}")
