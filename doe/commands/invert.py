"""``doe limit|window|optimum SURROGATE.json --solve F --set G=v ...``: invert a saved surface.

One module serves three subcommands; ``add_parser`` receives the name.
"""

from __future__ import annotations

import argparse
import inspect
from pathlib import Path

from doe.cli_values import fmt, parse_number, parse_sets

_HELP = {
    "limit": "largest value of a factor whose predicted response stays at or below a target",
    "window": "interval(s) of a factor where the predicted response stays at or below a target",
    "optimum": "value of a factor that minimises the predicted response",
}


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(name, help=_HELP[name], description=_HELP[name].capitalize() +
                       ", within the factor's design range, from a saved surrogate (JSON).")
    p.add_argument("surrogate", type=Path, help="surrogate file written by doe fit --out or doe run")
    p.add_argument("--solve", default=None,
                   help="factor to solve for (default: the question stored in the surrogate)")
    if name != "optimum":
        p.add_argument("--target", default=None,
                       help="response threshold (default: the target stored in the surrogate)")
    if name == "limit":
        p.add_argument("--confidence", default=None,
                       help="use the upper one-sided prediction bound at this confidence, e.g. 0.95")
        p.add_argument("--side", choices=("upper", "lower"), default=None,
                       help="upper: the largest feasible value (an acceleration); lower: the smallest "
                            "(a factor the response falls with, e.g. a motion time); default: the side "
                            "stored in the surrogate, else upper")
    p.add_argument("--set", action="append", default=[], metavar="FACTOR=VALUE",
                   help="value of another factor; repeat for each")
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
    import surrogate
    from surrogate.errors import SurrogateError

    rs = surrogate.load(args.surrogate)
    fixed = parse_sets(args.set, numbers_only=True)
    q = rs.question
    if args.solve is None:
        args.solve = q.solve if q is not None else None
        if args.solve is None:
            raise SurrogateError(f"--solve FACTOR is needed: {args.surrogate} stores no solve factor; "
                                 f"factors are {rs.factors}")
    if args.solve not in rs.factors:
        raise SurrogateError(f"--solve {args.solve!r} is not a factor of {args.surrogate}; "
                             f"factors are {rs.factors}")
    for f in fixed:
        if f not in rs.factors:
            raise SurrogateError(f"--set {f!r} is not a factor of {args.surrogate}; factors are {rs.factors}")
    missing = [f for f in rs.factors if f != args.solve and f not in fixed]
    if missing:
        raise SurrogateError(f"missing --set {missing[0]}=VALUE (every factor but {args.solve!r} needs a value)")
    if args.inversion != "optimum" and args.target is None:
        if q is None or q.target is None:
            raise SurrogateError(f"--target VALUE is needed: {args.surrogate} stores no target")
        args.target = repr(q.target)
    if args.inversion == "limit" and args.side is None:
        args.side = (q.side if q is not None else None) or "upper"
    unit = rs.units.get(args.solve, "")
    runit = rs.response_unit
    where = fmt(fixed, "g")
    if args.inversion == "optimum":
        res = rs.optimum(args.solve, **_at(rs.optimum, fixed))
        print(f"optimum {args.solve} at {where}")
        print(f"value:     {fmt(res.value, '.10g')} {unit}".rstrip())
    else:
        target = parse_number(args.target, "--target")
        if args.inversion == "limit":
            conf = None if args.confidence is None else parse_number(args.confidence, "--confidence")
            res = rs.limit(args.solve, target, confidence=conf, side=args.side, **_at(rs.limit, fixed))
            how = "" if conf is None else f" (upper {fmt(conf, 'g')} prediction bound)"
            which = "" if args.side == "upper" else " (smallest feasible value)"
            print(f"{args.solve} limit{which} for {rs.response} <= {fmt(target, 'g')} {runit}{how} at {where}")
            print(f"value:     {fmt(res.value, '.10g')} {unit}".rstrip())
            if conf is not None:
                print(f"bound:     {fmt(res.bound, '.10g')} {runit}")
        else:
            res = rs.window(args.solve, target, **_at(rs.window, fixed))
            print(f"{args.solve} window for {rs.response} <= {fmt(target, 'g')} {runit} at {where}")
            ivs = " and ".join(fmt(iv, ".10g") for iv in res.intervals) or "none"
            print(f"intervals: {ivs} {unit}".rstrip())
    if hasattr(res, "predicted"):
        print(f"predicted: {fmt(res.predicted, '.10g')} {runit}")
    print(f"status:    {res.status}")
    print(f"reason:    {res.reason}")
    return 0
