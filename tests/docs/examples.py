"""The fenced ``sh`` and ``python`` examples of README.md and docs/*.md, and how each is run.

A block is an example when its fence names the language (```sh, ```bash,
```python); a fence without one (a synopsis, a schema, an error message) is not.
An example that cannot run in the test (it installs, runs the whole suite, needs a
cluster) is preceded by the marker line::

    <!-- docs-test: skip (why) -->

and is listed as skipped with its reason; a marker without a reason is an error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LANGUAGES = {"sh": "sh", "bash": "sh", "shell": "sh", "console": "sh", "python": "python", "py": "python"}
MARKER = re.compile(r"<!--\s*docs-test:\s*skip\s*(\((?P<why>[^)]*)\))?\s*-->")


@dataclass(frozen=True)
class Example:
    file: Path
    line: int  # of the opening fence, 1-based
    language: str  # "sh" or "python"
    code: str
    skip: str | None  # the reason, when marked

    @property
    def id(self) -> str:
        return f"{self.file.relative_to(REPO)}:{self.line}"


def examples(files=None) -> list[Example]:
    """Every fenced example of ``files`` (default README.md and docs/*.md), in order."""
    files = files or [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
    out = []
    for path in files:
        lines = path.read_text(encoding="utf-8").splitlines()
        i = 0
        while i < len(lines):
            # a fence may be indented (inside a list item): its code is, by as much
            m = re.match(r"^( *)(```+|~~~+)\s*([\w+-]*)", lines[i])
            if not m:
                i += 1
                continue
            indent, fence, lang = len(m.group(1)), m.group(2), m.group(3).lower()
            j = i + 1
            while j < len(lines) and not lines[j].lstrip(" ").startswith(fence):
                j += 1
            if lang in LANGUAGES:
                prev = next((lines[k] for k in range(i - 1, -1, -1) if lines[k].strip()), "")
                mark = MARKER.search(prev)
                if mark and not (mark.group("why") or "").strip():
                    raise ValueError(f"{path}:{i}: a docs-test skip marker needs a reason in parentheses")
                body = [ln[indent:] if ln[:indent].strip() == "" else ln for ln in lines[i + 1:j]]
                out.append(Example(path, i + 1, LANGUAGES[lang], "\n".join(body) + "\n",
                                   mark.group("why").strip() if mark else None))
            i = j + 1
    return out
