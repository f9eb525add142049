"""A cheap, deterministic stand-in for the cable-lift model (a :class:`~sim_backend.model.Model`, same names).

Its response is a closed-form function of the point, so tests know every
number the engine should store without running MuJoCo. ``delay``, or
``$FAKE_HOBM_DELAY`` where the parameter is 0, slows each run down (for the tests that
kill a run: the variable slows the killed process alone, with the study's text
unchanged); ``fail_above`` makes runs above an acceleration fail, like a diverged
simulation.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pandas as pd

from sim_backend.backend import Parameter, RunOutcome
from sim_backend.model import AnalysisDefaults, Model

G = 9.81

#: environment variable: wall time per run [s] where the study's ``delay`` is 0
DELAY_VARIABLE = "FAKE_HOBM_DELAY"


class FakeBackend(Model):
    name = "fake_hobm"
    capabilities = frozenset({"trace"})
    parameters = {
        "friction": Parameter("friction", 5.0, "N*m", "joint dry friction", low=0.0),
        "payload_mass": Parameter("payload_mass", 30.0, "kg", "payload mass", low=0.0),
        "acceleration": Parameter("acceleration", 1.0, "m/s^2", "payload acceleration",
                                  low=0.0, low_open=True, section="trajectory"),
        "cruise_speed": Parameter("cruise_speed", 0.5, "m/s", "speed cap", low=0.0,
                                  low_open=True, section="trajectory"),
        "start": Parameter("start", [1.0, 0.5, 0.3], "m", "start point", kind="vector3",
                           section="trajectory"),
        "integrator": Parameter("integrator", "implicitfast", "-", "MuJoCo integrator",
                                choices=("euler", "implicitfast"), kind="text"),
        "delay": Parameter("delay", 0.0, "s", "wall time per run (tests)", low=0.0),
        "fail_above": Parameter("fail_above", math.inf, "m/s^2", "runs above fail", low=0.0),
    }
    responses = {"peak_force": "N", "residual_oscillation": "rad"}
    analysis_defaults = AnalysisDefaults(target=120.0, solve="acceleration", tune="friction",
                                         response="peak_force")

    @staticmethod
    def force(friction, payload_mass, acceleration, cruise_speed=0.5):
        """The closed-form 'simulation' [N]."""
        osc = 40.0 * acceleration * cruise_speed / (1.0 + friction)
        return payload_mass * acceleration + 2.0 * friction + osc + 0.1 * math.sin(payload_mass)

    def run_batch(self, prepared, points, nthread=1, traces=False):
        out = []
        for pt in points:
            q = dict(prepared.resolved)
            q.update(pt)
            delay = q["delay"] or float(os.environ.get(DELAY_VARIABLE, "0"))
            if delay:
                time.sleep(delay)
            if q["acceleration"] > q["fail_above"]:
                out.append(RunOutcome("failed", {r: math.nan for r in self.responses},
                                      "diverged: qacc not finite at t = 0.42 s", 210))
                continue
            f = self.force(q["friction"], q["payload_mass"], q["acceleration"], q["cruise_speed"])
            osc = 0.02 * q["acceleration"] / (1.0 + q["friction"])
            extra = {}
            if traces:
                t = np.linspace(0.0, 1.0, 11)
                extra["trace"] = pd.DataFrame({"t": t, "force": f * np.sin(np.pi * t)})
            out.append(RunOutcome("done", {"peak_force": f, "residual_oscillation": osc},
                                  "", 1000, extra))
        return out
