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
leaves the folder locked.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import pandas as pd

from doe.errors import StoreError
from doe.outputs import write_csv, write_json  # noqa: F401  (their historical import path)

SCHEMA_VERSION = 1
LOCK_NAME = "runs.lock"
DB_NAME = "runs.sqlite"


def run_key(fingerprint: str, params: Mapping[str, float]) -> str:
    """Key of one run: sha256 of the model fingerprint and the exact parameter values.

    Parameters
    ----------
    fingerprint : str
        ``backend.fingerprint(prepared)``.
    params : mapping of str to float
        The point handed to ``run_batch`` (parameter name -> natural value).
    """
    # repr(float) round-trips exactly, so two points share a key only if every bit agrees
    text = fingerprint + "\n" + "\n".join(f"{k}={float(v)!r}" for k, v in sorted(params.items()))
    return hashlib.sha256(text.encode()).hexdigest()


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


class ResultStore:
    """Exclusive, crash-safe access to ``<folder>/runs.sqlite``.

    Use as a context manager; opening takes the folder's lock or raises
    :class:`~doe.errors.StoreError` if another process holds it.

    Parameters
    ----------
    folder : str or Path
        An existing study output folder.
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.path = self.folder / DB_NAME
        self._lock_fd: int | None = None
        self._db: sqlite3.Connection | None = None

    # -- lifecycle ---------------------------------------------------------
    def open(self) -> "ResultStore":
        """Take the lock and open (or create) the database."""
        lock_path = self.folder / LOCK_NAME
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise StoreError(
                f"{self.folder}: another doe run (pid {holder}) is using this folder; "
                "wait for it to finish, or give a different --out"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._lock_fd = fd
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0)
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
                    finished REAL NOT NULL
                );
                """
            )
            with self._db:
                self._db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)",
                                 (str(SCHEMA_VERSION),))
            (schema,) = self._db.execute("SELECT value FROM meta WHERE name='schema'").fetchone()
            if schema != str(SCHEMA_VERSION):
                raise StoreError(f"{self.path}: result store schema {schema}, this version "
                                 f"reads {SCHEMA_VERSION}; move the file away to start afresh")
        except sqlite3.DatabaseError as exc:
            self.close()
            raise StoreError(f"{self.path}: not a usable result store ({exc}); "
                             "move it away to start afresh") from None
        except StoreError:
            self.close()
            raise
        return self

    def close(self) -> None:
        """Close the database and release the lock."""
        if self._db is not None:
            self._db.close()
            self._db = None
        if self._lock_fd is not None:
            fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> "ResultStore":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # -- rows --------------------------------------------------------------
    def get_many(self, keys: Iterable[str]) -> dict[str, StoredRun]:
        """The stored runs among ``keys`` (missing keys are left out)."""
        keys = list(dict.fromkeys(keys))
        found: dict[str, StoredRun] = {}
        # SQLite limits bound parameters per statement; query in slices
        for i in range(0, len(keys), 500):
            part = keys[i:i + 500]
            q = f"SELECT * FROM runs WHERE key IN ({','.join('?' * len(part))})"
            for key, params, status, responses, reason, steps, kind, _ in self._db.execute(q, part):
                found[key] = StoredRun(key, json.loads(params), status, json.loads(responses),
                                       reason, steps, kind)
        return found

    def put_many(self, rows: Sequence[StoredRun]) -> None:
        """Commit ``rows`` in one transaction (all or none survive a crash)."""
        now = time.time()
        with self._db:
            self._db.executemany(
                "INSERT OR REPLACE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                [(r.key, json.dumps(r.params), r.status,
                  # NaN is written as the JSON extension 'NaN', which json reads back exactly
                  json.dumps({k: float(v) for k, v in r.responses.items()}),
                  r.reason, int(r.steps), r.kind, now) for r in rows],
            )

    def count(self) -> int:
        """Number of stored runs (of every study that used this folder)."""
        return self._db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
