"""The crash-safe result store of a study folder (``runs.sqlite``).

Every finished run is a row keyed by :func:`run_key`: the sha256 of the
backend's fingerprint of the prepared model (model source, fixed parameters,
integration settings) and the run's parameter values written as exact float
``repr``. A changed study therefore never finds stale rows under its keys,
while an identical run (a repeated centre point, a rerun) is found and not
simulated again.

Rows are committed in small batches as they finish, in SQLite's WAL mode with
``synchronous=FULL``: a ``kill -9`` (or a power cut) loses at most the batch in
flight, never a committed one, and never leaves a half-written row.

A study folder is used by one ``doe run`` at a time: :class:`ResultStore` holds
an exclusive ``fcntl.flock`` on ``runs.lock`` while open. The operating system
releases it when the process dies, even by ``kill -9``, so a crashed run never
leaves the folder locked. :class:`FolderLock` is that lock on its own, for
commands that write into a folder without simulating (``doe design``).

Every row carries a checksum: the sha256 of the row's stored columns
(:func:`row_checksum`). A row whose checksum does not match (edited by hand,
damaged), that cannot be decoded, or that lacks a response the study asks for
is never reported: :meth:`ResultStore.get_many` leaves it out, as if it were
missing, so the run is simulated again and the row replaced, and says so in
:attr:`ResultStore.warnings`. Rows written before checksums existed (schema 1)
are treated the same way: the store is upgraded in place and those runs are
simulated again once (the simulations are deterministic, so the results are the
same; only their integrity could not be checked). Every SQLite error (a
malformed file, another program's database, a full disk during a commit, a
database locked past the timeout) is raised as one :class:`StoreError` line
naming the file.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

from doe.errors import StoreError

SCHEMA_VERSION = 2
LOCK_NAME = "runs.lock"
DB_NAME = "runs.sqlite"

#: columns of ``runs`` in schema 1 (before checksums) and in the current schema
_COLUMNS_V1 = ("key", "params", "status", "responses", "reason", "steps", "kind", "finished")
_COLUMNS = _COLUMNS_V1 + ("checksum",)
_STATUSES = ("done", "failed")


def _key_text(fingerprint: str, params: Mapping[str, float]) -> bytes:
    # repr(float) round-trips exactly, so two points share a key only if every bit agrees
    return (fingerprint + "\n" + "\n".join(f"{k}={float(v)!r}" for k, v in sorted(params.items()))).encode()


def run_key(fingerprint: str, params: Mapping[str, float]) -> str:
    """Key of one run: sha256 of the model fingerprint and the exact parameter values.

    Parameters
    ----------
    fingerprint : str
        ``backend.fingerprint(prepared)``.
    params : mapping of str to float
        The point handed to ``run_batch`` (parameter name -> natural value).
    """
    return hashlib.sha256(_key_text(fingerprint, params)).hexdigest()


class RunKeys(Sequence):
    """The :func:`run_key` of many points, held as 32-byte digests.

    A list of 10^5 key strings takes about 113 bytes a key, and a campaign holds its
    design's keys from start to end; this takes 32. Indexing gives the key string
    (or, with a slice, the ``RunKeys`` of those rows); it compares equal to a list of
    the same strings.
    """

    __slots__ = ("_digests",)

    def __init__(self, digests):
        import numpy as np  # not at import: a rerun of a finished folder never needs numpy (doe.rerun)

        self._digests = np.asarray(digests, dtype=np.uint8).reshape(-1, 32)

    @classmethod
    def of(cls, fingerprint: str, points: Iterable[Mapping[str, float]]) -> "RunKeys":
        """The keys of ``points`` (the same strings as :func:`run_key` of each)."""
        import numpy as np

        digests = bytearray()
        for p in points:
            digests += hashlib.sha256(_key_text(fingerprint, p)).digest()
        return cls(np.frombuffer(bytes(digests), dtype=np.uint8))

    def __len__(self) -> int:
        return self._digests.shape[0]

    def __getitem__(self, i):
        if isinstance(i, slice):
            return RunKeys(self._digests[i])
        return self._digests[i].tobytes().hex()

    def __iter__(self):
        raw = self._digests.tobytes()
        for j in range(0, len(raw), 32):
            yield raw[j:j + 32].hex()

    def __eq__(self, other) -> bool:
        import numpy as np

        if isinstance(other, RunKeys):
            return np.array_equal(self._digests, other._digests)
        if isinstance(other, Sequence) and not isinstance(other, (str, bytes)):
            return len(other) == len(self) and all(a == b for a, b in zip(self, other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def first_of_each(self, among=None) -> np.ndarray:
        """Ascending indices of each distinct key's first row (only rows where ``among`` is true, if given)."""
        import numpy as np

        rows = np.arange(len(self)) if among is None else np.flatnonzero(np.asarray(among, dtype=bool))
        if not rows.size:
            return rows
        _, first = np.unique(np.ascontiguousarray(self._digests[rows]).view("V32").ravel(), return_index=True)
        return np.sort(rows[first])

    def distinct(self) -> "RunKeys":
        """The distinct keys, in the order of their first rows."""
        return RunKeys(self._digests[self.first_of_each()])

    def __repr__(self) -> str:
        return f"RunKeys({len(self)} keys)"


@dataclass(frozen=True)
class StoredRun:
    """One row of the store.

    Attributes
    ----------
    key : str
    params : dict of str to float
    status : {"done", "failed"}
    responses : dict of str to float
        SI units; NaN when failed.
    reason : str
        Failure reason; empty when done.
    steps : int
    kind : {"design", "validation", "limit"}
        Why the run was simulated first.
    """

    key: str
    params: dict
    status: str
    responses: dict
    reason: str
    steps: int
    kind: str


def row_checksum(key: str, params: str, status: str, responses: str, reason: str, steps: int,
                 kind: str) -> str:
    """sha256 of one row's stored columns (the JSON text of ``params`` and ``responses`` as stored)."""
    blob = json.dumps([key, params, status, responses, reason, int(steps), kind], ensure_ascii=True)
    return hashlib.sha256(blob.encode()).hexdigest()


def _encode(r: StoredRun) -> tuple:
    params = json.dumps(r.params)
    # NaN is written as the JSON extension 'NaN', which json reads back exactly
    responses = json.dumps({k: float(v) for k, v in r.responses.items()})
    cols = (r.key, params, r.status, responses, r.reason, int(r.steps), r.kind)
    return cols + (time.time(), row_checksum(*cols))


def _number_map(text) -> dict | None:
    """The JSON object ``text`` of numbers, or None if it is anything else."""
    try:
        d = json.loads(text)
    except (TypeError, ValueError, RecursionError):
        return None
    if not isinstance(d, dict) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in d.values()):
        return None
    return {k: float(v) for k, v in d.items()}


class FolderLock:
    """The exclusive ``fcntl.flock`` on ``<folder>/runs.lock`` that one ``doe run`` holds.

    Parameters
    ----------
    folder : str or Path
        An existing study output folder.
    create : bool
        Create the lock file if missing (a run). With ``False`` (a command that
        only writes a table) a folder without a lock file has no run to wait
        for and nothing is created.
    """

    def __init__(self, folder, create: bool = True):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self.create = create
        self._fd: int | None = None

    def acquire(self) -> "FolderLock":
        """Take the lock, or raise :class:`StoreError` naming the process that holds it."""
        # O_NOFOLLOW: a link at the lock's name would have its target truncated to a pid
        flags = os.O_RDWR | os.O_NOFOLLOW | os.O_CLOEXEC | (os.O_CREAT if self.create else 0)
        try:
            fd = os.open(self.path, flags, 0o644)
        except FileNotFoundError:
            if not self.create:
                return self
            raise StoreError(f"{self.path}: cannot create the lock file: folder missing") from None
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise StoreError(f"{self.path}: refused, the lock file is a symbolic link; hobm-doe never "
                                 "writes through a link: remove it") from None
            raise StoreError(f"{self.path}: cannot open the lock file: {exc.strerror}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise StoreError(
                f"{self.folder}: another doe run (pid {holder}) is using this folder; "
                "wait for it to finish, or give a different --out"
            ) from None
        try:
            os.ftruncate(fd, 0)
            os.write(fd, str(os.getpid()).encode())
        except OSError:
            pass  # the pid is only for the message above; the lock is what counts
        self._fd = fd
        return self

    def release(self) -> None:
        """Release the lock (idempotent)."""
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


class ResultStore:
    """Exclusive, crash-safe access to ``<folder>/runs.sqlite``.

    Use as a context manager; opening takes the folder's lock or raises
    :class:`~doe.errors.StoreError` if another process holds it.

    Parameters
    ----------
    folder : str or Path
        An existing study output folder.

    Attributes
    ----------
    warnings : list of str
        One line per batch of stored rows that could not be trusted and are
        reported missing (to be simulated again).
    """

    #: seconds SQLite waits for another connection's write lock before giving up
    timeout = 30.0

    def __init__(self, folder):
        self.folder = Path(folder)
        self.path = self.folder / DB_NAME
        self._lock = FolderLock(self.folder)
        self._db: sqlite3.Connection | None = None
        self.warnings: list[str] = []

    # -- lifecycle ---------------------------------------------------------
    @contextlib.contextmanager
    def _sql(self, what: str):
        """Turn any SQLite error inside the block into one StoreError line naming the file."""
        try:
            yield
        except sqlite3.Error as exc:
            text = " ".join(str(exc).split()) or type(exc).__name__
            hint = ("free some disk space and run again" if "full" in text else
                    "another program holds the database; try again" if "locked" in text else
                    "move it away to start afresh")
            raise StoreError(f"{self.path}: {what} failed: {text}; {hint}") from None

    def open(self) -> "ResultStore":
        """Take the lock and open (or create, or upgrade) the database."""
        self._lock.acquire()
        try:
            for name in (DB_NAME, f"{DB_NAME}-wal", f"{DB_NAME}-shm", f"{DB_NAME}-journal"):
                # SQLite follows links: a linked store would write its pages into the link's target
                if os.path.islink(self.folder / name):
                    raise StoreError(f"{self.folder / name}: refused, a symbolic link; hobm-doe never writes "
                                     "through a link: remove it")
            with self._sql("opening the result store"):
                self._db = sqlite3.connect(self.path, timeout=self.timeout)
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=FULL")
                self._db.executescript(
                    """
                    CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT);
                    CREATE TABLE IF NOT EXISTS runs (
                        key TEXT PRIMARY KEY,
                        params TEXT NOT NULL,
                        status TEXT NOT NULL,
                        responses TEXT NOT NULL,
                        reason TEXT NOT NULL,
                        steps INTEGER NOT NULL,
                        kind TEXT NOT NULL,
                        finished REAL NOT NULL,
                        checksum TEXT
                    );
                    """
                )
                self._upgrade()
        except BaseException:
            self.close()
            raise
        return self

    def _upgrade(self) -> None:
        cols = tuple(row[1] for row in self._db.execute("PRAGMA table_info(runs)"))
        meta = tuple(row[1] for row in self._db.execute("PRAGMA table_info(meta)"))
        if meta != ("name", "value") or cols not in (_COLUMNS_V1, _COLUMNS):
            raise StoreError(f"{self.path}: not a hobm-doe result store (tables of another schema); "
                             "move it away to start afresh")
        with self._db:
            self._db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)",
                             ("1" if cols == _COLUMNS_V1 else str(SCHEMA_VERSION),))
        row = self._db.execute("SELECT value FROM meta WHERE name='schema'").fetchone()
        schema = row[0] if row else None
        if schema == "1" and cols == _COLUMNS_V1:
            # rows from before checksums keep a NULL checksum: get_many treats them as missing
            with self._db:
                self._db.execute("ALTER TABLE runs ADD COLUMN checksum TEXT")
                self._db.execute("UPDATE meta SET value=? WHERE name='schema'", (str(SCHEMA_VERSION),))
            schema, cols = str(SCHEMA_VERSION), _COLUMNS
        if schema != str(SCHEMA_VERSION) or cols != _COLUMNS:
            raise StoreError(f"{self.path}: result store schema {schema}, this version "
                             f"reads {SCHEMA_VERSION}; move the file away to start afresh")

    def close(self) -> None:
        """Close the database and release the lock."""
        if self._db is not None:
            with contextlib.suppress(sqlite3.Error):
                self._db.close()
            self._db = None
        self._lock.release()

    def __enter__(self) -> "ResultStore":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # -- notes: what a command means to do, committed before it does it ------
    def note(self, name: str) -> Any:
        """The JSON value noted under ``name`` (:meth:`set_note`), or None."""
        with self._sql("reading a note"):
            row = self._db.execute("SELECT value FROM meta WHERE name=?", (f"note:{name}",)).fetchone()
        if row is None:
            return None
        try:
            return json.loads(row[0])
        except (TypeError, ValueError, RecursionError):
            return None

    @staticmethod
    def peek_note(folder, name: str) -> Any:
        """:meth:`note` of ``folder``'s store read without taking its lock (a look, writing nothing), or None.

        None too when the store is missing or cannot be read: opening it properly says why.
        """
        path = Path(folder) / DB_NAME
        if not path.is_file() or path.is_symlink():
            return None
        try:
            # read-write but only read: a read-only connection would leave the WAL's -shm and -wal
            # files behind, and a killed run's last commits may be in the WAL alone
            db = sqlite3.connect(path, timeout=ResultStore.timeout)
            try:
                row = db.execute("SELECT value FROM meta WHERE name=?", (f"note:{name}",)).fetchone()
            finally:
                db.close()
            return None if row is None else json.loads(row[0])
        except (sqlite3.Error, TypeError, ValueError, RecursionError):
            return None

    def set_note(self, name: str, value: Any) -> None:
        """Note ``value`` (JSON) under ``name``, committed at once; None removes the note."""
        with self._sql("writing a note"), self._db:
            if value is None:
                self._db.execute("DELETE FROM meta WHERE name=?", (f"note:{name}",))
            else:
                self._db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)",
                                 (f"note:{name}", json.dumps(value, sort_keys=True)))

    # -- rows --------------------------------------------------------------
    def get_many(self, keys: Iterable[str], require: Iterable[str] = ()) -> dict[str, StoredRun]:
        """The trustworthy stored runs among ``keys`` (missing keys are left out).

        Parameters
        ----------
        keys : iterable of str
        require : iterable of str
            Responses a finished (``"done"``) run must hold.

        A row whose checksum does not match its columns, that cannot be decoded,
        or that lacks a required response is left out too (to be simulated
        again, which replaces it), with one line in :attr:`warnings`.
        """
        return {run.key: run for run in self._trusted(keys, require)}

    def trusted_keys(self, keys: Iterable[str], require: Iterable[str] = ()) -> set[str]:
        """The keys among ``keys`` whose runs :meth:`get_many` would return, without holding the runs.

        The same rows are read and judged, and the same lines go to :attr:`warnings`;
        only the keys are kept, so a campaign of 10^5 runs can ask which of its runs
        are stored without holding every one of them.
        """
        return {run.key for run in self._trusted(keys, require)}

    def _trusted(self, keys: Iterable[str], require: Iterable[str]) -> Iterator[StoredRun]:
        """Each trustworthy stored run among ``keys``; the warnings about the others once all are read."""
        keys = keys.distinct() if isinstance(keys, RunKeys) else list(dict.fromkeys(keys))
        require = tuple(dict.fromkeys(require))
        bad: dict[str, list[str]] = {}
        # SQLite limits bound parameters per statement; query in slices
        with self._sql("reading stored runs"):
            for i in range(0, len(keys), 500):
                part = list(keys[i:i + 500])
                q = (f"SELECT {', '.join(_COLUMNS)} FROM runs "
                     f"WHERE key IN ({','.join('?' * len(part))})")
                for row in self._db.execute(q, part).fetchall():
                    run, problem = self._decode(row, require)
                    if run is None:
                        bad.setdefault(problem, []).append(row[0])
                    else:
                        yield run
        for problem, ks in bad.items():
            self.warnings.append(f"{self.path}: {len(ks)} stored run(s) {problem}; "
                                 "they are simulated again")

    @staticmethod
    def _decode(row, require) -> tuple[StoredRun | None, str]:
        key, params, status, responses, reason, steps, kind, _finished, checksum = row
        if checksum is None:
            return None, "were stored before checksums (an older hobm-doe)"
        try:
            ok = checksum == row_checksum(key, params, status, responses, reason, steps, kind)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            return None, "do not match their checksum (edited or damaged)"
        try:
            p = json.loads(params)
        except (TypeError, ValueError, RecursionError):
            p = None
        p = p if isinstance(p, dict) else None
        r = _number_map(responses)
        if (p is None or r is None or status not in _STATUSES or not isinstance(reason, str)
                or not isinstance(steps, int) or not isinstance(kind, str)):
            return None, "cannot be decoded"
        missing = [name for name in require if name not in r]
        if status == "done" and missing:
            return None, f"lack response {missing[0]!r}"
        return StoredRun(key, p, status, r, reason, steps, kind), ""

    def put_many(self, rows: Sequence[StoredRun]) -> None:
        """Commit ``rows`` in one transaction (all or none survive a crash)."""
        with self._sql("committing finished runs"), self._db:
            self._db.executemany(
                f"INSERT OR REPLACE INTO runs ({', '.join(_COLUMNS)}) "
                f"VALUES ({', '.join('?' * len(_COLUMNS))})",
                [_encode(r) for r in rows],
            )

    def count(self) -> int:
        """Number of stored runs (of every study that used this folder)."""
        with self._sql("counting stored runs"):
            return self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
