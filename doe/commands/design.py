"""``doe design STUDY.toml [--out DIR]``: write and print the design, run nothing."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(name, help="write the study's design (design.csv) and print it",
                       description="Validate a study, make its design and write DIR/design.csv "
                                   "(run_id, natural factors, <factor>_coded). Runs nothing.")
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: the study's [study] output)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from doe.runner import prepare_design

    plan = prepare_design(args.study)
    out = args.out if args.out is not None else plan.study.output
    from doe.store import FolderLock

    with FolderLock(out, create=False):  # a live doe run in that folder is left alone
        path = plan.write_design(out)
    print(plan.table.to_string(index=False))
    print(f"wrote {path} ({len(plan.table)} runs)")
    return 0
