"""``doe augment DIR --add axial|foldover|center[:N]|lhs:N``: add design runs to a finished folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from doe.cli_values import fmt


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name, help="add runs to a finished study folder (axial, foldover, centre, LHS), simulate only them",
        description="Augment the design of a folder written by `doe run`: the new runs (numbered on "
                    "from the last) are simulated into the same store, design.csv and results.csv "
                    "gain them (column 'augment' names what added each run), the surrogate is "
                    "fitted again on every run and the report rebuilt. Rules: axial (the 2k axial "
                    "points of a two-level factorial, making it a CCD), foldover (pyDOE3's fold of "
                    "the two-level runs), center[:N] or centre[:N] (N centre points, default 1), lhs:N (a seeded "
                    "Latin hypercube of N runs). See docs/augment.md.")
    p.add_argument("folder", metavar="DIR", type=Path, help="results folder written by `doe run`")
    p.add_argument("--add", required=True, metavar="RULE",
                   help="axial | foldover | center[:N] (or centre[:N]) | lhs:N")
    p.add_argument("--alpha", default=None,
                   help="axial distance of --add axial: rotatable (default), faced or a number > 0")
    p.add_argument("--study", type=Path, default=None,
                   help="the study file (default: the one DIR/study.json names)")
    p.add_argument("--model", default=None, choices=("quadratic", "first-order", "interaction"),
                   help="model order fitted to the augmented design (default: the folder's [analysis] model)")
    p.add_argument("--workers", type=int, default=None, help="simulation threads")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from doe.augment import augment_folder
    from doe.errors import HobmError

    if args.workers is not None and args.workers < 1:
        raise HobmError(f"--workers must be >= 1, found {args.workers}")
    import sys
    import warnings

    from doe.augment import AugmentWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AugmentWarning)
        s = augment_folder(args.folder, args.add, alpha=args.alpha, study=args.study,
                           model=args.model, workers=args.workers)
    for w in caught:
        if issubclass(w.category, AugmentWarning):
            print(f"warning: {w.message}", file=sys.stderr)  # one line: "<file>: what and what to add"
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    rec = s.clock.counts if s.clock is not None else {}
    t = s.timings
    print(f"{s.out}: {s.runs_total} design runs after --add {args.add}, {s.runs_simulated} simulated now, "
          f"{len(s.runs_failed)} failed; {fmt(t['total'], '.1f')} s on {rec.get('workers', '?')} worker(s)")
    for note in t["notes"]:
        print(f"  note: {note}")
    return 0
