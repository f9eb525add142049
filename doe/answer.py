"""The headline answer of a finished folder, as ``doe run`` prints it last.

The limit of the stored question at the nominal point (the centre of the other
factors' ranges), its safe value and its verification, from the folder's
``surrogate.json``. Made once by the full path of ``doe run``
(:func:`doe.pipeline.run_study`) and kept in the run record, so that a rerun
with nothing to do prints the same lines without importing the surrogate.
"""

from __future__ import annotations

from pathlib import Path

from doe.cli_values import fmt


def headline_answer(out: Path) -> dict | None:
    """``{"lines": [...], "verified": bool | None, "warning": str | None}``, or None without a question.

    ``verified`` is None when the headline was not refined (a grid check or no
    check: nothing was promised), else whether the refined headline is verified;
    ``warning`` is the one line ``doe run`` prints on stderr when it is not.
    """
    import surrogate
    from surrogate import verification as ver
    from surrogate.units import display_unit as shown

    path = Path(out) / "surrogate.json"
    if not path.is_file():
        return None
    rs = surrogate.load(path)
    q = rs.question
    if q is None or q.target is None or q.solve is None:
        return None
    at = {f: 0.5 * (lo + hi) for f, (lo, hi) in rs.coding.items() if f != q.solve}
    lim = rs.limit(at=at)
    u = shown(rs.units.get(q.solve, ""))
    where = ", ".join(f"{f} = {fmt(v, '.4g')} {shown(rs.units.get(f, ''))}".rstrip() for f, v in at.items())
    value = f"{fmt(lim.value, '.4g')} {u}".rstrip() if lim.value == lim.value else "none"
    safe = f"; safe {fmt(lim.safe, '.4g')} {u}".rstrip() if lim.safe == lim.safe else ""
    runit = "" if rs.response_unit in ("", "-", "1") else f" {shown(rs.response_unit)}"  # dimensionless: no unit
    lines = [f"answer: {q.solve} limit {value} at {where} "
             f"({rs.response} <= {fmt(q.target, 'g')}{runit}; {lim.reason}){safe}",
             f"  {lim.verification_note}"]
    v = rs.verification
    if v is None or not v.get("stop"):
        return {"lines": lines, "verified": None, "warning": None}
    if ver.is_verified(v):
        return {"lines": lines, "verified": True, "warning": None}
    return {"lines": lines, "verified": False,
            "warning": f"{path}: the headline surrogate is not verified: {ver.statement(v)}"}
