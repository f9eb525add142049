"""Study files of the closed-form backend, and a campaign opened on a folder (for unit tests)."""

from __future__ import annotations

import contextlib
from pathlib import Path

DIP_STUDY = """\
[study]
name = "dip"
seed = 5
model = "refine_fake"

[[factors]]
name = "friction"
units = "N*m"
low = 5.0
high = {friction_high}

[[factors]]
name = "mass"
units = "kg"
parameter = "payload_mass"
low = 25.0
high = 35.0

[[factors]]
name = "acceleration"
units = "m/s^2"
low = 0.5
high = 3.0

[design]
type = "ccd"
face = "faced"

[model]
shape = "{shape}"
mirror = {mirror}
{model_extra}

[[responses]]
name = "peak_effort"

[analysis]
target = 120.0
side = "{side}"
validation_runs = {validation}
{analysis_extra}
"""


def study_text(shape="dip", mirror=0.0, side="upper", validation=0, model_extra="",
               analysis_extra="", tail="", friction_high=15.0):
    return DIP_STUDY.format(shape=shape, mirror=mirror, side=side, validation=validation,
                            model_extra=model_extra, analysis_extra=analysis_extra,
                            friction_high=friction_high) + tail


@contextlib.contextmanager
def campaign(study_path: Path, out: Path, workers: int = 2):
    """(plan, simulation service) of a study, with its store open in ``out``."""
    from doe.execution import make_executor
    from doe.campaign.plan import prepare_design
    from doe.campaign.simulation import SimulationService
    from doe.folder.store import ResultStore

    plan = prepare_design(study_path)
    exe = make_executor("local", plan.backend, plan.prepared, workers, None)
    out.mkdir(parents=True, exist_ok=True)
    try:
        with ResultStore(out) as store:
            yield plan, SimulationService.for_plan(plan, store, exe)
    finally:
        exe.close()
