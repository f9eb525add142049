"""Check a written figure for what a reader sees: a decodable, non-blank PNG and SVG axis labels."""

from __future__ import annotations

import base64
import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from PIL import Image

SVG = "{http://www.w3.org/2000/svg}"


def png_pixels(data: bytes) -> np.ndarray:
    """RGB pixels of PNG bytes (fails on anything that does not decode as a PNG)."""
    im = Image.open(io.BytesIO(data))
    assert im.format == "PNG"
    im.load()
    return np.asarray(im.convert("RGB"))


def check_png(data: bytes, min_size=(500, 300)) -> tuple[int, int]:
    """A drawn figure: at least ``min_size`` pixels, many colours, ink on 1 %..95 % of it. Returns (w, h)."""
    px = png_pixels(data)
    h, w, _ = px.shape
    assert w >= min_size[0] and h >= min_size[1], (w, h)
    rgb = px.astype(np.uint32)
    # each colour as one 24-bit number: the same count as unique rows, without sorting rows
    colours = len(np.unique((rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]))
    assert colours >= 30, colours  # text antialiasing alone gives dozens: a blank or flat image has 1..2
    ink = float((px.min(axis=2) < 240).mean())
    assert 0.01 < ink < 0.95, ink
    return w, h


def svg_texts(path: Path) -> list[str]:
    """The text elements of a Matplotlib SVG (labels, titles, tick labels, legend entries)."""
    root = ET.parse(path).getroot()
    assert root.tag == SVG + "svg"
    assert float(root.get("width").removesuffix("pt")) > 100 and float(root.get("height").removesuffix("pt")) > 100
    return [e.text for e in root.iter(SVG + "text") if e.text]


def check_figure(folder: Path, name: str, labels, embedded: dict[str, str] | None = None) -> None:
    """figures/<name>.png is a real drawing, figures/<name>.svg names ``labels``, the page embeds the same PNG."""
    png = (folder / "figures" / f"{name}.png").read_bytes()
    size = check_png(png)
    texts = svg_texts(folder / "figures" / f"{name}.svg")
    for label in labels:
        assert any(label in t for t in texts), f"{name}.svg lacks {label!r}; has {texts[:20]}"
    if embedded is not None:
        raw = base64.b64decode(embedded[name].split(",", 1)[1])
        assert png_pixels(raw).shape[:2] == (size[1], size[0])
