"""``doe fit TABLE.csv --factors a,b,c --response y``: fit and print a response surface."""

from __future__ import annotations

import argparse
from pathlib import Path

from doe.folder.atomic import atomic_path, check_output_file


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name, help="fit a surrogate (quadratic response surface or GP) to a results table and print its summary",
        description="Fit the full second-order model by least squares (statsmodels) in coded "
                    "units and print coefficients, ANOVA, R², lack of fit, canonical analysis and "
                    "the adequacy verdict, or (--kind gp) a Gaussian process. Rows whose response "
                    "is missing (failed runs) are dropped.")
    p.add_argument("table", type=Path, help="results table (CSV) with one row per run")
    p.add_argument("--factors", required=True, help="comma-separated factor columns, e.g. friction,mass")
    p.add_argument("--response", required=True, help="response column, e.g. peak_effort")
    p.add_argument("--coding", default=None,
                   help="factor ranges mapped to coded -1/+1, e.g. friction=0:10,mass=10:50 "
                        "(default: each factor's min and max in the table)")
    p.add_argument("--kind", default="quadratic",
                   help="surrogate kind: quadratic (default, the paper's), gp (Gaussian process) or "
                        "maximum (the largest of surrogates of --components)")
    p.add_argument("--components", default=None,
                   help="--kind maximum: comma-separated component columns whose maximum the response is, "
                        "e.g. peak_effort_accelerating,peak_effort_braking,peak_effort_after_stop")
    p.add_argument("--component-kind", default="gp",
                   help="--kind maximum: the kind fitted to each component (default gp)")
    p.add_argument("--transform", choices=("log", "boxcox"), default=None,
                   help="response transform (quadratic only)")
    p.add_argument("--reduce", action="store_true",
                   help="hierarchical backward elimination of terms with p > --alpha")
    p.add_argument("--alpha", type=float, default=0.05, help="significance level (default 0.05)")
    p.add_argument("--model", choices=("quadratic", "first-order", "interaction"), default="quadratic",
                   help="quadratic kind's model order: quadratic (SO, default), first-order (FO) or "
                        "interaction (FO + TWI)")
    p.add_argument("--block", default=None, metavar="COLUMN",
                   help="column of block labels: a categorical fixed effect (no squares or interactions)")
    p.add_argument("--units", default=None,
                   help="factor units, e.g. friction=N*m,mass=kg (default: from the study.json beside "
                        "the table, a doe run folder's, else none); the response may be listed too")
    p.add_argument("--response-unit", default=None,
                   help="unit of the response (default: from a '[unit]' at the end of its column name, "
                        "else none)")
    p.add_argument("--keep-replicates", action="store_true",
                   help="count every run, identical ones too (the default, as R rsm; kept for scripts "
                        "that ask for it)")
    p.add_argument("--collapse-replicates", action="store_true",
                   help="count identical runs (same factors, block and response) once: for a table "
                        "from a deterministic simulation (docs/surrogate.md)")
    p.add_argument("--target", type=_number, default=None,
                   help="the question's response threshold, stored for doe limit/window (e.g. 120)")
    p.add_argument("--side", choices=("upper", "lower"), default=None, help="the question's side, stored")
    p.add_argument("--solve", default=None, help="the question's solve factor, stored")
    p.add_argument("--out", type=Path, default=None, help="write the surrogate JSON here")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file (never the table)")
    p.add_argument("--json", action="store_true",
                   help="print the surrogate as JSON (the document --out writes, docs/surrogate.md) "
                        "instead of the text summary; notes go to stderr")
    p.set_defaults(func=run)


def _number(text: str) -> float:
    from doe.cli_values import ArgumentError, parse_number

    try:
        return parse_number(text, "--target")
    except ArgumentError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def parse_coding(text: str | None) -> dict[str, tuple[float, float]] | None:
    """``"a=0:10,b=1.5:3"`` -> ``{"a": (0.0, 10.0), "b": (1.5, 3.0)}`` (None stays None)."""
    from surrogate._data import parse_coding as parse  # here: importing surrogate costs start-up

    return None if text is None else parse(text, "--coding")


def parse_units(text: str | None, names: list[str]) -> dict[str, str]:
    """``"friction=N*m,mass=kg"`` -> ``{"friction": "N*m", "mass": "kg"}``; ``names`` those allowed."""
    from surrogate.errors import SurrogateError

    if text is None:
        return {}
    out: dict[str, str] = {}
    for item in text.split(","):
        name, sep, unit = (part.strip() for part in item.partition("="))
        if not (sep and name and unit):
            raise SurrogateError(f"--units item {item!r} must look like name=unit, e.g. friction=N*m")
        if name not in names:
            raise SurrogateError(f"--units names {name!r}, which is not a factor or the response; "
                                 f"allowed: {', '.join(names)}")
        if name in out:
            raise SurrogateError(f"--units gives {name!r} twice")
        out[name] = unit
    return out


def study_units(table: Path, factors: list[str]) -> tuple[dict[str, str], Path | None]:
    """The units of ``factors`` in the ``study.json`` beside ``table`` (a doe run folder's), and its path.

    ``({}, None)`` when there is none; a study.json that cannot be read is a one-line error.
    """
    import json

    from surrogate.errors import SurrogateError

    path = table.parent / "study.json"
    if not path.is_file():
        return {}, None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        entries = doc["study"]["factors"]
        units = {str(e["name"]): str(e.get("units") or "") for e in entries}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise SurrogateError(f"{path}: cannot read the factor units (study.factors[].units): {exc!r}; "
                             "give them with --units") from None
    return {f: units[f] for f in factors if units.get(f)}, path


#: most rows ``doe fit`` fits to, as [execution] max_runs' default bounds a design: a quadratic's
#: statistics (leverages, influence) on a million rows take minutes and over a gigabyte
MAX_FIT_ROWS = 100_000


def _count_lines(path) -> int:
    """Lines of ``path`` (0 when it cannot be read: reading it reports why), without parsing it."""
    n = 0
    try:
        with open(path, "rb") as fh:
            while chunk := fh.read(1 << 20):
                n += chunk.count(b"\n")
                if n > MAX_FIT_ROWS + 1:
                    break
    except OSError:
        return 0
    return n


def _check_rows(path, n: int) -> None:
    from surrogate._schema import MAX_GP_POINTS
    from surrogate.errors import SurrogateError

    if n > MAX_FIT_ROWS:
        raise SurrogateError(f"{path}: more than {MAX_FIT_ROWS:,} rows; doe fit fits at most {MAX_FIT_ROWS:,} "
                             f"(a Gaussian process at most {MAX_GP_POINTS:,}): fit a sample of the rows")


def run(args: argparse.Namespace) -> int:
    import pandas as pd

    import surrogate
    from surrogate.errors import SurrogateError

    if args.out is not None:
        # before reading anything: the table is the one file --out may never be
        check_output_file(args.out, "--out", inputs=(args.table,), force=args.force)

    _check_rows(args.table, _count_lines(args.table) - 1)
    try:
        table = pd.read_csv(args.table)
    except FileNotFoundError:
        raise SurrogateError(f"{args.table}: table not found") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise SurrogateError(f"{args.table}: cannot read the table as CSV: {exc}") from None
    _check_rows(args.table, len(table))
    factors = [f.strip() for f in args.factors.split(",") if f.strip()]
    notes = []
    if "status" in table.columns:
        bad = table["status"].astype(str) != "done"
        if bad.any():
            notes.append(f"note: {int(bad.sum())} rows with status != 'done' dropped")
            table = table[~bad]
    if args.response in table.columns:
        missing = pd.to_numeric(table[args.response], errors="coerce").isna()
        if missing.any():
            notes.append(f"note: {int(missing.sum())} rows with no {args.response} (NaN) dropped")
    if args.keep_replicates and args.collapse_replicates:
        raise SurrogateError("--keep-replicates and --collapse-replicates contradict each other; give one")
    options = {}
    if args.kind == "quadratic" or args.transform or args.reduce:
        # only the quadratic has these options; asking another kind for them is an error
        options = {"transform": args.transform, "reduce": args.reduce, "alpha": args.alpha,
                   **({"model": args.model} if args.model != "quadratic" else {}),
                   **({"block": args.block} if args.block is not None else {}),
                   **({"collapse_replicates": True} if args.collapse_replicates else {})}
    if args.kind == "maximum":
        if not args.components:
            raise SurrogateError("--kind maximum needs --components (the columns whose maximum "
                                 f"{args.response!r} is)")
        options = {"components": [c.strip() for c in args.components.split(",") if c.strip()],
                   "component_kind": args.component_kind}
    elif args.components:
        raise SurrogateError(f"--components is for --kind maximum, not --kind {args.kind}")
    units = parse_units(args.units, factors + [args.response])
    from_study, study_json = study_units(args.table, factors)
    taken = [f for f in from_study if f not in units]
    if taken:
        notes.append(f"note: units of {', '.join(taken)} from {study_json}")
    units = {**{f: from_study[f] for f in taken}, **units}
    rs = surrogate.fit(table, factors, args.response, kind=args.kind, coding=parse_coding(args.coding),
                       units=units, response_unit=args.response_unit, target=args.target, side=args.side,
                       solve=args.solve, **options)

    if args.out is not None:
        with atomic_path(args.out) as tmp:
            rs.save(tmp)
    if args.json:
        import sys

        for n in notes:
            print(n, file=sys.stderr)
        print(rs.to_json(), end="")
        return 0
    for n in notes:
        print(n)
    print(rs.summary(), end="")
    if args.out is not None:
        print(f"wrote {args.out}")
    return 0
