"""Property: whatever links, foreign files and read-only files an output folder holds, no command changes
anything outside it, nor any file, folder or link it did not write.

Each example builds a tree in the output folder (a fresh one, or one a `doe run` finished: then only
at names it does not hold, which are hobm-doe's own), runs one
command (with or without --force) and compares, byte for byte, the folder outside and every entry the
example placed. A command may refuse (exit 2, one line, no traceback) or succeed (exit 0).
"""

from __future__ import annotations

import os
import shutil
import stat

import pytest

from doe.cli import main
from folder_checks import tree

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

#: names hobm-doe writes (in a folder it did not make, the user may have files of these names too)
PRODUCT = ["results.csv", "design.csv", "manifest.json", "runs.lock", "runs.sqlite", "report.html",
           "figures/limit_map.png", "traces/1.csv", "workspace/workspace.json", "surrogate_x.json"]
#: names hobm-doe never writes
USER = ["notes.txt", "figures/myplot.png", "traces/mydata.csv", "workspace/my.json", "sub/deep/x.txt",
        "figures/sub/y.svg"]
#: folders hobm-doe writes into, which a link may stand for
FOLDERS = ["figures", "traces", "workspace"]

#: links are refused outright, so they are drawn less often: the other examples get to run
KINDS = st.one_of(st.sampled_from(["file", "readonly"]), st.sampled_from(["file", "readonly"]),
                  st.sampled_from(["link-file", "link-dir", "link-dangling"]))
entries = st.lists(st.tuples(st.sampled_from(PRODUCT + USER + FOLDERS), KINDS),
                   min_size=1, max_size=5, unique_by=lambda e: e[0])
commands = st.sampled_from([("run", "--quiet"), ("run", "--quiet", "--force"), ("design",), ("design", "--force"),
                            ("report",), ("augment", "--add", "lhs:2")])


def _place(out, outside, name, kind) -> bool:
    p = out / name
    if any(q.is_symlink() or (q.exists() and not q.is_dir()) for q in [*p.parents][: len(p.parents) - len(out.parents) - 1]):
        return False  # a parent is already a link or a file: nothing can be placed under it
    if p.exists() or p.is_symlink():
        return False
    p.parent.mkdir(parents=True, exist_ok=True)
    if kind in ("file", "readonly"):
        p.write_bytes(f"the user's {name}".encode())
        if kind == "readonly":
            p.chmod(stat.S_IRUSR)
    elif kind == "link-file":
        p.symlink_to(outside / "victim.txt")
    elif kind == "link-dir":
        p.symlink_to(outside / "dir", target_is_directory=True)
    else:
        p.symlink_to(outside / "missing")
    return True


def _entries(out, placed) -> dict:
    """What the example placed, as it is now: content, link target, mode."""
    now = {}
    for name in placed:
        p = out / name
        if p.is_symlink():
            now[name] = ("link", os.readlink(p))
        elif p.is_file():
            now[name] = ("file", p.read_bytes(), stat.S_IMODE(p.stat().st_mode))
        else:
            now[name] = ("missing",)
    return now


@pytest.fixture(scope="module")
def finished_folder(tmp_path_factory):
    """A folder a `doe run` of the fake study finished (copied for each example)."""
    from sim_backend import registry

    registry.BACKENDS["fake_hobm"] = "fakebackend:FakeBackend"
    from doe_cases import FAKE_STUDY

    base = tmp_path_factory.mktemp("finished")
    study = base / "study.toml"
    study.write_text(FAKE_STUDY.replace("fit = false", "fit = false\ntraces = true"))
    assert main(["run", str(study), "--out", str(base / "out"), "--quiet"]) == 0
    return study, base / "out"


@SETTINGS
@given(placed=entries, command=commands, start=st.sampled_from(["fresh", "finished"]))
def test_no_command_changes_what_it_does_not_own(finished_folder, tmp_path_factory, capsys, placed, command, start):
    study, done = finished_folder
    root = tmp_path_factory.mktemp("case")
    outside, out = root / "outside", root / "out"
    (outside / "dir").mkdir(parents=True)
    (outside / "victim.txt").write_text("precious")
    (outside / "dir" / "1.csv").write_text("precious too")
    (outside / "dir" / "limit_map.png").write_bytes(b"\x89PNG precious")
    if start == "finished":
        shutil.copytree(done, out, symlinks=True)
    else:
        out.mkdir()
    mine = []
    for name, kind in placed:
        # a name the finished folder already holds is hobm-doe's (recorded): _place leaves it
        if _place(out, outside, name, kind):
            mine.append(name)
    before_outside, before_mine = tree(outside), _entries(out, mine)
    name, *opts = command
    args = [name, str(out), *opts] if name in ("report", "augment") else [name, str(study), "--out", str(out), *opts]
    if name == "augment":
        args += ["--study", str(study)]
    capsys.readouterr()
    try:
        code = main(args)
    finally:
        for p in out.rglob("*"):  # let the next example's clean-up remove read-only files
            if p.is_file() and not p.is_symlink():
                p.chmod(stat.S_IRUSR | stat.S_IWUSR)
    err = capsys.readouterr().err
    hypothesis.event(f"{start} {name} exit {code}" + (" " + err.split(": refused, ")[-1][:40] if code else ""))
    assert code in (0, 2), err
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert tree(outside) == before_outside
    after = _entries(out, mine)
    # a read-only file's mode is put back by the clean-up above: compare content and kind
    assert {k: v[:2] for k, v in after.items()} == {k: v[:2] for k, v in before_mine.items()}
