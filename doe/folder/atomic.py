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
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import secrets
import unicodedata
from pathlib import Path
from typing import Iterator

from doe.errors import HobmError

__all__ = ["OutputError", "write_bytes_atomic", "write_text_atomic", "write_csv", "write_json",
           "atomic_path", "stage_files", "safe_name", "safe_child"]


class OutputError(HobmError):
    """An output file cannot be written, or its name would leave the output folder.

    The message is one line and names the file.
    """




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
        path.parent.mkdir(parents=True, exist_ok=True)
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
                dest.parent.mkdir(parents=True, exist_ok=True)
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
    return write_text_atomic(path, df.to_csv(None, **to_csv))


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
