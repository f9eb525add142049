"""A self-contained HTML page: inline CSS, figures embedded as base64 PNG.

Nothing on the page points outside it, so ``report.html`` opens offline and
can be mailed as one file.
"""

from __future__ import annotations

import base64
import html
import math
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from doe.report._style import save_async

CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1.5em;color:#222;line-height:1.45}
h1{font-size:1.7em;margin-bottom:.2em}h2{font-size:1.3em;border-bottom:2px solid #ddd;padding-bottom:.2em;
margin-top:2em}h3{font-size:1.08em;margin-top:1.4em}
.summary{background:#f4f7fb;border-left:4px solid #2c6fbb;padding:.8em 1.2em;margin:1em 0}
.summary li{margin:.25em 0}.warn{color:#a33}
figure{margin:1.2em 0;text-align:center}figure img{max-width:100%;height:auto;border:1px solid #eee;box-sizing:border-box}
figcaption{font-size:.9em;color:#444;margin-top:.3em;text-align:left}
table{border-collapse:collapse;font-size:.85em;margin:.8em 0}
th,td{border:1px solid #ccc;padding:.2em .55em;text-align:right}th{background:#f0f0f0}
td.text,th.text{text-align:left}tr.failed td{background:#fdecec}
.scroll{max-height:30em;overflow:auto;display:inline-block;max-width:100%}
.tablebox{overflow-x:auto;max-width:100%}
nav ul{columns:2;font-size:.92em}.meta{color:#555;font-size:.9em}
.conditions table{font-size:.85em;width:100%}.conditions th{width:13em;vertical-align:top}
.conditions td{text-align:left}.doc{color:#666;font-size:.92em}
.glossary{font-size:.86em;margin:.6em 0}.glossary dl{display:grid;grid-template-columns:max-content 1fr;gap:.15em 1em;margin:.4em 0}
.glossary dt{font-weight:bold}.glossary dd{margin:0}
div.readme{text-align:left;font-size:.85em;background:#fafafa;padding:.2em .9em}div.readme table{font-size:.95em}
div.readme pre{white-space:pre-wrap}
.prof-grid{display:flex;flex-wrap:wrap;gap:.4em}.prof-cell{text-align:center;font-size:.85em}
.prof-cell svg{display:block;margin:0 auto}.prof-cell input{width:200px}.profiler select{font-size:.9em}
abbr[title]{text-decoration:underline dotted;cursor:help}
.answer{background:#f3faf4;border-left:4px solid #1a7f37;padding:.5em 1.2em;margin:.6em 0}
.answer h2{margin-top:.2em}.answer .big{font-size:1.25em}.answer .safe{color:#555;font-weight:normal}
.answer p{margin:.35em 0}.conditions-fold>summary,.glossary>summary{cursor:pointer;font-weight:bold}
"""

#: significant digits of numbers in the report's tables (tests read them back)
DIGITS = 6


def esc(value) -> str:
    """``value`` as text that is safe in HTML element content and in quoted attribute values.

    The one escaping function of the report: every text that did not come
    from the report's own code (study name, description, units, factor and
    response names, failure reasons, anything read from a results folder) goes
    through it before it enters the page, so a name like
    ``<img src=x onerror=...>`` is shown, never run. ``&``, ``<``, ``>``, ``"``
    and ``'`` become character references.
    """
    return html.escape(str(value), quote=True)


def fmt(v) -> str:
    """A table cell: numbers to :data:`DIGITS` significant digits, text escaped."""
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        if math.isnan(v):
            return "–"
        return f"{float(v):.{DIGITS}g}"
    return esc(v)


def table(df: pd.DataFrame, *, table_id: str, caption: str = "", index: bool = False,
          row_class=None, scroll: bool = False) -> str:
    """An HTML table of ``df`` with an id the tests and readers can refer to."""
    if index:
        df = df.reset_index()
    cols = list(df.columns)
    numeric = {c: pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c]) for c in cols}
    head = "".join(f'<th class="{"" if numeric[c] else "text"}">{esc(str(c))}</th>' for c in cols)
    rows = []
    for _, r in df.iterrows():
        cls = f' class="{esc(row_class(r))}"' if row_class and row_class(r) else ""
        cells = "".join(f'<td class="{"" if numeric[c] else "text"}">{fmt(r[c])}</td>' for c in cols)
        rows.append(f"<tr{cls}>{cells}</tr>")
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    t = f'<table id="{esc(table_id)}">{cap}<thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>'
    # a wide table scrolls sideways inside its own box instead of running off the page
    return f'<div class="scroll">{t}</div>' if scroll else f'<div class="tablebox">{t}</div>'


@dataclass
class Section:
    id: str
    title: str
    parts: list[str] = field(default_factory=list)


@dataclass
class Page:
    """The report being assembled; figures are written to ``figures_dir`` as they are added."""

    title: str
    figures_dir: Path
    intro: str = ""
    sections: list[Section] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    #: ``reuse(name, key)``: the PNG bytes of figure ``name`` if its files are current under ``key``, else None
    reuse: Callable[[str, str], bytes | None] | None = None
    #: figure name -> the key it was drawn (or kept) under, for the figures given one
    keys: dict[str, str] = field(default_factory=dict)
    #: names of the figures kept from an earlier report (not drawn again)
    kept: list[str] = field(default_factory=list)
    #: save an SVG copy of each figure drawn beside its PNG (``[report] svg``, ``--svg``)
    svg: bool = False

    def section(self, id: str, title: str) -> Section:
        s = Section(id, title)
        self.sections.append(s)
        return s

    def figure(self, sec: Section, name: str, fig: Figure | Callable[[], Figure], caption: str,
               key: str | None = None) -> None:
        """Save ``fig`` as PNG (and SVG when :attr:`svg`) and embed the PNG in ``sec``.

        ``fig`` may be a function drawing the figure; with a ``key`` (what the
        figure is made from, :func:`doe.report.figure_keys.figure_key`) it is called
        only when :attr:`reuse` finds no current copy under that key, and the
        figure's files are otherwise kept as they are. The save may run in a
        worker process (:func:`doe.report._style.parallel_saves`); the PNG is
        embedded when the page is rendered.
        """
        if key is not None:
            self.keys[name] = key
            png_bytes = self.reuse(name, key) if self.reuse is not None else None
            if png_bytes is not None:
                done: Future = Future()
                done.set_result(png_bytes)
                self.figures.append(name)
                self.kept.append(name)
                sec.parts.append(_Figure(name, caption, done, self.svg))
                return
        if callable(fig) and not isinstance(fig, Figure):
            fig = fig()
        png = save_async(fig, self.figures_dir, name, svg=self.svg)
        self.figures.append(name)
        sec.parts.append(_Figure(name, caption, png, self.svg))

    def render(self) -> str:
        """The page as HTML (waits for figures still being saved)."""
        toc = "".join(f'<li><a href="#{esc(s.id)}">{esc(s.title)}</a></li>' for s in self.sections)
        body = "".join(
            f'<section id="{esc(s.id)}"><h2>{esc(s.title)}</h2>{"".join(map(str, s.parts))}</section>'
            for s in self.sections
        )
        return (
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(self.title)}</title><link rel=\"icon\" href=\"data:,\"><style>{CSS}</style></head>"
            f"<body><h1>{esc(self.title)}</h1>{self.intro}<nav><ul>{toc}</ul></nav>{body}</body></html>\n"
        )


@dataclass
class _Figure:
    """A figure of the page whose PNG may still be being saved (a future of its bytes)."""

    name: str
    caption: str
    png: object
    svg: bool = False

    def __str__(self) -> str:
        b64 = base64.b64encode(self.png.result()).decode("ascii")
        name, caption = esc(self.name), esc(self.caption)
        return (f'<figure id="fig-{name}"><img alt="{caption}" '
                f'src="data:image/png;base64,{b64}"><figcaption><b>{name}</b> '
                f"(figures/{name}.png{', .svg' if self.svg else ''}): {caption}</figcaption></figure>")


def p(text: str) -> str:
    return f"<p>{esc(text)}</p>"
