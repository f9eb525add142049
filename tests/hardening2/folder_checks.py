"""Checks of the second hardening round's tests, from outside the code: one line, a tree's bytes."""

from __future__ import annotations

import hashlib
from pathlib import Path


def one_line(err: str) -> str:
    """The single line of ``err``, which must hold no traceback."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def tree(root: Path) -> dict[str, str]:
    """Every entry under ``root`` (links not followed): relative name -> sha256, ``link:<target>`` or ``dir``."""
    out = {}
    for p in sorted(Path(root).rglob("*")):
        rel = p.relative_to(root).as_posix()
        if p.is_symlink():
            out[rel] = f"link:{p.readlink()}"
        elif p.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out
