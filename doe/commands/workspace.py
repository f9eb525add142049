"""``doe workspace STUDY.toml [--out DIR]``: cooperative-workspace maps and margins of a study's task.

Writes ``workspace_top.png`` (x-y at the task height) and
``workspace_side.png`` (the r-z section through the HOBM column towards the
LWR), and their ``.svg`` with ``--svg`` or the study's ``[report] svg``, into
``workspace/`` of the study's output folder, where ``doe report``
finds them (or into ``--out``), and prints the smallest HOBM
and LWR singularity margins and where they occur, the flagged stretches of the
path, the workspace areas, the best HOBM column placement and its gain over the
task's own column, and whether ``doe run`` would accept the path.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from doe.cli_values import fmt
from doe.errors import ParameterError, StudyError, loaded_user_errors


def add_parser(sub, name: str) -> argparse.ArgumentParser:
    p = sub.add_parser(
        name,
        help="draw the cooperative workspace of a study's task and print its singularity margins",
        # the docstring's reST markup (``code``, :func:) is not for a terminal
        description=re.sub(r":\w+:`([^`]*)`", r"\1", __doc__.split("\n\n")[0]).replace("``", "").rstrip(".") + ".",
    )
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument("--out", type=Path, metavar="DIR", help="folder for the maps (default: OUTPUT/workspace of the study)")
    p.add_argument("--hobm-min-margin", type=float, default=None, metavar="M",
                   help="smallest allowed HOBM |sin(phi2)| (default 0.1)")
    p.add_argument("--lwr-min-margin", type=float, default=None, metavar="M",
                   help="smallest allowed LWR inverse condition number (default 0.02)")
    p.add_argument("--objective", choices=("margin", "area"), default="margin",
                   help="column placement: maximise the path's smallest HOBM margin (default) "
                        "or the usable cooperative area at the task height")
    p.add_argument("--seed", type=int, default=0, help="seed of the placement optimiser (default 0)")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty folder that is not a hobm-doe folder, beside its files "
                        "(none of them is replaced or deleted)")
    p.add_argument("--svg", action="store_true",
                   help="write each map as SVG too, beside its PNG (default: the study's [report] svg)")
    p.set_defaults(func=run)
    return p


def task_of(study) -> dict:
    """The cooperative task of a loaded study, from its backend's ``task(prepared)``."""
    from sim_backend.model import CAPABILITIES
    from sim_backend.registry import get_backend

    backend = get_backend(study.model)
    if "task" not in backend.capabilities:
        raise StudyError(study.path, "study.model",
                         f"model {study.model!r} cannot {CAPABILITIES['task']}")
    return backend.task(backend.prepare(study.fixed))


def run(args) -> int:
    from doe.report.fig_workspace import write_workspace_maps
    from doe.campaign.workspace import cache_key, cached_maps, maps_key, write_workspace_json
    from doe.study import load_study
    from sim_backend import workspace as ws
    from surrogate.units import display_unit as shown

    for opt, v in (("--hobm-min-margin", args.hobm_min_margin), ("--lwr-min-margin", args.lwr_min_margin)):
        if v is not None and not 0.0 <= v < 1.0:
            raise ParameterError(f"{opt} must be in [0, 1), got {v:g}")
    hmin = ws.HOBM_MIN_MARGIN if args.hobm_min_margin is None else args.hobm_min_margin
    lmin = ws.LWR_MIN_MARGIN if args.lwr_min_margin is None else args.lwr_min_margin

    study = load_study(args.study)
    task = ws.CooperativeTask.from_dict(task_of(study))
    if args.objective == "area" and task.lwr is None:
        raise ParameterError("--objective area needs a task with an LWR; this model's task has none")
    from doe.campaign.workspace import analyse_workspace

    # the same geometry, thresholds, objective and seed analysed before are read from the user's cache
    analysis = analyse_workspace(task, hobm_min_margin=hmin, lwr_min_margin=lmin,
                                 objective=args.objective, seed=args.seed)
    from doe.folder.claim import claim_folder, open_session, release_folder
    from doe.folder.manifest import MANIFEST_NAME, Manifest

    # the folder is taken only once the analysis is made: a refused study leaves none
    if args.out is not None:
        root = out = claim_folder(args.out, force=args.force,
                                  names=("workspace_*.png", "workspace_*.svg", "workspace.json", MANIFEST_NAME))
    else:
        root = claim_folder(study.output, force=args.force, names=("workspace/*", MANIFEST_NAME))
        out = root / "workspace"
    open_session(root)
    svg = bool(getattr(args, "svg", False)) or study.report.svg
    # maps of the same analysis drawn before, for any folder, are copied from the user's cache
    key = maps_key(cache_key(task, hobm_min_margin=hmin, lwr_min_margin=lmin, objective=args.objective,
                             seed=args.seed), svg)
    maps, _ = cached_maps(key, out, lambda: write_workspace_maps(analysis, out, svg=svg))
    written = [*maps, write_workspace_json(analysis, out)]
    man = Manifest(root)  # of no study: the next doe run makes its own maps over these
    for p in written:
        man.record(Path(p).relative_to(root).as_posix(), "doe workspace")
    # SVGs of an earlier call that this one did not ask for go: none is left looking current
    maps = ("workspace_*.png", "workspace_*.svg") if args.out is not None else \
        ("workspace/workspace_*.png", "workspace/workspace_*.svg")
    man.remove_stale(keep={Path(p).relative_to(root).as_posix() for p in written}, patterns=maps)
    man.save()
    release_folder(root)
    margins, maps, placement = analysis.margins, analysis.maps, analysis.placement

    h = task.hobm
    print(f"study {study.name}: model {study.model}, {task.t.size} path points, "
          f"t = {task.t[0]:.3f} to {task.t[-1]:.3f} s")
    print(f"HOBM: column {fmt(h.base)} m, l1 = {h.l1:.3f} m, l2 = {h.l2:.3f} m, elbow {h.elbow}, "
          f"z {h.z_range[0]:.3f} to {h.z_range[1]:.3f} m")
    if margins.hobm_min == margins.hobm_min:
        print(f"HOBM min |sin(phi2)| = {margins.hobm_min:.3f} at t = {margins.hobm_min_time:.3f} s, "
              f"position {fmt(margins.hobm_min_xyz)} m (threshold {hmin:g})")
    else:
        print("HOBM min |sin(phi2)|: no path point inside the HOBM's workspace")
    if task.lwr is None:
        print("LWR: none in this task")
    elif margins.lwr_min == margins.lwr_min:
        print(f"LWR base {fmt(task.lwr.base)} m, yaw {task.lwr.yaw:.3f} rad")
        print(f"LWR min inverse condition number = {margins.lwr_min:.3f} at t = {margins.lwr_min_time:.3f} s, "
              f"position {fmt(margins.lwr_min_xyz)} m (threshold {lmin:g})")
    else:
        print(f"LWR base {fmt(task.lwr.base)} m, yaw {task.lwr.yaw:.3f} rad")
        print("LWR min inverse condition number: the LWR reaches no path point")
    if margins.segments:
        print("flagged segments:")
        for s in margins.segments:
            what = "outside its workspace" if s.kind == "outside" else f"margin down to {s.worst:.3f}"
            print(f"  {s.machine} {s.kind}: t = {s.t_start:.3f} to {s.t_end:.3f} s, {what}")
    else:
        print("flagged segments: none")
    m2 = shown("m^2")
    areas = f"cooperative workspace at z = {maps.z:.3f} m: {maps.coop_area:.3f} {m2}, " \
            f"{maps.usable_area:.3f} {m2} with |sin(phi2)| >= {hmin:g} (HOBM annulus {maps.hobm_area:.3f} {m2}"
    if maps.lwr_area is not None:
        areas += f", LWR slice {maps.lwr_area:.3f} {m2}"
    print(areas + ")")
    p = placement
    unit = "" if p.unit == "-" else f" {shown(p.unit)}"
    what = "smallest |sin(phi2)| on the path" if p.objective == "margin" else "usable cooperative area"
    print(f"column placement ({what}): naive (the task's column) {fmt(p.naive_base)} m -> "
          f"{p.naive_value:.3f}{unit}; best {fmt(p.best_base)} m -> {p.best_value:.3f}{unit}; "
          f"gain {p.gain:+.3f}{unit}" + ("" if p.success else " (no feasible placement found)"))
    try:
        # the analysis' margins are check_task's (same task and thresholds): only a refusal needs its words
        if not margins.ok:
            ws.check_task(task, hobm_min_margin=hmin, lwr_min_margin=lmin)
        print("doe run: the path is accepted")
    except loaded_user_errors() as exc:
        print(f"doe run: the path is refused: {exc}")
    for name in ("workspace_top", "workspace_side"):
        print(f"wrote {out / name}.png" + (", .svg" if svg else ""))
    print(f"wrote {out / 'workspace.json'}")
    return 0
