"""Atomic writes: a full disk leaves the old file intact and names the file."""

from __future__ import annotations

import errno
import json
import os
import shutil

import pandas as pd
import pytest

from doe.cli import main
from doe.folder.atomic import OutputError, atomic_path, write_bytes_atomic, write_csv, write_json, write_text_atomic


def fill(disk, leave: int = 0) -> None:
    """Fill the small disk but for about ``leave`` bytes."""
    st = os.statvfs(disk)
    free = st.f_bavail * st.f_frsize
    with open(disk / "filler", "wb") as f:
        f.write(b"\0" * max(free - leave, 0))


def leftovers(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_full_disk_keeps_old_file_and_names_it(small_disk):
    target = small_disk / "surrogate.json"
    target.write_text('{"old": true}\n')
    fill(small_disk)
    with pytest.raises(OutputError) as ei:
        write_text_atomic(target, "x" * 200_000)
    msg = str(ei.value)
    assert str(target) in msg and "No space left on device" in msg and "\n" not in msg
    assert target.read_text() == '{"old": true}\n'
    assert leftovers(small_disk) == []


def test_full_disk_csv_and_json(small_disk):
    fill(small_disk, leave=4096)
    big = pd.DataFrame({"a": range(20_000)})
    for writer, name, obj in ((write_csv, "results.csv", big),
                              (write_json, "timings.json", {"x": list(range(20_000))})):
        with pytest.raises(OutputError, match=name):
            writer(obj, small_disk / name)
        assert not (small_disk / name).exists()
    assert leftovers(small_disk) == []


def test_enospc_mid_write_simulated(tmp_path, monkeypatch):
    """Without a small disk: os.write fails after the first chunk, as a full disk does."""
    target = tmp_path / "report.html"
    target.write_bytes(b"old report")
    real_write, calls = os.write, []

    def failing_write(fd, data):
        calls.append(len(data))
        if len(calls) > 1:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(fd, bytes(data[:65536]))

    monkeypatch.setattr(os, "write", failing_write)
    with pytest.raises(OutputError) as ei:
        write_bytes_atomic(target, b"y" * 200_000)
    assert str(ei.value) == f"{target}: cannot write: No space left on device"
    assert target.read_bytes() == b"old report" and leftovers(tmp_path) == []


def test_atomic_path_for_writers_that_want_a_name(tmp_path):
    target = tmp_path / "sub" / "figure.svg"
    with atomic_path(target) as tmp:
        assert tmp.parent == target.parent and not target.exists()
        tmp.write_text("<svg/>")
    assert target.read_text() == "<svg/>"
    # a failing writer leaves nothing behind and the exception through
    with pytest.raises(ZeroDivisionError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            1 / 0
    assert target.read_text() == "<svg/>" and leftovers(target.parent) == []


def test_written_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        p = write_text_atomic(tmp_path / "a.txt", "a")
    finally:
        os.umask(old)
    assert p.stat().st_mode & 0o777 == 0o644


def test_csv_bytes_are_pandas_own(tmp_path):
    df = pd.DataFrame({"x": [0.1, 1 / 3, float("nan")], "s": ["a", "b,c", ""]})
    write_csv(df, tmp_path / "a.csv")
    df.to_csv(tmp_path / "b.csv", index=False)
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_doe_fit_on_full_disk_is_one_line_and_keeps_old_surrogate(write_study, tmp_path, small_disk,
                                                                  capsys):
    out = tmp_path / "out"
    assert main(["run", str(write_study()), "--out", str(out), "--quiet"]) == 0
    table = out / "results.csv"
    args = ["fit", str(table), "--factors", "friction,mass,acceleration", "--response", "peak_force",
            "--out", str(small_disk / "surrogate.json"), "--force"]  # the second call replaces the first's
    assert main(args) == 0
    old = (small_disk / "surrogate.json").read_bytes()
    json.loads(old)
    fill(small_disk)
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(small_disk / "surrogate.json") in err[0]
    assert "No space left on device" in err[0] and ".tmp" not in err[0]
    assert (small_disk / "surrogate.json").read_bytes() == old
    assert leftovers(small_disk) == []


def test_report_on_full_disk_names_the_file(write_study, tmp_path, small_disk, capsys):
    from doe.runner import run_campaign

    src = tmp_path / "out"
    run_campaign(write_study(replace=[("fit = false", "fit = true")]), out=src)  # the tables it copies
    folder = small_disk / "folder"
    folder.mkdir()
    for name in ("study.json", "design.csv", "results.csv", "validation.csv", "surrogate.json"):
        if (src / name).exists():
            shutil.copy(src / name, folder / name)
    fill(small_disk, leave=8192)
    capsys.readouterr()
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(folder) in err[0] and "No space left on device" in err[0]
    assert not (folder / "report.html").exists()
    assert leftovers(folder) == []
    if (folder / "figures").exists():
        assert leftovers(folder / "figures") == []
