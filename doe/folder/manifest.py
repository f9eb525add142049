"""The content-keyed manifest of a results folder: what each derived file was made from.

:class:`Manifest` (``<folder>/manifest.json``) records, for every derived
file, a key of what it was made from (:func:`doe.folder.keys.content_key` of
the study hash, the store's rows, the surrogate, the code, ...) and the file's size
and sha256 as written. :meth:`Manifest.is_fresh` says whether a file can be
reused; :meth:`Manifest.remove_stale` deletes derived files that were not made
from the current inputs, so that a changed study run in an old folder never
shows the old study's traces, surrogate or figures.

The file names a results folder may hold are listed in :data:`CAMPAIGN_OUTPUTS`
and :data:`REPORT_OUTPUTS` (glob patterns relative to the folder); only those,
and among them only the files the manifest records (hobm-doe wrote them), are
ever removed: ``runs.sqlite``, its lock and any file of the user's stay, even
one whose name matches.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
from pathlib import Path
from typing import Iterable, Mapping

from doe.folder.atomic import OutputError, guard_folder, remove_file, write_text_atomic

__all__ = ["Manifest", "MANIFEST_NAME", "CAMPAIGN_OUTPUTS", "MAP_OUTPUTS", "REPORT_OUTPUTS", "DERIVED_OUTPUTS",
           "FOLDER_FILES"]

MANIFEST_NAME = "manifest.json"
MANIFEST_FORMAT = "hobm-doe-manifest"

#: files ``doe run`` derives in a results folder (relative glob patterns)
CAMPAIGN_OUTPUTS: tuple[str, ...] = (
    "design.csv", "results.csv", "validation.csv", "limit_check.csv", "surrogate.json",
    "surrogate_quadratic.json", "surrogate_*.json", "refine.csv", "limits.csv", "verify.csv", "verify_jumps.csv", "study.json", "timings.json", "torques.csv", "lwr.xml", "traces/*.csv",
    "workspace/*.png", "workspace/*.svg", "workspace/*.json",
)
#: the workspace maps among them (drawn after the campaign, by ``doe.pipeline``)
MAP_OUTPUTS: tuple[str, ...] = ("workspace/*.png", "workspace/*.svg")
#: files ``doe report`` derives in a results folder
REPORT_OUTPUTS: tuple[str, ...] = ("report.html", "figures/*.png", "figures/*.svg")
#: every derived file of a results folder
DERIVED_OUTPUTS: tuple[str, ...] = CAMPAIGN_OUTPUTS + REPORT_OUTPUTS
#: every name hobm-doe writes in a results folder: the derived files, the store, its lock, the manifest
FOLDER_FILES: tuple[str, ...] = DERIVED_OUTPUTS + ("runs.sqlite", "runs.sqlite-*", "runs.lock", MANIFEST_NAME)


def _inside_name(name: str) -> bool:
    """Whether ``name`` names a file inside the folder: relative, ``/``-separated, no ``.``/``..`` parts."""
    return (not name.startswith("/") and "\\" not in name and "\0" not in name
            and all(p not in ("", ".", "..") for p in name.split("/")))


class Manifest:
    """``<folder>/manifest.json``: derived file -> key of what it was made from, and its study.

    One instance is one session of writing into the folder (a ``doe run``, a
    ``doe report``): every name :meth:`record`-ed or found :meth:`is_fresh` in
    it is *used*. Names are paths relative to the folder with ``/`` separators
    (``"surrogate.json"``, ``"traces/3.csv"``, ``"figures/limit_map.png"``).

    Each entry holds two things:

    * ``key``: a :func:`content_key` of what the file was made from; a file is
      reused only while its key is unchanged (:meth:`is_fresh`);
    * ``size``, ``mtime_ns`` and ``sha256`` of the file as written: a file is
      fresh only while its size and sha256 are unchanged;
    * ``study``: the study hash of the session that wrote it (or last reused it);
      :meth:`remove_foreign` removes every recorded derived file of another study, so that a changed study run in
      an old folder never shows the old study's files, even if it stops half-way.

    A file counts as fresh only if the manifest holds the same key for it *and*
    the file on disk has the size and sha256 recorded when it was written: a
    file replaced or edited by anything else is not reused. A
    missing or unreadable manifest is an empty one (nothing is fresh).
    :meth:`save` merges this session's changes into the file as it is on disk,
    so two sessions (a run and the report it builds) can share a folder.

    Parameters
    ----------
    folder : str or Path
        The results folder.
    study : str, optional
        Study hash recorded with every file this session records.

    Examples
    --------
    Reuse a figure while nothing it is drawn from changed::

        man = Manifest(out, study=study_hash)
        key = content_key(Path(out, "surrogate.json"), Path(out, "design.csv"), code_version())
        if not man.is_fresh("figures/limit_map.png", key):
            draw_and_save(...)
            man.record("figures/limit_map.png", key)
        man.remove_stale(patterns=REPORT_OUTPUTS)   # figures no longer drawn
        man.save()
    """

    def __init__(self, folder, study: str | None = None):
        # whatever opens a folder's manifest writes and deletes under it without following links
        self.folder = guard_folder(folder)
        self.path = self.folder / MANIFEST_NAME
        self.study = study
        doc = self._read()
        self.entries: dict[str, dict] = self._files_of(doc)
        #: the run record of the last complete ``doe run`` (:mod:`doe.rerun`), or None
        self.run_record: dict | None = doc.get("run") if isinstance(doc.get("run"), dict) else None
        self._run_set = False
        self.used: set[str] = set()
        self._changes: dict[str, dict | None] = {}  # name -> new entry, or None: forgotten

    def _read(self) -> dict:
        try:
            doc = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            return {}
        return doc if isinstance(doc, dict) and doc.get("format") == MANIFEST_FORMAT else {}

    @staticmethod
    def _files_of(doc: dict) -> dict[str, dict]:
        files = doc.get("files")
        if not isinstance(files, dict):
            return {}
        # only names inside the folder: a crafted manifest cannot name a file elsewhere
        return {k: v for k, v in files.items()
                if isinstance(k, str) and isinstance(v, dict) and isinstance(v.get("key"), str)
                and _inside_name(k)}

    def _load(self) -> dict[str, dict]:
        return self._files_of(self._read())

    # -- queries -----------------------------------------------------------
    def _file(self, name: str) -> Path:
        return self.folder / name

    @staticmethod
    def _stat(p: Path) -> dict | None:
        try:
            st = os.stat(p)
        except OSError:
            return None
        return {"size": st.st_size, "mtime_ns": st.st_mtime_ns}

    @staticmethod
    def _digest(p: Path) -> str | None:
        try:
            with open(p, "rb") as fh:
                return hashlib.file_digest(fh, "sha256").hexdigest()
        except OSError:
            return None

    def _as_written(self, name: str) -> dict | None:
        """The entry of ``name`` if the file on disk is still the one recorded (size and sha256)."""
        e = self.entries.get(name)
        if e is None:
            return None
        st = self._stat(self._file(name))
        if st is None or st["size"] != e.get("size"):
            return None
        # the content, not the clock: an edit of the same size within one timestamp tick shows
        if "sha256" in e:
            return e if self._digest(self._file(name)) == e["sha256"] else None
        return e if st["mtime_ns"] == e.get("mtime_ns") else None

    def key(self, name: str) -> str | None:
        """The key recorded for ``name`` (whether or not the file is still as written)."""
        e = self.entries.get(name)
        return e["key"] if e else None

    def is_fresh(self, name: str, key: str) -> bool:
        """Whether ``name`` exists as written under ``key``; a fresh file counts as used."""
        e = self._as_written(name)
        if e is None or e.get("key") != key:
            return False
        self.used.add(name)
        return True

    def claim(self, name: str, key: str) -> bool:
        """:meth:`is_fresh`, and if so record ``name`` as this session's (its study becomes this one's).

        For a file reused across studies because what it is made from did not
        change (a trace of the same run, maps of the same task geometry).
        """
        if not self.is_fresh(name, key):
            return False
        if self.entries[name].get("study") != self.study:
            self.record(name, key)
        return True

    def all_fresh(self, names: Iterable[str], key: str) -> bool:
        """Whether every one of ``names`` :meth:`is_fresh` under ``key`` (then all are :meth:`claim`-ed)."""
        names = list(names)
        if not names or not all(self.is_current(n, key) for n in names):
            return False
        for n in names:
            self.claim(n, key)
        return True

    def names_with_key(self, key: str, patterns: Iterable[str] = DERIVED_OUTPUTS) -> list[str]:
        """Names the manifest records under ``key`` that match ``patterns`` (existing or not), sorted."""
        pats = list(patterns)
        return sorted(n for n, e in self.entries.items()
                      if e.get("key") == key and any(fnmatch.fnmatchcase(n, p) for p in pats))

    def is_current(self, name: str, key: str) -> bool:
        """:meth:`is_fresh` without counting ``name`` as used (a look before deciding)."""
        e = self._as_written(name)
        return e is not None and e.get("key") == key

    def derived_files(self, patterns: Iterable[str] = DERIVED_OUTPUTS) -> list[str]:
        """Names of the existing files in the folder that match ``patterns``, sorted."""
        found = set()
        for pat in patterns:
            for p in self.folder.glob(pat):
                if p.is_file() or p.is_symlink():
                    found.add(p.relative_to(self.folder).as_posix())
        return sorted(found)

    # -- updates -----------------------------------------------------------
    def record(self, name: str, key: str) -> None:
        """Note that ``name`` (already written) was made from ``key``; call :meth:`save` after."""
        st = self._stat(self._file(name))
        digest = self._digest(self._file(name))
        if st is None or digest is None:
            raise OutputError(f"{self._file(name)}: cannot record a file that does not exist")
        e = {"key": key, "study": self.study, **st, "sha256": digest}
        self.entries[name] = self._changes[name] = e
        self.used.add(name)

    def forget(self, name: str) -> None:
        """Drop ``name`` from the manifest (the file, if any, becomes unkeyed)."""
        self.entries.pop(name, None)
        self._changes[name] = None
        self.used.discard(name)

    def _remove(self, names: Iterable[str]) -> list[str]:
        # only what the manifest records as hobm-doe's own: a file of the user's stays, whatever its name
        removed = []
        for name in names:
            if name not in self.entries:
                continue
            remove_file(self._file(name), self.folder)
            removed.append(name)
            self.forget(name)
        return removed

    def remove_stale(self, keep: Mapping[str, str] | Iterable[str] | None = None,
                     patterns: Iterable[str] = DERIVED_OUTPUTS) -> list[str]:
        """Delete the derived files (matching ``patterns``) this session did not make or reuse.

        Only files the manifest records are deleted (hobm-doe wrote them); any
        other file stays.

        Parameters
        ----------
        keep : mapping, iterable or None
            Which files may stay: ``None`` (default), those used in this session
            (recorded or found fresh); an iterable of names, exactly those; a
            mapping name -> key, those that are fresh under that key.
        patterns : iterable of str
            Glob patterns (relative to the folder) of the files this call may remove.

        Returns
        -------
        list of str
            The names removed; the manifest forgets them (call :meth:`save`).
        """
        if keep is None:
            stays = self.used.__contains__
        elif isinstance(keep, Mapping):
            stays = lambda name: name in keep and self.is_fresh(name, keep[name])  # noqa: E731
        else:
            stays = set(keep).__contains__
        removed = self._remove(n for n in self.derived_files(patterns) if not stays(n))
        self._drop_missing(patterns)
        return removed

    def remove_foreign(self, study: str, keys: Mapping[str, str] | None = None,
                       patterns: Iterable[str] = DERIVED_OUTPUTS) -> list[str]:
        """Delete the derived files that do not belong to ``study``.

        A file stays if the manifest records it, unchanged since, as written
        for ``study``; a name in ``keys`` stays instead if it is fresh under
        ``keys[name]`` (whatever study wrote it: a trace is keyed by its run).
        Everything else matching ``patterns`` that the manifest records is
        removed: files of another study, and recorded files changed since (a
        file replaced by hand). A file the manifest does not record is not
        hobm-doe's and stays, whatever its name.

        Returns
        -------
        list of str
            The names removed; the manifest forgets them (call :meth:`save`).
        """
        keys = keys or {}

        def stays(name: str) -> bool:
            if name in keys:
                return self.is_fresh(name, keys[name])
            e = self._as_written(name)
            return e is not None and e.get("study") == study

        removed = self._remove(n for n in self.derived_files(patterns) if not stays(n))
        self._drop_missing(patterns)
        return removed

    def _drop_missing(self, patterns) -> None:
        for name in [n for n in self.entries if any(fnmatch.fnmatchcase(n, p) for p in patterns)
                     and not self._file(n).exists()]:
            self.forget(name)

    def set_run(self, record: dict) -> None:
        """Keep ``record`` as the folder's run record (:mod:`doe.rerun`) at the next :meth:`save`."""
        self.run_record = record
        self._run_set = True

    def save(self) -> None:
        """Merge this session's changes into ``manifest.json`` (written atomically).

        A session that changes anything without :meth:`set_run` drops the run
        record: only a complete ``doe run`` vouches that nothing is left to do.
        """
        if not self._changes and not self._run_set:
            return
        disk = self._read()  # another session may have saved since this one loaded
        entries = self._files_of(disk)
        for name, e in self._changes.items():
            if e is None:
                entries.pop(name, None)
            else:
                entries[name] = e
        doc = {"format": MANIFEST_FORMAT, "version": 1,
               "files": {k: entries[k] for k in sorted(entries)}}
        for kept in ("foreign", "session"):  # kept by claim_folder and release_folder
            if kept in disk:
                doc[kept] = disk[kept]
        if self._run_set and self.run_record is not None:
            doc["run"] = self.run_record
        write_text_atomic(self.path, json.dumps(doc, indent=1) + "\n")
        self.entries = entries
        self._changes = {}
        self._run_set = False  # what changes after this save is not vouched for
