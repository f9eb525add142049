"""Open an HTML file in headless Chromium: screenshot, console messages, broken images.

Driven with plain subprocess calls (no browser-automation package): one run of
Chromium opens a copy of the page with a probe script that records images that
failed to decode and any error event, including failed resource loads; it takes
the screenshot with logging on (any ``CONSOLE`` line is a message from the page,
which has no scripts of its own, or the probe's echo of one) and dumps the DOM the
probe wrote its findings into.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--hide-scrollbars"]

PROBE = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push(
  e.target && e.target.tagName ? 'load failed: ' + e.target.tagName + ' ' + (e.target.src || e.target.href || '')
  : 'error: ' + e.message), true);
for (const level of ['error', 'warn']) {
  const orig = console[level];
  console[level] = (...a) => { window.__errors.push(level + ': ' + a.join(' ')); orig.apply(console, a); };
}
window.addEventListener('load', () => {
  const imgs = [...document.images];
  const broken = imgs.filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt || i.src.slice(0, 60));
  // an image wider than the box it sits in, or drawn out of its own proportions
  const overflow = imgs.filter(i => {
    const r = i.getBoundingClientRect(), c = i.parentElement.getBoundingClientRect();
    const squashed = i.naturalWidth > 0 && Math.abs(r.height / r.width - i.naturalHeight / i.naturalWidth) > 0.02 * i.naturalHeight / i.naturalWidth;
    return r.left < c.left - 1 || r.right > c.right + 1 || r.right > document.documentElement.clientWidth + 1 || squashed;
  }).map(i => (i.alt || '').slice(0, 60));
  const probe = document.createElement('pre');
  probe.id = '__probe';
  probe.textContent = JSON.stringify({images: imgs.length, broken: broken, overflow: overflow, errors: window.__errors});
  document.body.appendChild(probe);
});
</script>"""


def executable() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class PageCheck:
    images: int
    broken: list[str]
    errors: list[str]
    #: images wider than their container or the window, or drawn out of proportion
    overflow: list[str]
    console: list[str]
    screenshot: Path
    #: the page's DOM after loading (what a script on it could have changed, e.g. the title)
    dom: str = ""


def check_page(html_path: Path, workdir: Path, timeout: float = 60.0) -> PageCheck:
    """Open ``html_path`` (file://) in headless Chromium and report what a reader would hit."""
    exe = executable()
    workdir.mkdir(parents=True, exist_ok=True)
    shot = workdir / "report.png"
    # the probed copy sits beside the page, so that its relative links resolve as the page's do
    probed = html_path.resolve().with_name(f".{html_path.stem}.probed.html")
    text = html_path.read_text(encoding="utf-8")
    probed.write_text(re.sub(r"<head>", "<head>" + PROBE, text, count=1), encoding="utf-8")
    try:
        run = subprocess.run(
            [exe, *FLAGS, f"--user-data-dir={workdir / 'profile'}", "--enable-logging=stderr", "--v=0",
             "--virtual-time-budget=10000", f"--screenshot={shot}", "--window-size=1280,4000", "--dump-dom",
             probed.as_uri()],
            capture_output=True, text=True, timeout=timeout)
    finally:
        probed.unlink(missing_ok=True)
    console = [ln for ln in run.stderr.splitlines() if "CONSOLE" in ln]
    m = re.search(r'<pre id="__probe">(.*?)</pre>', run.stdout, re.S)
    if not m:
        raise AssertionError(f"probe did not run; chromium stderr: {run.stderr[-2000:]}")
    raw = m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    info = json.loads(raw)
    return PageCheck(info["images"], info["broken"], info["errors"], info["overflow"], console, shot, run.stdout)


#: appended before </body>: sets every profiler slider to each setting in turn and records the readouts
MOVE = """<script>
window.addEventListener('load', () => {
  const settings = %s, out = [];
  for (const s of settings) {
    const used = {};
    const sel = (id, v) => { const e = document.getElementById(id); if (e && v !== undefined) { e.value = v; e.dispatchEvent(new Event('change')); } };
    sel('profiler-level', s.__level); sel('profiler-kind', s.__kind);
    document.querySelectorAll('#profiler input[type=range]').forEach(el => {
      el.value = s[el.dataset.factor]; el.dispatchEvent(new Event('input'));
      used[el.dataset.factor] = parseFloat(el.value);  // snapped to the slider's step
    });
    const txt = id => { const e = document.getElementById(id); return e ? e.textContent : null; };
    out.push({x: used, y: txt('profiler-prediction'), lo: txt('profiler-lower'), hi: txt('profiler-upper'),
              limit: txt('profiler-limit'), status: txt('profiler-limit-status'),
              conservative: txt('profiler-limit-conservative'), safe: txt('profiler-limit-safe'),
              raw: window.profilerState ? JSON.parse(JSON.stringify(window.profilerState, (k, v) =>
                typeof v === 'number' && !isFinite(v) ? null : v)) : null});
  }
  const pre = document.createElement('pre'); pre.id = '__moved'; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def move_sliders(page: str, settings: list[dict], workdir: Path, timeout: float = 120.0) -> list[dict]:
    """The profiler's readouts after its sliders are set to each of ``settings`` (factor -> value) in turn.

    Each entry: ``x`` (the slider values the page used, snapped to their step),
    ``y``, ``lo``, ``hi`` (prediction and interval as shown), ``limit`` and
    ``status`` (None when the page shows no limit).
    """
    workdir.mkdir(parents=True, exist_ok=True)
    probed = workdir / "moved.html"
    probed.write_text(page.replace("</body>", MOVE % json.dumps(settings) + "</body>", 1), encoding="utf-8")
    run = subprocess.run([executable(), *FLAGS, f"--user-data-dir={workdir / 'prof'}",
                          "--virtual-time-budget=10000", "--dump-dom", probed.resolve().as_uri()],
                         capture_output=True, text=True, timeout=timeout)
    m = re.search(r'<pre id="__moved">(.*?)</pre>', run.stdout, re.S)
    if not m:
        raise AssertionError(f"the slider script did not run; chromium stderr: {run.stderr[-2000:]}")
    return json.loads(m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">")
                      .replace("&amp;", "&"))


#: appended before </body>: where each element of ``ids`` lies on the page, as laid out at load
PLACE = """<script>
window.addEventListener('load', () => {
  const out = {width: window.innerWidth, height: window.innerHeight, ids: {}};
  for (const id of %s) {
    const e = document.getElementById(id);
    if (!e) { out.ids[id] = null; continue; }
    const r = e.getBoundingClientRect();
    out.ids[id] = {top: r.top + window.scrollY, bottom: r.bottom + window.scrollY, left: r.left, right: r.right,
                   visible: e.checkVisibility() && r.width > 0 && r.height > 0, text: e.textContent};
  }
  const pre = document.createElement('pre'); pre.id = '__placed'; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def first_screen(html_path: Path, ids: list[str], workdir: Path, width: int = 1366, height: int = 768,
                 timeout: float = 120.0) -> dict:
    """Where the elements ``ids`` of ``html_path`` lie when Chromium opens it in a ``width`` x ``height`` window.

    ``{"width", "height"}`` the viewport Chromium laid the page out in, and ``{"ids": {id: {"top",
    "bottom", "left", "right", "visible", "text"}}}`` (page coordinates [px]; None for an id the page
    lacks); an element is visible on the first screen when it is ``visible`` with ``bottom <= height``
    and ``right <= width``.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    probed = workdir / "placed.html"
    page = html_path.read_text(encoding="utf-8")
    probed.write_text(page.replace("</body>", PLACE % json.dumps(ids) + "</body>", 1), encoding="utf-8")
    run = subprocess.run([executable(), *FLAGS, f"--user-data-dir={workdir / 'place'}",
                          f"--window-size={width},{height}", "--virtual-time-budget=10000", "--dump-dom",
                          probed.resolve().as_uri()], capture_output=True, text=True, timeout=timeout)
    m = re.search(r'<pre id="__placed">(.*?)</pre>', run.stdout, re.S)
    if not m:
        raise AssertionError(f"the placing script did not run; chromium stderr: {run.stderr[-2000:]}")
    return json.loads(m.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">")
                      .replace("&amp;", "&"))
