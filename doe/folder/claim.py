"""Taking a results folder to write into, and the session that marks what a command wrote there.

:func:`claim_folder` refuses links inside the folder and a folder that is not a
hobm-doe folder (unless forced), protects the user's files, and guards every
later write and delete under it (:func:`doe.folder.atomic.guard_folder`).
:func:`open_session` and :func:`release_folder` bracket a command's writes, so
that the next claim knows which unrecorded files are the user's.
"""

from __future__ import annotations

import fnmatch
import json
import os
from pathlib import Path
from typing import Iterable

from doe.folder.atomic import OutputError, find_link, guard_folder, protect, write_text_atomic
from doe.folder.manifest import FOLDER_FILES, MANIFEST_FORMAT, MANIFEST_NAME, Manifest, _inside_name

def _manifest_doc(path: Path) -> dict | None:
    """The hobm-doe manifest in the regular file ``path`` (not a link to one), or None."""
    try:
        if not os.path.isfile(path) or os.path.islink(path):
            return None
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    return doc if isinstance(doc, dict) and doc.get("format") == MANIFEST_FORMAT else None


def _foreign_of(doc: dict) -> list[str]:
    """The names a forced claim found in the folder (the user's files), as kept in the manifest."""
    names = doc.get("foreign")
    return [n for n in names if isinstance(n, str) and _inside_name(n)] if isinstance(names, list) else []


def claim_folder(folder, force: bool = False, names: Iterable[str] = FOLDER_FILES,
                 create: bool = True) -> Path:
    """Take ``folder`` as an output folder: check it, create it if asked, guard it; return it.

    * Any symbolic link inside the folder is refused (the folder's own path may
      hold links: it is the user's choice).
    * A folder holding ``manifest.json`` (a hobm-doe folder) or nothing is taken.
      Any other folder is refused unless ``force``; forced, a file there whose name
      matches ``names`` (one hobm-doe would write) is refused too, since hobm-doe
      never replaces or deletes a file it did not write. A folder taken this way gets
      an empty manifest at once, so that a command stopped half-way leaves a folder
      the same command takes again.
    * In a hobm-doe folder whose last session ended (:func:`release_folder`), a file
      at one of ``names`` the manifest does not record was put there since: it is
      protected like the user's files. After a session stopped half-way it is that
      session's unrecorded write. The command marks its own session with
      :func:`open_session` once it holds the folder.
    * Every later write and delete under the folder is checked against links
      (:func:`doe.folder.atomic.guard_folder`).

    Parameters
    ----------
    folder : str or Path
    force : bool
        Write beside the files of a folder that is not a hobm-doe folder (``--force``).
    names : iterable of str
        Glob patterns of the names the command writes (relative to the folder).
    create : bool
        Create a missing folder (else a missing folder is left to the command's own error).

    Raises
    ------
    OutputError
        One line naming the folder (or the link, or the file in the way) and what to do.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: not a folder; give a folder to write into")
    if not folder.exists():
        if not create:
            return folder
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"{folder}: cannot create the folder: {exc.strerror or exc}") from None
    link = find_link(folder)
    if link is not None:
        raise OutputError(f"{link}: refused, a symbolic link inside the output folder {folder}; hobm-doe "
                          "never writes or deletes through a link: replace it with a real folder or file, "
                          "or give another folder")
    manifest = folder / MANIFEST_NAME
    doc = _manifest_doc(manifest)
    if doc is not None:
        _protect_users_files(folder, doc, names)
    else:
        _take_other_folder(folder, manifest, tuple(names), force, create)
    return guard_folder(folder)


def _protect_users_files(folder: Path, doc: dict, names: Iterable[str]) -> None:
    """In a hobm-doe folder: protect the files its manifest lists as the user's, and those put there since."""
    protect(folder / n for n in _foreign_of(doc))
    session = doc.get("session")
    if not (isinstance(session, dict) and session.get("open") is True):
        # the last session ended as it should, having recorded everything it wrote: a file of
        # one of hobm-doe's names it does not record was put there since, and is not its own
        recorded = Manifest._files_of(doc)
        pats = [p for p in names if p not in _INFRASTRUCTURE]
        protect(p for p in folder.rglob("*")
                if p.is_file() and (rel := p.relative_to(folder).as_posix()) not in recorded
                and not any(part.startswith(".") for part in rel.split("/"))
                and any(fnmatch.fnmatchcase(rel, pat) for pat in pats))


def _take_other_folder(folder: Path, manifest: Path, names: tuple[str, ...], force: bool, create: bool) -> None:
    """A folder without a manifest: refused unless empty or forced; forced, the user's files are protected."""
    entries = sorted(os.listdir(folder))
    if entries and not force:
        raise OutputError(f"{folder}: refused, the folder is not empty and is not a hobm-doe output "
                          f"folder (no {MANIFEST_NAME}; it holds {entries[0]!r}"
                          f"{f' and {len(entries) - 1} more' if len(entries) > 1 else ''}); give a new "
                          "or empty folder, or --force to write beside its files (none of them is "
                          "replaced or deleted)")
    # the folder's own files hobm-doe may write (the tables, the store, its lock) are refused
    # now; those of its subfolders (a figure, a trace) when a write reaches them
    top = [pat for pat in names if "/" not in pat]
    found = sorted(p for p in folder.rglob("*") if not p.is_dir() or p.is_symlink())
    for p in found:
        if p.parent == folder and any(fnmatch.fnmatchcase(p.name, pat) for pat in top):
            raise OutputError(f"{p}: refused, a file hobm-doe did not write has a name it writes; "
                              "hobm-doe never replaces or deletes a file it did not write: move it away, "
                              "or give another folder")
    foreign = [p.relative_to(folder).as_posix() for p in found]
    protect(folder / n for n in foreign if any(fnmatch.fnmatchcase(n, pat) for pat in names))
    if create:
        # the user's files are listed for every later session: none of them is ever hobm-doe's
        _write_session(manifest, {"format": MANIFEST_FORMAT, "version": 1, "files": {},
                                  **({"foreign": foreign} if foreign else {})}, open_=True)


#: what hobm-doe keeps in a folder besides its derived files: never the user's once the folder is hobm-doe's
_INFRASTRUCTURE = ("runs.sqlite", "runs.sqlite-*", "runs.lock", MANIFEST_NAME)


def _write_session(manifest: Path, doc: dict, open_: bool) -> None:
    """``doc`` with ``"session": {"open": open_}`` written as ``manifest``, every other key kept."""
    doc = dict(doc)
    doc["session"] = {"open": bool(open_)}
    write_text_atomic(manifest, json.dumps(doc, indent=1) + "\n")


def open_session(folder) -> None:
    """Mark a session as running in ``folder`` (once the command holds the folder: its lock taken).

    Until :func:`release_folder`, what it writes without recording yet is its own; a
    command refused because another holds the folder changes nothing.
    """
    manifest = Path(folder) / MANIFEST_NAME
    doc = _manifest_doc(manifest)
    session = doc.get("session") if doc is not None else None
    if doc is not None and not (isinstance(session, dict) and session.get("open") is True):
        _write_session(manifest, doc, open_=True)


def release_folder(folder) -> None:
    """Mark the session that :func:`claim_folder` opened on ``folder`` as ended as it should.

    Called when a command has written and recorded everything; a command stopped
    half-way leaves the session open, so that the next one may replace what it
    wrote without recording (the next claim protects unrecorded files of
    hobm-doe's names only after a session that ended).
    """
    manifest = Path(folder) / MANIFEST_NAME
    doc = _manifest_doc(manifest)
    session = doc.get("session") if doc is not None else None
    if isinstance(session, dict) and session.get("open") is True:
        _write_session(manifest, doc, open_=False)
