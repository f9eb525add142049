"""``doe design STUDY.toml [--out DIR]``: write and print the design, run nothing."""

from __future__ import annotations

import argparse
from pathlib import Path

#: a design of up to this many runs is printed whole
PRINT_ALL = 200
#: rows printed of a larger design: its first and last runs, half each
PRINT_ENDS = 20


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(name, help="write the study's design (design.csv) and print it",
                       description="Validate a study, make its design and write DIR/design.csv "
                                   "(run_id, natural factors, <factor>_coded). Runs nothing.")
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: the study's [study] output)")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty folder that is not a hobm-doe folder, beside its files "
                        "(none of them is replaced or deleted)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from doe.campaign.plan import prepare_design

    plan = prepare_design(args.study)
    out = args.out if args.out is not None else plan.study.output
    from doe.folder.claim import claim_folder, open_session, release_folder
    from doe.folder.manifest import Manifest
    from doe.folder.store import FolderLock

    claim_folder(out, force=args.force)
    with FolderLock(out, create=False):  # a live doe run in that folder is left alone
        open_session(out)
        path = plan.write_design(out)
        man = Manifest(out)  # of no study: the next doe run takes it for its own, or makes it again
        man.record("design.csv", plan.keys["design.csv"])
        man.save()
    release_folder(out)
    n = len(plan.table)
    # every run up to PRINT_ALL; a larger design prints its first and last runs (all are in the file)
    print(plan.table.to_string(index=False, max_rows=PRINT_ALL, min_rows=PRINT_ENDS))
    print(f"wrote {path} ({n:,} runs{'' if n <= PRINT_ALL else f'; {PRINT_ENDS} of them printed'})")
    return 0
