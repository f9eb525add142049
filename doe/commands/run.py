"""``doe run STUDY.toml``: design, simulations, fit, limit checks and report, crash-safe."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from doe.cli_values import fmt
from doe.errors import HobmError
from doe.execution import EXECUTORS


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name, help="run a study: design, simulations, surrogate, report",
        description="Run a study into its output folder. Runs already in the folder's result "
                    "store (runs.sqlite) are not simulated again, so an interrupted run is "
                    "resumed by running the same command.")
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: the study's [study] output)")
    p.add_argument("--workers", type=int, default=None,
                   help="simulation threads (default: [execution] workers, else all cores)")
    p.add_argument("--executor", choices=EXECUTORS, default=None,
                   help="what runs the simulations: local threads or a Dask cluster "
                        "(default: [execution] executor, else local)")
    p.add_argument("--backend", choices=EXECUTORS, default=None,
                   help="old name of --executor")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786 (with --executor dask)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-report", dest="report", action="store_false",
                   help="write the tables, the surrogate and the workspace maps but draw no report "
                        "(`doe report DIR` draws it later from the same files)")
    p.add_argument("--svg", action="store_true", default=None,
                   help="write each figure and workspace map as SVG too, beside its PNG "
                        "(default: the study's [report] svg)")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty folder that is not a hobm-doe folder, beside its files "
                        "(none of them is replaced or deleted)")
    p.set_defaults(func=run)


class ProgressBar:
    """A one-line progress bar on a terminal stream: runs done, rate and time left."""

    def __init__(self, stream=None, min_interval: float = 0.1):
        self.stream = stream if stream is not None else sys.stderr
        self.min_interval = min_interval
        self._last = 0.0
        self._width = 0

    def _tty(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def __call__(self, ev) -> None:
        now = time.monotonic()
        final = ev.done >= ev.total
        if not final and not self._tty():
            return  # a log file gets one line per phase, not a stream of redraws
        if not final and ev.done and now - self._last < self.min_interval:
            return
        self._last = now
        frac = ev.done / ev.total if ev.total else 1.0
        bar = "#" * int(24 * frac) + "-" * (24 - int(24 * frac))
        rate = ev.done / ev.elapsed if ev.elapsed > 0 else 0.0
        eta = (ev.total - ev.done) / rate if rate > 0 else float("nan")
        eta_s = "--:--" if eta != eta else f"{int(eta) // 60:02d}:{int(eta) % 60:02d}"
        # a limit point is a root search; a phase that simulates nothing names its own steps
        unit = getattr(ev, "unit", "") or ("points" if ev.phase == "limit" else "runs")
        name = getattr(ev, "label", "") or ev.phase
        line = (f"{name:>10} [{bar}] {ev.done}/{ev.total} {unit}  {rate:7.1f} {unit}/s  "
                f"{'done in ' + format(ev.elapsed, '.1f') + ' s' if final else 'ETA ' + eta_s}")
        pad = " " * max(0, self._width - len(line))  # covers the rest of a longer line redrawn here
        self._width = 0 if final else len(line)  # a closing line ends with a newline: nothing to cover
        self.stream.write("\r" + line + pad + ("\n" if final else ""))
        self.stream.flush()


def run(args: argparse.Namespace) -> int:
    from doe.pipeline import run_study

    if args.executor is not None and args.backend is not None:
        raise HobmError("--backend is the old name of --executor; give only --executor")
    progress = None if args.quiet else ProgressBar()
    executor = args.executor if args.executor is not None else args.backend
    s = run_study(args.study, out=args.out, workers=args.workers, executor=executor,
                  scheduler=args.scheduler, progress=progress, force=args.force,
                  report=args.report, svg=getattr(args, "svg", None))
    t = s.timings
    print(f"{s.out}: {s.runs_total} design runs, {s.runs_simulated} simulated now, "
          f"{len(s.runs_failed)} failed; {fmt(t['total'], '.1f')} s on {t['workers']} worker(s) "
          f"({t['executor']})")
    for f in s.runs_failed[:20]:
        print(f"  run {f['run_id']} failed: {f['reason']}")
    if len(s.runs_failed) > 20:
        print(f"  ... and {len(s.runs_failed) - 20} more (see results.csv)")
    for note in t["notes"]:
        print(f"  note: {note}")
    if s.fit_error:
        shown = "results.csv and report.html show" if (s.out / "report.html").is_file() else "results.csv shows"
        print(f"doe run: error: {s.fit_error}; {shown} every run and why it failed", file=sys.stderr)
        return 1
    answer = s.answer or {}
    for line in answer.get("lines", ()):
        print(line)
    report = s.out / "report.html"
    if report.is_file():
        print(f"report: {report}")
    if answer.get("verified") is False:
        print(f"doe run: warning: {answer.get('warning')}; exit code {EXIT_UNVERIFIED}", file=sys.stderr)
        return EXIT_UNVERIFIED
    return 0


#: ``doe run``'s exit code when refinement ended without its limit verified (everything is written)
EXIT_UNVERIFIED = 3
