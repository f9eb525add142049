"""``doe init [STUDY] [--dir DIR] [--force]``: copy a shipped study into a folder.

After a plain (non-editable) ``pip install``, the shipped studies live inside
the wheel (package ``doe._studies``, built from the repository's ``studies/``);
``doe init cable_lift_ccd && doe run cable_lift_ccd.toml`` then works anywhere.
"""

from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path

from doe.errors import HobmError
from doe.folder.atomic import write_text_atomic

#: the study `doe init` writes when none is named
DEFAULT_STUDY = "cable_lift_ccd"


def shipped_studies() -> dict[str, str]:
    """Name -> TOML text of every study shipped with hobm-doe.

    From the installed package ``doe._studies``; run from a source tree that
    was not installed, from the ``studies/`` folder beside the packages.
    """
    try:
        root = resources.files("doe._studies")
    except ModuleNotFoundError:
        root = Path(__file__).resolve().parents[2] / "studies"
    return {p.name[:-5]: p.read_text(encoding="utf-8") for p in root.iterdir()
            if p.name.endswith(".toml")}


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(name, help="write a shipped study file into a folder",
                       description="Write one of the studies shipped with hobm-doe "
                                   "(cable_lift_ccd, oscillation_vs_friction, coupled_torques, "
                                   "annotated_example) as DIR/STUDY.toml, to run or edit.")
    p.add_argument("study", nargs="?", default=DEFAULT_STUDY,
                   help=f"shipped study name (default: {DEFAULT_STUDY}); --list shows them")
    p.add_argument("--dir", type=Path, default=Path("."), help="folder to write into (default: .)")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.add_argument("--list", action="store_true", help="list the shipped studies and exit")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    studies = shipped_studies()
    if args.list:
        for name in sorted(studies):
            first = next((ln.lstrip("# ").strip() for ln in studies[name].splitlines() if ln.strip()), "")
            print(f"{name}: {first}")
        return 0
    name = args.study[:-5] if args.study.endswith(".toml") else args.study
    if name not in studies:
        raise HobmError(f"no shipped study {args.study!r}; allowed: {', '.join(sorted(studies))}")
    target = args.dir / f"{name}.toml"
    if target.exists() and not args.force:
        raise HobmError(f"{target}: already exists; pass --force to overwrite it")
    args.dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(target, studies[name])
    print(f"wrote {target}; run it with: doe run {target}")
    return 0
