"""Model sections of the report: plug-ins that a model's declared ``report_sections`` name.

The report's own sections (the answer, the profiler, the surface, the refinement, the
diagnostics, the workspace of a model with a ``task``, the campaign) hold for every
model and surrogate kind. What only some models have (the swing after the stop, the
coupled torques, the joints' ratings) is a section plug-in: a
:class:`ReportSectionPlugin` registered in :data:`SECTIONS` under the ``kind`` a model
declares (``sim_backend.model.ReportSection``). The report renders, in the model's
order, each declared kind whose plug-in applies to the folder; a model with a section
of its own registers it in one line::

    from doe.report.sections import SECTIONS
    SECTIONS["my_section"] = "mypackage.report:SECTION"

so that ``doe/report/`` names no model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from doe.registry import Registry


@dataclass(frozen=True)
class ReportSectionPlugin:
    """A model-specific report section.

    Attributes
    ----------
    kind : str
        The ``ReportSection.kind`` a model declares to ask for it.
    applies : callable
        ``applies(study_folder)``: whether the folder holds what the section shows.
    render : callable
        ``render(page, study_folder, units)``: adds the section to the page.
    """

    kind: str
    applies: Callable
    render: Callable


def _error(message: str) -> Exception:
    from doe.report.inputs import ReportError

    return ReportError(message)


#: registered section plug-ins by kind ("module:attr", imported when first used)
SECTIONS = Registry("report section", {
    "oscillation": "doe.report.sections_oscillation:SECTION",
    "coupled_torques": "doe.report.sections_coupled:SECTION",
    "joint_utilisation": "doe.report.sections_utilisation:SECTION",
}, _error)


def model_sections(sf) -> list[ReportSectionPlugin]:
    """The plug-ins of the sections the folder's model declares, in its order, that apply.

    A folder whose model is unknown here (written elsewhere, or by a model not
    installed) gets every registered section its files support. A declared kind no
    plug-in is registered for is left out.
    """
    if sf.model:
        kinds = [s.get("kind") for s in sf.model.get("report_sections", [])]
    else:
        kinds = list(SECTIONS)
    out = []
    for kind in kinds:
        if kind in SECTIONS:
            plugin = SECTIONS[kind]
            if plugin.applies(sf):
                out.append(plugin)
    return out
