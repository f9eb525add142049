"""Closed-form stand-ins for the cable-lift backend whose limits are known exactly.

``shape = "dip"``: along the acceleration the effort rises, crosses 120 N in
a band around 1.4 m/s^2, falls back below it and crosses again at 1.875 m/s^2
(at friction 10 N*m, mass 30 kg): the first-crossing limit is the band's left edge.
``shape = "max2"``: the larger of two smooth mechanisms, each linear in the
acceleration, trading places along a ridge in (friction, mass): the limit is
the smaller of two closed-form roots. ``mirror = 1`` reflects the acceleration
range (the response then falls with it, for ``side = "lower"``); ``delay``, or
``$REFINE_FAKE_DELAY`` where the parameter is 0, slows each run (for the kill -9 test: the
variable slows the process that is killed alone, with the study's text and results unchanged).
"""

from __future__ import annotations

import math
import os
import time

from sim_backend.model import AnalysisDefaults, Model
from sim_backend.backend import Parameter, RunOutcome

#: environment variable: wall time per run [s] where the study's ``delay`` is 0
DELAY_VARIABLE = "REFINE_FAKE_DELAY"

A_LO, A_HI = 0.5, 3.0


def dip(friction, payload_mass, a):
    """[N]: a line plus a bump of 40 N at 1.4 m/s^2 (width 0.2 m/s^2)."""
    return (40.0 + 40.0 * a * payload_mass / 30.0 + 0.5 * friction
            + 40.0 * math.exp(-((a - 1.4 - 0.01 * (friction - 10.0)) / 0.2) ** 2))


def mech_accel(friction, payload_mass, a):
    """[N]: the mechanism that dominates at high friction (lag while accelerating)."""
    return 30.0 + 0.9 * payload_mass * a + 1.2 * friction


def mech_brake(friction, payload_mass, a):
    """[N]: the mechanism that dominates at low friction (overshoot while braking)."""
    return 25.0 + 60.0 / (friction + 5.0) * payload_mass * a * 0.5


def max2(friction, payload_mass, a):
    return max(mech_accel(friction, payload_mass, a), mech_brake(friction, payload_mass, a))


def max2_limit(friction, payload_mass, target=120.0):
    """Exact upper limit of ``max2`` over [A_LO, A_HI] (both mechanisms rise linearly in a)."""
    a1 = (target - 30.0 - 1.2 * friction) / (0.9 * payload_mass)
    a2 = (target - 25.0) / (30.0 / (friction + 5.0) * payload_mass)
    a = min(a1, a2)
    if a < A_LO:
        return math.nan
    return min(a, A_HI)


def ripple(friction, payload_mass, a):
    """A deterministic stand-in for noise in [-1, 1]: fast in every factor, repeatable at a point."""
    return math.sin(97.0 * a + 13.0 * friction + 7.0 * payload_mass)


class RefineBackend(Model):
    name = "refine_fake"
    version = "2"
    analysis_defaults = AnalysisDefaults(target=120.0, solve="acceleration", side="upper",
                                         tune="friction", response="peak_effort")
    parameters = {
        "friction": Parameter("friction", 10.0, "N*m", "joint dry friction", low=0.0),
        "payload_mass": Parameter("payload_mass", 30.0, "kg", "payload mass", low=0.0),
        "acceleration": Parameter("acceleration", 1.0, "m/s^2", "payload acceleration",
                                  low=0.0, low_open=True, section="trajectory"),
        "shape": Parameter("shape", "dip", "-", "closed-form response", choices=("dip", "max2"), kind="text"),
        "mirror": Parameter("mirror", 0.0, "-", "1: reflect the acceleration range", low=0.0),
        "delay": Parameter("delay", 0.0, "s", "wall time per run (tests)", low=0.0),
        "fail_above": Parameter("fail_above", math.inf, "m/s^2", "runs above fail", low=0.0),
        "noise": Parameter("noise", 0.0, "N", "amplitude of a deterministic ripple added to the response",
                           low=0.0),
    }
    responses = {"peak_effort": "N", "effort_accel": "N", "effort_brake": "N"}
    #: max2's two mechanisms (NaN for dip, which is no maximum: a study of it must not record them)
    maxima = {"peak_effort": ("effort_accel", "effort_brake")}

    def run_batch(self, prepared, points, nthread=1, traces=False):
        out = []
        for pt in points:
            q = dict(prepared.resolved)
            q.update(pt)
            delay = q["delay"] or float(os.environ.get(DELAY_VARIABLE, "0"))
            if delay:
                time.sleep(delay)
            a = q["acceleration"]
            if a > q["fail_above"]:
                out.append(RunOutcome("failed", {r: math.nan for r in self.responses}, "diverged", 10))
                continue
            if q["mirror"]:
                a = A_LO + A_HI - a
            fn = dip if q["shape"] == "dip" else max2
            f, m = q["friction"], q["payload_mass"]
            parts = ((mech_accel(f, m, a), mech_brake(f, m, a)) if q["shape"] == "max2"
                     else (math.nan, math.nan))
            out.append(RunOutcome("done", {"peak_effort": fn(f, m, a) + q["noise"] * ripple(f, m, a),
                                           "effort_accel": parts[0],
                                           "effort_brake": parts[1]}, "", 10, {}))
        return out
