"""Assemble the report's sections from a loaded :class:`~doe.report.inputs.StudyFolder`."""

from __future__ import annotations

import functools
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


def render(sf: StudyFolder, drawn: list | None = None, reuse=None, keys: dict | None = None,
           progress=None, svg: bool = False) -> str:
    """The report page of ``sf``; the names of the figures on it are appended to ``drawn``.

    ``reuse(name, key)`` gives the PNG bytes of a figure still current under
    its :func:`~doe.report.figure_keys.figure_key` (it is then not drawn again, its files are kept);
    ``keys`` receives each keyed figure's key; ``progress`` is told each part of
    the page drawn (:class:`~doe.summary.ProgressEvent` of phase ``"report"``); ``svg``
    saves an SVG copy of each figure drawn beside its PNG.
    """
    from doe.summary import PhaseProgress

    units = response_units(sf)
    page = Page(title=f"hobm-doe report: {sf.name}", figures_dir=sf.path / "figures", reuse=reuse,
                svg=svg)

    def intro() -> None:
        meta = f'<p class="meta">Results folder {esc(str(sf.path.resolve()))}; rendered ' \
               f'{datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}.</p>'
        desc = p(sf.description) if sf.description else ""
        conditions = (f'<details class="conditions-fold" id="conditions-fold"><summary>Conditions of the study '
                      f"(model, parameters, factors, design, software)</summary>{cond.conditions_block(sf, units)}"
                      "</details>")
        page.intro = (meta + answer_block(sf, units) + desc + conditions + cond.glossary(sf, folded=True)
                      + summary(sf, units))

    def profiler() -> None:
        from doe.report.profiler import profiler_html

        head = headline_surrogate(sf)
        sec = page.section("prediction-profiler", "Prediction profiler")  # the widget itself is #profiler
        r = fs.roles(head.factors, sf.solve_for, sf.side, sf.tune)
        note = f"Surrogate: {cond.surrogate_text(head)}."
        if sf.refined is not None:
            note += " It is the refined headline surrogate (surrogate.json), as everywhere on this page but in the paper's method."
        sec.parts.append(profiler_html(head, sf.target, r.solve, r.side, sf.design, note=note))

    # the page's parts in order, listed first so that the progress bar knows how many there are
    parts = [intro]
    if sf.has_surface:
        from doe.report.sections_multi import multi_section

        parts += [profiler, lambda: surface_section(page, sf, units, headline_surrogate(sf))]
        if sf.refined is not None and sf.limits is not None and sf.solve_for:
            parts += [lambda: refined_section(page, sf, units), lambda: paper_section(page, sf, units)]
        parts += [lambda: diagnostics_section(page, sf, units),
                  lambda: multi_section(page, sf, units)]  # [[constraints]], [[desirability]]
    from doe.report.sections import model_sections

    # the sections the folder's model declares, in its order
    parts += [functools.partial(section.render, page, sf, units) for section in model_sections(sf)]
    if sf.workspace_images:
        parts.append(lambda: workspace_section(page, sf))
    if sf.results is not None:
        parts.append(lambda: campaign_section(page, sf, units))
    bar = PhaseProgress(progress, "report", len(parts) + 1, unit="steps").start()
    for part in parts:
        part()
        bar.step()
    if drawn is not None:
        drawn.extend(page.figures)
    if keys is not None:
        keys.update(page.keys)
    html = page.render().replace("</body>", cond.readme_appendix(sf) + "</body>", 1)  # waits for the saves
    bar.step()
    return html
