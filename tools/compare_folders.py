"""Compare the outputs of two ``doe run`` folders: are the results byte-identical?

    python tools/compare_folders.py BEFORE AFTER [BEFORE2 AFTER2 ...] [--ignore-hash]

Compares, in each pair of folders, the tables (``design.csv``, ``results.csv``,
``validation.csv``, ``limit_check.csv``, ``limits.csv``, ``refine.csv``,
``torques.csv``, ``traces/*.csv``) byte for byte, and the JSON documents
(``surrogate*.json``, ``workspace/workspace.json``) after removing their
``created`` field (when and with what they were written). ``--ignore-hash``
also removes every ``study_hash`` field, for a change that versions the study
hash on purpose. A file present in one folder only is a difference.

Exit status: 0 when every file matches, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

TABLES = ("design.csv", "results.csv", "validation.csv", "limit_check.csv", "limits.csv", "refine.csv", "verify.csv",
          "torques.csv", "traces/*.csv")
DOCUMENTS = ("surrogate*.json", "workspace/workspace.json")


def _strip(obj, drop: frozenset):
    if isinstance(obj, dict):
        return {k: _strip(v, drop) for k, v in obj.items() if k not in drop}
    if isinstance(obj, list):
        return [_strip(v, drop) for v in obj]
    return obj


def _names(folder: Path, patterns) -> set[str]:
    return {p.relative_to(folder).as_posix() for pat in patterns for p in folder.glob(pat)}


def compare(before: Path, after: Path, ignore_hash: bool = False) -> list[str]:
    """The differences between two folders' results, one line each (empty: identical)."""
    drop = frozenset({"created", "study_hash"} if ignore_hash else {"created"})
    problems = []
    for patterns, same in ((TABLES, lambda a, b: a.read_bytes() == b.read_bytes()),
                           (DOCUMENTS, lambda a, b: _strip(json.loads(a.read_text()), drop)
                            == _strip(json.loads(b.read_text()), drop))):
        a_names, b_names = _names(before, patterns), _names(after, patterns)
        for name in sorted(a_names ^ b_names):
            problems.append(f"{name}: only in {before if name in a_names else after}")
        for name in sorted(a_names & b_names):
            if not same(before / name, after / name):
                problems.append(f"{name}: differs")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path, help="pairs BEFORE AFTER")
    ap.add_argument("--ignore-hash", action="store_true", help="leave study_hash fields out")
    args = ap.parse_args(argv)
    if len(args.folders) % 2:
        ap.error("give the folders in pairs: BEFORE AFTER")
    bad = 0
    for before, after in zip(args.folders[::2], args.folders[1::2]):
        problems = compare(before, after, args.ignore_hash)
        n = len(_names(before, TABLES + DOCUMENTS) | _names(after, TABLES + DOCUMENTS))
        print(f"{before} vs {after}: {n} files, {'identical' if not problems else f'{len(problems)} differ'}")
        for p in problems:
            print(f"  {p}")
        bad += bool(problems)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
