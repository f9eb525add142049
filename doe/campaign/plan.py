"""A study validated against its model, with its design: what ``doe design`` makes and ``doe run`` runs.

:func:`prepare_design` loads the study (if given a file), prepares the model
with the fixed parameters, checks the task against the workspace (models with
the ``task`` capability), makes the design and checks it against the physical
domain and the size one run may take. It writes nothing: a mistake is
refused before any folder exists.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from doe.design import check_domain, design_blocks, design_table, make_design, points_for_model, to_natural
from doe.errors import ParameterError, StudyError, TrajectoryError
from doe.folder.keys import code_version, content_key
from doe.folder.manifest import Manifest
from doe.folder.atomic import write_csv
from doe.study import Study, load_study


@dataclass(frozen=True)
class Plan:
    """A validated study with its prepared model and design (nothing written yet).

    Attributes
    ----------
    study : Study
    backend : sim_backend.model.Model
    prepared : sim_backend.model.Prepared
    fingerprint : str
    coded, natural : DataFrame of shape (n_runs, n_factors)
    table : DataFrame
        The ``design.csv`` table.
    keys : dict of str to str
        Content keys (:func:`doe.folder.keys.content_key`) of ``"design.csv"`` and,
        for a model with a task, of the workspace analysis (``"workspace"``).
    task : dict or None
        The model's task (models with the ``task`` capability).
    margins : sim_backend.workspace.TaskMargins or None
        The path's margins found by the task check (None when the check was
        skipped), reused by the workspace analysis.
    """

    study: Study
    backend: Any
    prepared: Any
    fingerprint: str
    coded: pd.DataFrame
    natural: pd.DataFrame
    table: pd.DataFrame
    keys: dict = field(default_factory=dict)
    task: Any = None
    margins: Any = None

    def write_design(self, out) -> Path:
        """Write ``design.csv`` into ``out`` (created if needed) and return its path."""
        return write_csv(self.table, Path(out) / "design.csv")

    @property
    def points(self) -> list[dict]:
        """The design runs as model parameter -> value, in run order."""
        return points_for_model(self.natural, self.study.factors)


def prepare_design(study, backend=None, reuse: Manifest | None = None) -> Plan:
    """Validate ``study`` against its model and make its design; write nothing.

    Parameters
    ----------
    study : Study or str or Path
        A loaded study or a study file.
    backend : sim_backend.model.Model, optional
        Default: ``sim_backend.registry.get_backend(study.model)``.
    reuse : doe.folder.manifest.Manifest, optional
        The manifest of the folder the study will run in (only read): a
        ``design.csv`` current under the design's key is read back instead of
        made again (bit for bit), and the task check is skipped while
        ``workspace/workspace.json`` is current under the workspace key (it was
        made from this same task, which passed the check then).

    Raises
    ------
    HobmError
        A bad study (StudyError), fixed parameters the model refuses
        (ParameterError), a task outside the workspace (TrajectoryError), a design
        leaving the physical domain (DesignError).
    """
    if not isinstance(study, Study):
        study = load_study(study, backend=backend)
    if backend is None:
        from sim_backend.registry import get_backend

        backend = get_backend(study.model)
    keys: dict[str, str] = {}
    task = margins = None
    try:
        prepared = backend.prepare(dict(study.fixed))
        if "task" in backend.capabilities:
            # the HOBM and the LWR must both follow the path (paper §3): refuse it here
            task = backend.task(prepared)
            keys["workspace"] = workspace_key(task, study.seed)
            if reuse is None or not reuse.is_current("workspace/workspace.json", keys["workspace"]):
                from doe.campaign.workspace import checked_margins

                # margins of this geometry in the user's cache, if they pass; else computed (and refused)
                margins = checked_margins(task, study.seed)
    except ParameterError as exc:
        raise study_error(study, backend, exc) from None
    except TrajectoryError as exc:
        raise StudyError(study.path, "trajectory", str(exc)) from None
    keys["design.csv"] = design_key(study)
    coded = None
    if reuse is not None and reuse.is_current("design.csv", keys["design.csv"]):
        coded = _coded_from_table(reuse.folder / "design.csv", study.factors)
    if coded is None:
        try:
            coded = make_design(study.design, study.factors, study.seed)
        except MemoryError:
            raise StudyError(study.path, "design", "the design does not fit in this machine's memory; "
                                                   "use fewer runs (see [execution] max_runs)") from None
    natural = to_natural(coded, study.factors)
    check_domain(natural, study.factors, backend.parameters, study.design, study.path)
    # a run whose time history cannot be held is refused now, not stored as failed later
    try:
        backend.check_run_sizes(prepared, points_for_model(natural, study.factors))
    except ParameterError as exc:
        raise study_error(study, backend, exc) from None
    return Plan(study, backend, prepared, backend.fingerprint(prepared), coded, natural,
                design_table(coded, study.factors, design_blocks(study.design, len(study.factors))),
                keys, task, margins)


def design_key(study: Study) -> str:
    """Content key of ``design.csv``: the design table of the study, its factors, seed and the code."""
    sd = study.to_dict()
    return content_key("design", sd["design"], sd["factors"], study.seed, code_version(),
                       package_version("pyDOE3"))


def workspace_key(task, seed: int) -> str:
    """Content key of the workspace analysis of ``task`` with placement ``seed``.

    The analysis (``workspace.json``) and the maps drawn from it depend on the
    task's geometry (path, HOBM and LWR), the placement seed and the code, not
    on the design.
    """
    return content_key("workspace", task, int(seed), code_version())


def package_version(name: str) -> str:
    """The installed version of distribution ``name`` (``"none"`` when it is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return "none"


def _coded_from_table(path: Path, factors) -> pd.DataFrame | None:
    """The coded design read back from a current ``design.csv`` (floats round-trip exactly)."""
    try:
        table = pd.read_csv(path)
        coded = table[[f"{f.name}_coded" for f in factors]].to_numpy(dtype=float)
    except (OSError, ValueError, KeyError, pd.errors.ParserError):
        return None
    return pd.DataFrame(coded, columns=[f.name for f in factors])


def study_error(study: Study, backend, exc: ParameterError) -> StudyError:
    """A model's ParameterError said as a study-file error: the file and the key the value came from."""
    p = backend.parameters.get(exc.key) if exc.key else None
    if p is None:
        return StudyError(study.path, None, str(exc))
    factor = next((i for i, f in enumerate(study.factors) if f.parameter == exc.key), None)
    key = f"factors[{factor}]" if factor is not None and exc.key not in study.fixed else f"{p.section}.{exc.key}"
    return StudyError(study.path, key, exc.detail or str(exc))
