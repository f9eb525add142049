"""Atomic writes and names kept inside the folder: how every file ``doe`` writes is written.

* **Atomic writes.** :func:`write_bytes_atomic`, :func:`write_text_atomic`,
  :func:`write_csv`, :func:`write_json` and the :func:`atomic_path` context
  manager (for writers that want a file name: ``savefig``, ``to_csv``, a
  library's ``save``) write a temporary file in the destination's folder and
  :func:`os.replace` it over the destination. A reader sees the old file or the
  new one, never half of one; a full disk (``ENOSPC``) or any other
  :class:`OSError` leaves the old file intact, removes the temporary file and
  raises :class:`OutputError`, one line naming the destination.
  :func:`stage_files` does the same for a writer that makes several plain files.
* **No writes outside the folder.** :func:`safe_name` turns text a user chose (a
  factor, response or figure name) into one file-name component, and
  :func:`safe_child` joins it to a folder and checks that the result stays in it.
* **No links followed.** Inside an output folder registered with :func:`guard_folder`
  (every folder a command writes into, and every folder a :class:`~doe.folder.manifest.Manifest`
  is opened on), each write and each delete first checks with ``lstat`` that no
  component between the folder and the file is a symbolic link and that the file's
  resolved folder lies inside the output folder's; a link is refused in one line,
  never written through. Deleting goes through :func:`remove_file` only.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import secrets
import stat
import unicodedata
from pathlib import Path
from typing import Iterator

from doe.errors import HobmError

__all__ = ["OutputError", "write_bytes_atomic", "write_text_atomic", "write_csv", "write_json",
           "atomic_path", "stage_files", "safe_name", "safe_child", "guard_folder", "check_no_links",
           "remove_file", "find_link", "protect", "check_output_file"]


class OutputError(HobmError):
    """An output file cannot be written, or its name would leave the output folder.

    The message is one line and names the file.
    """



# ---------------------------------------------------------------------------
# output folders: nothing is written or deleted through a link

#: absolute paths of the output folders whose contents are guarded (this process)
_GUARDED: set[str] = set()
#: absolute paths of files in output folders that are the user's, never replaced nor deleted
_PROTECTED: set[str] = set()


def protect(paths) -> None:
    """Refuse every later write or delete of ``paths`` (files of the user's in an output folder)."""
    _PROTECTED.update(os.path.abspath(p) for p in paths)


def _refuse_protected(path) -> None:
    if _PROTECTED and os.path.abspath(path) in _PROTECTED:
        raise OutputError(f"{path}: refused, a file hobm-doe did not write has a name it writes; hobm-doe "
                          "never replaces or deletes a file it did not write: move it away, or give another folder")


def guard_folder(folder) -> Path:
    """Guard every later write and delete under ``folder`` (for this process); return it.

    The folder itself may be reached through links (its path is the user's
    choice); what lies inside it may not be a link.
    """
    folder = Path(folder)
    _GUARDED.add(os.path.abspath(folder))
    return folder


def _root_of(abspath: str) -> str | None:
    """The innermost guarded folder ``abspath`` lies in (strictly inside), or None."""
    head = os.path.dirname(abspath)
    while True:
        if head in _GUARDED:
            return head
        up = os.path.dirname(head)
        if up == head:
            return None
        head = up


def _link_refused(where: str, root: str) -> OutputError:
    return OutputError(f"{where}: refused, a symbolic link inside the output folder {root}; hobm-doe "
                       "never writes or deletes through a link: replace it with a real folder or file, "
                       "or give another --out")


def check_no_links(path, root=None, create: bool = False) -> Path:
    """Check that ``path`` can be written or removed without following a link; return it.

    Inside ``root`` (default: the innermost :func:`guard_folder`-ed folder holding
    ``path``; none: no check) every folder between ``root`` and ``path`` must be a
    real folder (``lstat``), created one by one when ``create``; ``path`` itself
    may be missing or a regular file, not a link; and the resolved folder of
    ``path`` must lie inside the resolved ``root``.

    Raises
    ------
    OutputError
        One line naming the link (or the file that is not a regular file).
    """
    path = Path(path)
    _refuse_protected(path)
    a = os.path.abspath(path)
    top = os.path.abspath(root) if root is not None else _root_of(a)
    if top is None:
        if create:
            os.makedirs(os.path.dirname(a), exist_ok=True)
        return path
    rel = os.path.relpath(os.path.dirname(a), top)
    if rel.startswith(".."):
        raise OutputError(f"{path}: refused, the file would be written outside {top}")
    cur = top
    for part in ([] if rel == "." else rel.split(os.sep)):
        cur = os.path.join(cur, part)
        try:
            st = os.lstat(cur)
        except FileNotFoundError:
            if not create:
                return path  # nothing there to write through
            with contextlib.suppress(FileExistsError):
                os.mkdir(cur)
            st = os.lstat(cur)
        if stat.S_ISLNK(st.st_mode):
            raise _link_refused(cur, top)
        if not stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{cur}: not a folder (hobm-doe writes a folder of this name)")
    with contextlib.suppress(FileNotFoundError):
        st = os.lstat(a)
        if stat.S_ISLNK(st.st_mode):
            raise _link_refused(a, top)
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{a}: is a folder, where hobm-doe writes a file")
    real_top = os.path.realpath(top)
    real_dir = os.path.realpath(os.path.dirname(a))
    if real_dir != real_top and not real_dir.startswith(real_top + os.sep):
        raise OutputError(f"{path}: refused, its folder resolves outside {top}")
    return path


def _same_file(a, b) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_output_file(path, option: str, inputs=(), force: bool = False) -> Path:
    """Refuse a command's output file ``path`` (given as ``option``) that would overwrite something.

    ``path`` may be none of ``inputs`` (the command's own input files, even
    through a link or another name), whatever ``force``; an existing file (or a
    link) there needs ``force``; a folder there is refused.

    Raises
    ------
    OutputError
        One line naming the option, the file and what to do.
    """
    path = Path(path)
    for inp in inputs:
        if inp is not None and os.path.lexists(inp) and _same_file(path, inp):
            raise OutputError(f"{option} {path}: refused, it is this command's input {inp}; "
                              "write the output to another file")
    if os.path.isdir(path) and not os.path.islink(path):
        raise OutputError(f"{option} {path}: is a folder; give a file name")
    if os.path.lexists(path) and not force:
        raise OutputError(f"{option} {path}: already exists; pass --force to overwrite it")
    return path


def find_link(folder) -> str | None:
    """The first symbolic link anywhere inside ``folder`` (links not followed), or None."""
    for here, dirs, files in os.walk(folder):
        dirs.sort()
        for name in sorted(dirs) + sorted(files):
            p = os.path.join(here, name)
            if os.path.islink(p):
                return p
    return None


def remove_file(path, root) -> bool:
    """Delete the regular file ``path`` inside output folder ``root``; True if it existed.

    The one way ``doe`` deletes a file of an output folder: never through a link
    (:func:`check_no_links`), never a folder, never a link itself.

    Raises
    ------
    OutputError
        A link on the way, or an error removing the file (one line naming it).
    """
    check_no_links(path, root=root)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return False
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{path}: refused, not a regular file; hobm-doe deletes only the files it wrote")
    try:
        os.unlink(path)
    except FileNotFoundError:
        return False
    except OSError as exc:
        raise _fail(Path(path), exc, "cannot remove this stale file") from None
    return True


def _tmp_for(path: Path) -> Path:
    # same folder (so os.replace is a rename on one file system), hidden, unique per writer
    return path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")


def _fail(path: Path, exc: OSError, what: str = "cannot write") -> OutputError:
    reason = exc.strerror or str(exc) or type(exc).__name__
    return OutputError(f"{path}: {what}: {reason}")


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary path to write ``path``'s new content to; renamed over ``path`` on success.

    The temporary file is in ``path``'s folder (created if missing). If the
    ``with`` block raises, the temporary file is removed and ``path`` keeps its
    old content; an :class:`OSError` (``ENOSPC``, ``EACCES``, ...) is raised as
    :class:`OutputError` naming ``path``.

    Examples
    --------
    >>> with atomic_path(out / "figure.svg") as tmp:          # doctest: +SKIP
    ...     fig.savefig(tmp, format="svg")
    """
    path = Path(path)
    try:
        check_no_links(path, create=True)
    except OSError as exc:
        raise _fail(path, exc, "cannot create its folder") from None
    tmp = _tmp_for(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        _unlink_quietly(tmp)
        raise _fail(path, exc) from None
    except BaseException as exc:
        _unlink_quietly(tmp)
        from doe.errors import loaded_user_errors

        # a writer's own one-line error (surrogate's save) names the temporary file: name the real one
        if isinstance(exc, loaded_user_errors()) and str(tmp) in str(exc):
            raise OutputError(str(exc).replace(str(tmp), str(path))) from None
        raise


class _Staged(list):
    """Paths written into ``folder`` (a staging folder) to be moved into the output folder."""

    def __init__(self, folder: Path):
        super().__init__()
        self.folder = folder
        self.final: list[Path] = []


@contextlib.contextmanager
def stage_files(out) -> Iterator[_Staged]:
    """A hidden staging folder inside ``out`` for writers that write plain files.

    Yields a list-like to extend with the paths written into its ``folder``;
    on success each is renamed (atomically) to the same relative path in
    ``out`` and their final paths are in ``.final``. The staging folder is
    removed in any case; an :class:`OSError` becomes :class:`OutputError`
    naming the final file.

    Examples
    --------
    >>> with stage_files(out) as staged:                          # doctest: +SKIP
    ...     staged.extend(backend.write_nominal_outputs(prepared, staged.folder))
    >>> staged.final                                              # doctest: +SKIP
    [PosixPath('out/torques.csv'), PosixPath('out/lwr.xml')]
    """
    import shutil
    import tempfile

    out = Path(out)
    try:
        check_no_links(out / ".staging", create=True)
        stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    except OSError as exc:
        raise _fail(out, exc, "cannot create a staging folder") from None
    staged = _Staged(stage)

    def final(p) -> Path:
        try:
            return out / Path(p).resolve().relative_to(stage.resolve())
        except ValueError:
            raise OutputError(f"{p}: refused, a staged file is outside its staging folder") from None

    try:
        try:
            yield staged
        except OSError as exc:
            name = final(exc.filename) if exc.filename else out
            raise _fail(name, exc) from None
        for p in staged:
            dest = final(p)
            try:
                check_no_links(dest, create=True)
                os.replace(p, dest)
            except OSError as exc:
                raise _fail(dest, exc) from None
            staged.final.append(dest)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _unlink_quietly(p: Path) -> None:
    with contextlib.suppress(OSError):
        os.unlink(p)


def write_bytes_atomic(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return ``path``.

    Raises
    ------
    OutputError
        The file cannot be written (the message names ``path``); the old file,
        if any, is left as it was.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        # O_EXCL: never write through a file or link someone placed at the temporary name
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
        finally:
            os.close(fd)
    return path


def write_text_atomic(path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`write_bytes_atomic`); return ``path``."""
    return write_bytes_atomic(path, text.encode(encoding))


def write_csv(df, path, **to_csv) -> Path:
    """Write DataFrame ``df`` to ``path`` atomically; return ``path``.

    ``index=False`` unless given; further keyword arguments go to
    :meth:`pandas.DataFrame.to_csv`. Floats are written with ``repr``
    (pandas' default), so values read back are bit-identical; NaN is written as
    an empty field.
    """
    to_csv.setdefault("index", False)
    path = Path(path)
    with atomic_path(path) as tmp:
        # streamed a block of rows at a time: a 10^5-run results.csv never stands in memory as one text
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            df.to_csv(f, **to_csv)
    return path


def write_json(obj, path) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically; NaN and infinities become null."""
    return write_text_atomic(path, json.dumps(_nan_to_none(obj), indent=2, sort_keys=False) + "\n")


def _nan_to_none(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nan_to_none(v) for v in obj]
    return obj


# ---------------------------------------------------------------------------
# names inside the folder

#: longest file-name component :func:`safe_name` returns (most file systems allow 255 bytes)
MAX_NAME = 120


def safe_name(name: str) -> str:
    """One file-name component made from user text, unchanged if it already is a safe one.

    Letters, digits, ``_``, ``-``, ``+`` and ``.`` are kept; any other
    character (path separators, control characters, spaces, quotes) becomes
    ``_``, and leading dots are replaced so that the result is never ``.``,
    ``..`` nor hidden. A name that had to change gets ``-`` and 8 hex digits of
    its sha256, so that two different names never share a file; the result is
    at most :data:`MAX_NAME` characters.

    Examples
    --------
    >>> safe_name("contour_friction_payload_mass")
    'contour_friction_payload_mass'
    >>> safe_name("x/../../PWNED")
    'x_.._.._PWNED-7d0aa63e'
    """
    text = str(name)
    clean = "".join(c if (c.isalnum() and c.isprintable()) or c in "_-+." else "_"
                    for c in unicodedata.normalize("NFC", text))
    stripped = clean.lstrip(".")
    clean = "_" * (len(clean) - len(stripped)) + stripped
    if clean and clean == text and len(clean) <= MAX_NAME:
        return clean
    tag = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{clean[:MAX_NAME - 9]}-{tag}"


def safe_child(out_dir, name: str, suffix: str = "") -> Path:
    """``out_dir / (safe_name(name) + suffix)``, checked to stay inside ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        The folder the file must be in.
    name : str
        Text the file name is made from (a factor, response, figure name or run id).
    suffix : str
        Extension appended after sanitising (``".png"``); must itself be safe.

    Raises
    ------
    OutputError
        If the path would not be a direct child of ``out_dir``'s real location.
        (A file there that is a symbolic link is replaced by the atomic
        writers, never written through.)
    """
    out_dir = Path(out_dir)
    file_name = safe_name(name) + suffix
    if len(suffix) > 16 or not all(c.isascii() and (c.isalnum() or c in "._-+") for c in suffix):
        raise OutputError(f"{out_dir}: file name suffix {suffix!r} is not a safe file name")
    child = out_dir / file_name
    # the check is on the lexical path under the folder's real location: os.replace
    # replaces a link found at the child's own name, it never writes through it
    root = os.path.realpath(out_dir)
    if os.path.dirname(os.path.normpath(os.path.join(root, file_name))) != root:
        raise OutputError(f"{child}: refused, the file would be written outside {out_dir}")
    return child
