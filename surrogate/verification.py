"""Whether a surrogate's limit agrees with the simulator, and what that supports.

A limit is an answer only when the simulator agrees with it. The DOE engine
checks a surrogate's limit against the simulator's own first crossing at
points of the other factors the surrogate never trained on, and stores what
it found as the surrogate's :attr:`~surrogate.base.Surrogate.verification`
(``surrogate.json``'s ``verification``). This module turns those checks into
the statements the product prints:

* **the claim** about the region, from the *fresh* points (drawn at random,
  space-filling, after refinement stopped): with k of n points within the
  tolerance, the share of the region within it is at least the one-sided
  Clopper–Pearson bound at 95 % confidence; with k = n this is 0.05^(1/n)
  (88.7 % for 25 points, 95 % for 59). Points where the simulator finds the
  whole range feasible say nothing about a limit and do not count;
* **the safe limit**: the nominal limit moved towards the feasible end by the
  smallest relative margin that puts it at or below (``side="lower"``: at or
  above) the simulator's limit at every point the simulator has checked, plus
  the simulator's own root tolerance. The same order-statistic argument gives
  its confidence: with 95 % confidence the share of the region where even the
  safe limit is unsafe is at most 1 − 0.05^(1/n) for the n fresh points;
* **beside the jumps**: the points straddling the limit's jumps
  (:mod:`doe.limit_jumps`) were chosen by the surrogate, not at random, so they
  make their own statement (:func:`summarise_jumps`): the simulator's jumps lie
  within the points' offset of the surrogate's, and the limit is right on both
  sides of them;
* **the verdict**: verified (refinement reached its tolerance, every fresh
  point agrees in status, every counted one is within the tolerance, and so is
  every point beside a jump) or
  ``unverified``, with the numbers that say by how much. When no fresh point has
  a limit inside the range and the surrogate agrees at all of them, what is
  verified is that answer ("the whole range meets the target"), with its own
  claim; it never counts towards a claim about a limit.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

#: the confidence of every statement made here
CONFIDENCE = 0.95

VERIFIED = "verified"
UNVERIFIED = "unverified"


def share_lower_bound(k: int, n: int, confidence: float = CONFIDENCE) -> float:
    """Lower ``confidence`` bound on a share from k successes in n random trials.

    The one-sided Clopper–Pearson bound: the share p with P(X >= k | p) = 1 - confidence
    for X ~ Binomial(n, p); ``(1 - confidence)^(1/n)`` when k = n, 0 when k = 0 or n = 0.
    """
    if n <= 0 or k <= 0:
        return 0.0
    if k >= n:
        return float((1.0 - confidence) ** (1.0 / n))
    from scipy.special import betaincinv

    return float(betaincinv(k, n - k + 1, 1.0 - confidence))


def signed_errors(nominal, truth, side: str) -> np.ndarray:
    """How far each nominal limit lies on the unsafe side of the simulator's, relative to it.

    Positive where the nominal limit is unsafe: above the simulator's limit for
    ``side="upper"``, below it for ``"lower"``. NaN where either is missing.
    """
    v, t = np.asarray(nominal, float), np.asarray(truth, float)
    sign = 1.0 if side == "upper" else -1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        return sign * (v - t) / np.abs(t)


def safe_margin(nominal, truth, side: str, resolution: float = 0.0) -> float:
    """The smallest relative margin m with which every checked nominal limit becomes safe.

    ``safe = nominal (1 - m)`` (``side="upper"``) or ``nominal (1 + m)``
    (``"lower"``) is at or beyond the simulator's limit at every point where
    both are finite; ``resolution`` (the simulator's relative root tolerance)
    is added so that the margin holds by more than the simulator resolves.
    """
    v, t = np.asarray(nominal, float), np.asarray(truth, float)
    ok = np.isfinite(v) & np.isfinite(t) & (np.abs(v) > 0)
    if not ok.any():
        return float(resolution)
    sign = 1.0 if side == "upper" else -1.0
    need = sign * (v[ok] - t[ok]) / np.abs(v[ok])
    return float(max(0.0, float(need.max())) + resolution)


def safe_value(nominal, margin: float, side: str):
    """The safe limit: ``nominal`` moved towards the feasible end by ``margin`` (relative)."""
    v = np.asarray(nominal, float)
    out = v * (1.0 - margin) if side == "upper" else v * (1.0 + margin)
    return float(out) if out.ndim == 0 else out


def claim(n_counted: int, n_within: int, tolerance: float, confidence: float = CONFIDENCE) -> str:
    """The sentence a check of fresh points supports."""
    if n_counted <= 0:
        return "no fresh point had a limit inside the range: nothing is claimed about the region"
    share = share_lower_bound(n_within, n_counted, confidence)
    return (f"with {confidence:.0%} confidence at least {share:.1%} of the region is within "
            f"{tolerance:.2%} of the simulator ({n_within} of {n_counted} fresh points)")


def summarise_jumps(*, tolerance: float, nominal: Sequence[float], truth: Sequence[float],
                    counted: Sequence[bool], status_ok: Sequence[bool], n_found: int, n_jumps: int,
                    offset: float) -> dict[str, Any]:
    """The record of the check beside the limit's jumps (``verification["jumps"]``).

    ``nominal``, ``truth``: the surrogate's and the simulator's limits at the
    points straddling ``n_jumps`` of the ``n_found`` jumps found, ``offset``
    (coded) from each; a point is within when its answer is of the simulator's
    kind and, with a limit inside the range, within ``tolerance``.
    """
    v, t = np.asarray(nominal, float), np.asarray(truth, float)
    cnt, sok = np.asarray(counted, bool), np.asarray(status_ok, bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.where(cnt, np.abs(v - t) / np.abs(t), 0.0)
    within = sok & (~cnt | (err <= tolerance))
    n, k = int(v.size), int(within.sum())
    worst = float(np.max(np.where(sok, err, np.inf))) if n else None
    if not n_found:
        said = "the limit has no jump larger than the tolerance where it was searched"
    elif k == n:
        said = (f"on both sides of {n_jumps} of its {n_found} jump{'s' if n_found > 1 else ''} ({offset:g} of a "
                f"factor's half-range from each), the limit is within {tolerance:.2%} of the simulator "
                f"({k} of {n} points): the simulator's jumps lie within that distance of the surrogate's there")
    else:
        off = ("another kind of answer" if worst is None or not math.isfinite(worst) else f"{worst:.2%}")
        said = (f"beside {n_jumps} of its {n_found} jump{'s' if n_found > 1 else ''}, {n - k} of {n} points "
                f"({offset:g} of a factor's half-range from a jump) are off by up to {off} "
                f"(tolerance {tolerance:.2%})")
    return {"n_found": int(n_found), "n_jumps": int(n_jumps), "n_points": n, "n_within": k,
            "max_rel_error": worst if worst is not None and math.isfinite(worst) else None,
            "offset": float(offset), "ok": k == n, "claim": said}


def summarise(*, side: str, tolerance: float, nominal_fresh: Sequence[float],
              truth_fresh: Sequence[float], counted: Sequence[bool], status_ok: Sequence[bool],
              nominal_checked: Sequence[float], truth_checked: Sequence[float],
              resolution: float, reached: bool, against: str, stop: str = "",
              jumps: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``verification`` record of a surrogate (see the module docstring).

    Parameters
    ----------
    side, tolerance : the question's side and the relative tolerance.
    nominal_fresh, truth_fresh : nominal and simulator limits at the fresh points.
    counted : whether each fresh point counts (the simulator found a limit inside the range).
    status_ok : whether each fresh point's status agrees with the simulator's.
    nominal_checked, truth_checked : every point the simulator checked (grid and fresh).
    resolution : the simulator's relative root tolerance.
    reached : whether the stopping rule reached the tolerance.
    against : what the limit was checked against, in words.
    jumps : the check beside the limit's jumps (:func:`summarise_jumps`), if made; a
        failed one leaves the record unverified, and its points are in ``*_checked``.
    """
    vf, tf = np.asarray(nominal_fresh, float), np.asarray(truth_fresh, float)
    cnt, sok = np.asarray(counted, bool), np.asarray(status_ok, bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.abs(vf - tf) / np.abs(tf)
    within = cnt & sok & (err <= tolerance)
    n_counted, n_within = int(cnt.sum()), int(within.sum())
    margin = safe_margin(nominal_checked, truth_checked, side, resolution)
    safe_fresh = np.asarray(safe_value(vf, margin, side), float)
    unsafe_nominal = int(np.sum(cnt & (signed_errors(vf, tf, side) > 0)))
    unsafe_safe = int(np.sum(cnt & (signed_errors(safe_fresh, tf, side) > 0)))
    errs = err[cnt]
    n_fresh = int(vf.size)
    # every fresh point agrees in status and every counted one is within the tolerance; with no
    # counted point the answer checked is "the whole range meets the target" (its own claim)
    ok = bool(reached and n_fresh > 0 and bool(sok.all()) and n_within == n_counted
              and (jumps is None or jumps["ok"]))
    if n_counted == 0 and n_fresh and sok.all():
        said = (f"with {CONFIDENCE:.0%} confidence at least {share_lower_bound(n_fresh, n_fresh):.1%} "
                f"of the region has no limit inside the range, as the surrogate says (the simulator "
                f"finds the whole range feasible at all {n_fresh} fresh points)")
    else:
        said = claim(n_counted, n_within, tolerance)
    return {
        "status": VERIFIED if ok else UNVERIFIED,
        "against": against,
        "stop": stop,
        "tolerance": float(tolerance),
        "confidence": CONFIDENCE,
        "n_fresh": int(vf.size),
        "n_counted": n_counted,
        "n_all_feasible": int(vf.size - n_counted),
        "n_within": n_within,
        "share_within": (n_within / n_counted) if n_counted else None,
        "share_lower_bound": share_lower_bound(n_within, n_counted),
        "max_rel_error": float(errs.max()) if errs.size and np.isfinite(errs).all() else None,
        "median_rel_error": float(np.median(errs)) if errs.size and np.isfinite(errs).all() else None,
        "unsafe_nominal": unsafe_nominal,
        "unsafe_safe": unsafe_safe,
        "safe_margin": margin,
        "resolution": float(resolution),
        "claim": said,
        "safe_claim": (f"with {CONFIDENCE:.0%} confidence the safe limit is safe on at least "
                       f"{share_lower_bound(n_counted, n_counted):.1%} of the region"
                       if n_counted else "the safe limit is calibrated on the checked points only"),
        **({} if jumps is None else {"jumps": dict(jumps)}),
    }


def summarise_grid(*, side: str, tolerance: float, nominal: Sequence[float], truth: Sequence[float],
                   resolution: float, against: str) -> dict[str, Any]:
    """The ``verification`` record of a surrogate checked only on a grid (no fresh points).

    A fixed grid says nothing about the region between its points (a ridge of the
    response can pass between them unseen), so the record is ``unverified``
    whatever the errors; its safe margin covers the grid's points.
    """
    v, t = np.asarray(nominal, float), np.asarray(truth, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.abs(v - t) / np.abs(t)
    both = np.isfinite(v) & np.isfinite(t)
    return {
        "status": UNVERIFIED, "against": against, "stop": "", "tolerance": float(tolerance),
        "confidence": CONFIDENCE, "n_fresh": 0, "n_counted": 0, "n_all_feasible": 0, "n_within": 0,
        "n_grid": int(v.size),
        "share_within": None, "share_lower_bound": 0.0,
        "max_rel_error": float(err[both].max()) if both.any() else None,
        "median_rel_error": float(np.median(err[both])) if both.any() else None,
        "unsafe_nominal": int(np.sum(both & (signed_errors(v, t, side) > 0))),
        "unsafe_safe": 0,
        "safe_margin": safe_margin(v, t, side, resolution),
        "resolution": float(resolution),
        "claim": "no fresh points were checked: nothing is claimed about the region between the grid's points",
        "safe_claim": "the safe limit is calibrated on the grid's points only",
    }


def statement(v: Mapping[str, Any] | None) -> str:
    """One line for a verification record (or its absence)."""
    if not v:
        return "unverified: this limit was never checked against the simulator"
    err = v.get("max_rel_error")
    err_s = "n/a" if err is None else f"{err:.2%}"
    jumps = v.get("jumps") or {}
    if v.get("status") == VERIFIED:
        beside = (f"; beside {jumps['n_jumps']} jump{'s' if jumps['n_jumps'] > 1 else ''} of the limit "
                  f"{jumps['n_within']} of {jumps['n_points']} points within {float(v.get('tolerance')):.2%}"
                  if jumps.get("n_points") else "")
        return f"verified: {v.get('claim')}" + ("" if err is None else f"; largest error {err_s}") + beside
    if not v.get("n_fresh"):
        return (f"unverified: checked against the simulator only on {v.get('n_grid', 0)} grid points "
                f"(largest error {err_s}, tolerance {float(v.get('tolerance', math.nan)):.2%}), "
                "never at fresh points")
    why = v.get("stop") or ""
    why = f" (refinement stopped at the {why})" if why and why != "tolerance" else ""
    fresh = (f"largest error {err_s} against a tolerance of {float(v.get('tolerance', math.nan)):.2%} "
             f"at {v.get('n_counted', 0)} fresh points")
    if jumps and not jumps.get("ok", True):
        return f"unverified{why}: {jumps['claim']}; {fresh}"
    return f"unverified{why}: {fresh}"


def is_verified(v: Mapping[str, Any] | None) -> bool:
    return bool(v) and v.get("status") == VERIFIED
