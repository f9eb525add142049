"""The design's results are read back from the store a slice at a time (a 10^5-run campaign holds
no more than a slice of its runs), and that changes nothing: the store answers which runs it trusts
exactly as when it hands them all out, and the table is the one built from every run at once."""

from __future__ import annotations

import math
import sqlite3

import numpy as np
import pandas as pd

from doe.campaign.tables import results_table, results_table_from_store
from doe.folder.store import ResultStore, StoredRun


def _runs():
    runs = [StoredRun(f"k{i}", {"a": float(i)}, "done", {"y": 0.5 * i, "z": -float(i)}, "", 10 + i, "design")
            for i in range(9)]
    runs.append(StoredRun("k9", {"a": 9.0}, "failed", {"y": math.nan, "z": math.nan}, "diverged at t = 1 s",
                          3, "design"))
    runs.append(StoredRun("k10", {"a": 10.0}, "done", {"y": 5.0}, "", 20, "design"))  # lacks z
    return runs


def test_trusted_keys_are_get_many_s_keys_with_the_same_warnings(tmp_path):
    with ResultStore(tmp_path) as store:
        store.put_many(_runs())
    with sqlite3.connect(tmp_path / "runs.sqlite") as db:  # a damaged row: its checksum no longer holds
        db.execute("UPDATE runs SET responses = ? WHERE key = 'k3'", ('{"y": 99.0, "z": -3.0}',))
    keys = [f"k{i}" for i in range(12)] + ["k1", "k1"]  # one never stored, one asked for thrice
    with ResultStore(tmp_path) as a:
        full = a.get_many(keys, require=("y", "z"))
        warned = list(a.warnings)
    with ResultStore(tmp_path) as b:
        trusted = b.trusted_keys(keys, require=("y", "z"))
        assert b.warnings == warned
    assert trusted == set(full) == {f"k{i}" for i in range(10)} - {"k3"}
    assert len(warned) == 2 and any("checksum" in w for w in warned) and any("lack" in w for w in warned)


def test_the_table_read_a_slice_at_a_time_is_the_table_of_every_run_at_once(tmp_path):
    runs = {r.key: r for r in _runs()[:10]}
    keys = ["k0", "k4", "k9", "k4", "k2", "k7", "k1", "k8", "k3", "k5", "k6", "k0"]  # repeats, a failure
    natural = pd.DataFrame({"a": np.array([float(k[1:]) for k in keys])})

    class F:
        name = "a"

    # the table as results.csv documents it, built here from the runs themselves
    whole = pd.DataFrame({"run_id": np.arange(1, len(keys) + 1), "a": natural["a"].to_numpy(),
                          "y": [runs[k].responses["y"] for k in keys], "z": [runs[k].responses["z"] for k in keys],
                          "status": [runs[k].status for k in keys], "reason": [runs[k].reason for k in keys]})
    pd.testing.assert_frame_equal(results_table(natural, [F], ["y", "z"], keys, runs), whole)
    reads = []

    def read(part):
        reads.append(len(part))
        return {k: runs[k] for k in part}

    for size in (1, 5, 12, 100):
        reads.clear()
        sliced = results_table_from_store(natural, [F], ["y", "z"], keys, read, slice_size=size)
        pd.testing.assert_frame_equal(sliced, whole)
        assert sliced.to_csv(index=False) == whole.to_csv(index=False)
        assert max(reads) == min(size, len(keys)) and sum(reads) == len(keys)
