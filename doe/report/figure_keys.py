"""What each of the report's figures is drawn from, and the content key that says when to draw it again.

A figure is drawn again only when one of its group's files, the code or its name
changes; otherwise the report keeps the PNG and SVG it drew before.
"""

from __future__ import annotations

from doe.report.inputs import StudyFolder


#: what each group of figures is drawn from (folder-relative names or glob patterns): a figure
#: is drawn again only when one of its group's files, the code or its name changes
FIT_INPUTS = ("study.json", "design.csv", "results.csv", "validation.csv", "limit_check.csv", "limits.csv",
              "refine.csv", "surrogate*.json")


TRACE_INPUTS = ("study.json", "design.csv", "results.csv", "surrogate*.json", "traces/*")


TORQUE_INPUTS = ("torques.csv",)


def figure_key(sf: StudyFolder, name: str, inputs: tuple[str, ...]) -> str:
    """Content key of figure ``name`` drawn from the files ``inputs`` of ``sf``'s folder, and the code.

    Each name or glob pattern of ``inputs`` is hashed by the bytes of the files
    it names (a missing file hashes as missing), with their names.
    """
    from doe.folder.keys import code_version, content_key

    parts: list = []
    for pat in inputs:
        if any(c in pat for c in "*?["):
            for f in sorted(sf.path.glob(pat)):
                if f.is_file():
                    parts.extend((f.relative_to(sf.path).as_posix(), f))
        else:
            parts.extend((pat, sf.path / pat))
    return content_key("figure", name, code_version(), *parts)
