"""``doe report DIR``: render a finished results folder as report.html (no simulation)."""

from __future__ import annotations

import argparse


def add_parser(sub, name: str) -> argparse.ArgumentParser:
    p = sub.add_parser(
        name,
        help="write DIR/report.html and DIR/figures/ from a finished results folder",
        description="Render the results folder written by `doe run` as one self-contained "
        "report.html (figures embedded) plus each figure as PNG in DIR/figures/ (and as SVG "
        "with --svg or the study's [report] svg). Nothing is simulated.",
    )
    p.add_argument("folder", metavar="DIR", help="results folder written by `doe run`")
    p.add_argument("--svg", action="store_true", default=None,
                   help="write each figure as SVG too, beside its PNG (default: the study's [report] svg; "
                        "without either, SVGs of an earlier report are removed)")
    p.set_defaults(func=run)
    return p


def run(args) -> int:
    from doe.folder.claim import claim_folder, open_session, release_folder
    from doe.folder.manifest import MANIFEST_NAME, REPORT_OUTPUTS
    from doe.report import build_report

    # a folder without a manifest (made by hand, or by an older hobm-doe) may be reported on,
    # as long as no file of the user's has a name the report writes
    claim_folder(args.folder, force=True, names=REPORT_OUTPUTS + (MANIFEST_NAME,), create=False)
    open_session(args.folder)
    out = build_report(args.folder, svg=getattr(args, "svg", None))
    release_folder(args.folder)
    print(out)
    return 0
