"""The workspace analysis of a model's task (paper §3) and ``workspace/workspace.json``."""

from __future__ import annotations

from pathlib import Path

from doe.folder.atomic import write_json


def analyse_workspace(task, **options):
    """:func:`sim_backend.workspace.analyse_workspace` (imported when a model has a task)."""
    from sim_backend.workspace import analyse_workspace as analyse

    return analyse(task, **options)


def write_workspace_json(analysis, folder) -> Path:
    """Write ``folder/workspace.json`` (the analysis' summary; docs/outputs.md)."""
    folder = Path(folder)
    return write_json(analysis.summary(), folder / "workspace.json")
