"""Assemble the report's sections from a loaded :class:`~doe.report.inputs.StudyFolder`."""

from __future__ import annotations

from datetime import datetime, timezone

from doe.report import conditions as cond
from doe.report import fig_surface as fs
from doe.report.answer import answer_block, headline_surrogate
from doe.report.figure_keys import figure_key  # noqa: F401 - sections_utilisation takes it from here
from doe.report.html import Page, esc, p
from doe.report.inputs import StudyFolder
from doe.report.sections_campaign import campaign_section, workspace_section
from doe.report.sections_fit import diagnostics_section, paper_section, refined_section
from doe.report.sections_surface import surface_section
from doe.report.summary import summary
from doe.report.words import response_units


def render(sf: StudyFolder, drawn: list | None = None, reuse=None, keys: dict | None = None) -> str:
    """The report page of ``sf``; the names of the figures on it are appended to ``drawn``.

    ``reuse(name, key)`` gives the PNG bytes of a figure still current under
    its :func:`~doe.report.figure_keys.figure_key` (it is then not drawn again, its files are kept);
    ``keys`` receives each keyed figure's key.
    """
    units = response_units(sf)
    page = Page(title=f"hobm-doe report: {sf.name}", figures_dir=sf.path / "figures", reuse=reuse)
    meta = f'<p class="meta">Results folder {esc(str(sf.path.resolve()))}; rendered ' \
           f'{datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}.</p>'
    desc = p(sf.description) if sf.description else ""
    conditions = (f'<details class="conditions-fold" id="conditions-fold"><summary>Conditions of the study '
                  f"(model, parameters, factors, design, software)</summary>{cond.conditions_block(sf, units)}"
                  "</details>")
    page.intro = (meta + answer_block(sf, units) + desc + conditions + cond.glossary(sf, folded=True)
                  + summary(sf, units))
    if sf.has_surface:
        from doe.report.profiler import profiler_html

        head = headline_surrogate(sf)
        sec = page.section("prediction-profiler", "Prediction profiler")  # the widget itself is #profiler
        r = fs.roles(head.factors, sf.solve_for, sf.side, sf.tune)
        note = f"Surrogate: {cond.surrogate_text(head)}."
        if sf.refined is not None:
            note += " It is the refined headline surrogate (surrogate.json), as everywhere on this page but in the paper's method."
        sec.parts.append(profiler_html(head, sf.target, r.solve, r.side, sf.design, note=note))
        surface_section(page, sf, units, head)
        if sf.refined is not None and sf.limits is not None and sf.solve_for:
            refined_section(page, sf, units)
            paper_section(page, sf, units)
        diagnostics_section(page, sf, units)
        from doe.report.sections_multi import multi_section

        multi_section(page, sf, units)  # [[constraints]], [[desirability]]
    from doe.report.sections import model_sections

    for section in model_sections(sf):  # the sections the folder's model declares, in its order
        section.render(page, sf, units)
    if sf.workspace_images:
        workspace_section(page, sf)
    if sf.results is not None:
        campaign_section(page, sf, units)
    if drawn is not None:
        drawn.extend(page.figures)
    if keys is not None:
        keys.update(page.keys)
    return page.render().replace("</body>", cond.readme_appendix(sf) + "</body>", 1)
