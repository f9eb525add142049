"""The workspace analysis' cache (doe.campaign.workspace, doe.folder.cache): shared, verified, never trusted blindly.

Each test has a cache folder of its own (``HOBM_DOE_CACHE_DIR``). The
analysis is counted by wrapping :func:`sim_backend.workspace.analyse_workspace`
(what a miss calls); the outputs are compared byte for byte.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import sim_backend.workspace as ws
from doe.campaign import workspace as cws
from doe.cli import main
from doe.folder import cache

STUDIES = Path(__file__).resolve().parents[2] / "studies"
OUTPUTS = ("workspace.json", "workspace_top.png", "workspace_side.png")


@pytest.fixture
def own_cache(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", str(root))
    return root


def _counted(monkeypatch, module, name: str) -> list[int]:
    """Wrap ``module.name`` to count its calls; the count, as a list of one counter."""
    count = [0]
    real = getattr(module, name)

    def counted(*a, **k):
        count[0] += 1
        return real(*a, **k)

    monkeypatch.setattr(module, name, counted)
    return count


@pytest.fixture
def analyses(monkeypatch):
    """The number of analyses computed (cache misses) so far, as a list of one counter."""
    return _counted(monkeypatch, ws, "analyse_workspace")


def _study(tmp_path: Path, name: str, replace=()) -> Path:
    text = (STUDIES / "coupled_torques.toml").read_text()
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def _workspace(study: Path, out: Path) -> dict[str, bytes]:
    assert main(["workspace", str(study), "--out", str(out)]) == 0
    return {n: (out / n).read_bytes() for n in OUTPUTS}


def _entries(root: Path) -> list[Path]:
    return sorted(p for p in (root / "workspace").iterdir()) if (root / "workspace").is_dir() else []


def test_a_hit_computes_nothing_and_writes_the_same_bytes_as_no_cache(tmp_path, own_cache, analyses, monkeypatch):
    study = _study(tmp_path, "coupled")
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", "off")
    without = _workspace(study, tmp_path / "off")
    assert analyses[0] == 1 and not own_cache.exists()  # switched off: nothing written anywhere

    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", str(own_cache))
    assert _workspace(study, tmp_path / "miss") == without
    assert analyses[0] == 2 and len(_entries(own_cache)) == 1
    assert _workspace(study, tmp_path / "hit") == without
    assert analyses[0] == 2  # the hit computed nothing


def test_a_corrupted_or_edited_entry_is_computed_again_never_trusted(tmp_path, own_cache, analyses):
    study = _study(tmp_path, "coupled")
    first = _workspace(study, tmp_path / "a")
    (entry,) = _entries(own_cache)
    data = entry / cache.DATA_NAME
    good_data, good_doc = data.read_bytes(), (entry / cache.ENTRY_NAME).read_text()

    # one byte of the arrays flipped: recomputed, the same outputs, the entry written anew and valid
    raw = bytearray(good_data)
    raw[len(raw) // 2] ^= 0xFF
    data.write_bytes(bytes(raw))
    assert _workspace(study, tmp_path / "b") == first and analyses[0] == 2
    assert data.read_bytes() == good_data

    # a scalar edited in entry.json (the digest left as it was): recomputed too
    doc = json.loads(good_doc)
    doc["meta"]["placement"]["gain"]["value"] = 99.0
    (entry / cache.ENTRY_NAME).write_text(json.dumps(doc))
    assert _workspace(study, tmp_path / "c") == first and analyses[0] == 3

    # a half-written entry (no data file): recomputed
    data.unlink()
    assert _workspace(study, tmp_path / "d") == first and analyses[0] == 4
    assert cache.read_entry(cws.CACHE_KIND, entry.name) is not None  # and whole again


def test_two_studies_of_one_geometry_share_one_entry(tmp_path, own_cache, analyses):
    a = _study(tmp_path, "a")
    b = _study(tmp_path, "b", replace=[('name = "coupled_torques"', 'name = "another_study"')])
    assert _workspace(a, tmp_path / "a") == _workspace(b, tmp_path / "b")
    assert analyses[0] == 1 and len(_entries(own_cache)) == 1


def test_another_geometry_has_another_key_and_entry(tmp_path, own_cache, analyses):
    task = _task(_study(tmp_path, "a"))
    moved = _task(_study(tmp_path, "b", replace=[("hobm_base = [-2.2, -0.2]", "hobm_base = [-2.2, -0.25]")]))
    assert cws.cache_key(task) != cws.cache_key(moved)
    assert cws.cache_key(task) == cws.cache_key(ws.CooperativeTask.from_dict(task))  # a dict or parsed: one key
    # so do the seed, the thresholds and the objective of the analysis
    keys = {cws.cache_key(task), cws.cache_key(task, seed=1), cws.cache_key(task, hobm_min_margin=0.2),
            cws.cache_key(task, lwr_min_margin=0.05), cws.cache_key(task, objective="area")}
    assert len(keys) == 5


def _task(study: Path) -> dict:
    from doe.commands.workspace import task_of
    from doe.study import load_study

    return task_of(load_study(study))


def test_the_cache_folder_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("HOBM_DOE_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_root() == tmp_path / "xdg" / "hobm-doe"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_root() == tmp_path / "home" / ".cache" / "hobm-doe"
    for off in ("off", "OFF", "0", "false", "no", "none"):
        monkeypatch.setenv("HOBM_DOE_CACHE_DIR", off)
        assert cache.cache_root() is None and cache.write_entry("workspace", "0" * 64, {}, b"") is None
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", str(tmp_path / "mine"))
    assert cache.cache_root() == tmp_path / "mine"
    # a key or kind that is not a plain name never becomes a path
    assert cache.entry_folder("workspace", "../../etc") is None and cache.entry_folder("../x", "0" * 64) is None


def test_an_unwritable_cache_is_skipped_not_an_error(tmp_path, monkeypatch, analyses):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", str(blocker / "cache"))
    study = _study(tmp_path, "coupled")
    _workspace(study, tmp_path / "out")
    assert analyses[0] == 1 and blocker.read_text() == "not a folder"


def test_the_test_session_never_uses_the_users_cache():
    import os

    root = cache.cache_root()
    assert root is not None and Path(os.environ["HOBM_DOE_CACHE_DIR"]) == root
    assert Path.home() / ".cache" not in [root, *root.parents]


def test_the_path_check_of_doe_design_is_computed_once_per_geometry_and_gives_the_same_design(
        own_cache, tmp_path, monkeypatch):
    """``doe design`` checks the path too: its margins are kept, a second study of the geometry reads them."""
    import sim_backend.workspace.margins as wm

    count = [0]
    real = wm.check_task

    def counted(*a, **k):
        count[0] += 1
        return real(*a, **k)

    monkeypatch.setattr(ws, "check_task", counted)
    a, b = _study(tmp_path, "a"), _study(tmp_path, "b", replace=[("seed = ", "seed = 1")])
    assert main(["design", str(a), "--out", str(tmp_path / "da")]) == 0
    assert count[0] == 1
    assert main(["design", str(b), "--out", str(tmp_path / "db")]) == 0
    assert count[0] == 1  # another seed, the same path: the same margins
    # the margins read back are those computed, field for field
    from sim_backend.registry import get_backend

    backend = get_backend("coupled_lwr")
    task = backend.task(backend.prepare({}))
    import dataclasses

    import numpy as np

    kept, fresh = cws._read_margins(cws.margins_key(task)), real(task)
    for f in dataclasses.fields(fresh):
        k, v = getattr(kept, f.name), getattr(fresh, f.name)
        if isinstance(v, np.ndarray):
            assert k.dtype == v.dtype and np.array_equal(k, v, equal_nan=True), f.name
        else:
            assert repr(k) == repr(v), f.name
    # an entry that does not verify is computed again
    (entry,) = [p for p in own_cache.rglob("*") if p.is_file() and p.parent.parent.name == cws.MARGINS_KIND][:1]
    entry.write_bytes(entry.read_bytes()[:-1] + b"x")
    assert main(["design", str(a), "--out", str(tmp_path / "dc")]) == 0
    assert count[0] == 2
    assert (tmp_path / "dc" / "design.csv").read_bytes() == (tmp_path / "da" / "design.csv").read_bytes()


def _maps(root: Path) -> list[Path]:
    kind = root / cws.MAPS_KIND
    return sorted(kind.iterdir()) if kind.is_dir() else []


def test_the_maps_of_one_analysis_are_drawn_once_and_copied_byte_for_byte(tmp_path, own_cache, monkeypatch):
    import doe.report.fig_workspace as fw

    drawn = _counted(monkeypatch, fw, "write_workspace_maps")
    study = _study(tmp_path, "coupled")
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", "off")
    without = _workspace(study, tmp_path / "off")
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", str(own_cache))
    assert _workspace(study, tmp_path / "miss") == without and drawn[0] == 2
    (entry,) = _maps(own_cache)
    assert _workspace(study, tmp_path / "hit") == without and drawn[0] == 2  # copied, not drawn

    # a flipped byte of the stored files: drawn again, the same bytes, the entry whole again
    data = entry / cache.DATA_NAME
    good = data.read_bytes()
    raw = bytearray(good)
    raw[len(raw) // 3] ^= 0x01
    data.write_bytes(bytes(raw))
    assert _workspace(study, tmp_path / "bad") == without and drawn[0] == 3
    assert data.read_bytes() == good

    # an entry whose file list does not add up to its data (edited, digest recomputed): drawn again
    doc = json.loads((entry / cache.ENTRY_NAME).read_text())
    doc["meta"]["files"][0][1] += 1
    cache.write_entry(cws.MAPS_KIND, entry.name, doc["meta"], good)
    assert _workspace(study, tmp_path / "sizes") == without and drawn[0] == 4

    # the SVGs asked for are another entry; so is another analysis (another seed)
    assert cws.maps_key("a" * 64, True) != cws.maps_key("a" * 64, False) != cws.maps_key("b" * 64, False)


def test_doe_run_copies_the_maps_drawn_for_another_folder(tmp_path, own_cache):
    text = (STUDIES / "coupled_torques.toml").read_text()
    study = tmp_path / "coupled_design_only.toml"  # the campaign's steps up to the maps, nothing fitted
    study.write_text(text[:text.index("[refine]")].replace('[analysis]\n', '[analysis]\nfit = false\n', 1)
                     + text[text.index("[execution]"):])
    first, second = tmp_path / "one", tmp_path / "two"
    assert main(["run", str(study), "--out", str(first), "--quiet", "--no-report"]) == 0
    assert main(["run", str(study), "--out", str(second), "--quiet", "--no-report"]) == 0
    for name in ("workspace_top.png", "workspace_side.png"):
        assert (first / "workspace" / name).read_bytes() == (second / "workspace" / name).read_bytes()
    notes = json.loads((second / "timings.json").read_text())["notes"]
    assert any("workspace maps read from the cache" in n for n in notes)
    # the first run made them itself, in a second process beside the fit, through the cache
    first_notes = json.loads((first / "timings.json").read_text())["notes"]
    assert not any("workspace maps read from the cache" in n for n in first_notes)
    assert any("maps made beside the fit, in a second process" in n for n in first_notes)


def _design_only(tmp_path: Path) -> Path:
    text = (STUDIES / "coupled_torques.toml").read_text()
    study = tmp_path / "coupled_design_only.toml"
    study.write_text(text[:text.index("[refine]")].replace('[analysis]\n', '[analysis]\nfit = false\n', 1)
                     + text[text.index("[execution]"):])
    return study


def test_maps_made_beside_the_fit_are_the_bytes_drawn_without_any_cache(tmp_path, own_cache, monkeypatch):
    study = _design_only(tmp_path)
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", "off")
    assert main(["run", str(study), "--out", str(tmp_path / "off"), "--quiet", "--no-report"]) == 0
    monkeypatch.setenv("HOBM_DOE_CACHE_DIR", str(own_cache))
    assert main(["run", str(study), "--out", str(tmp_path / "beside"), "--quiet", "--no-report"]) == 0
    for name in OUTPUTS:
        assert (tmp_path / "beside" / "workspace" / name).read_bytes() == \
            (tmp_path / "off" / "workspace" / name).read_bytes()
    # the second process drew in a temporary folder of the cache and removed it: only the entries stay
    assert sorted(p.name for p in own_cache.iterdir()) == sorted([cws.CACHE_KIND, cws.MAPS_KIND, cws.MARGINS_KIND])


def test_a_failed_second_process_leaves_the_maps_to_the_step(tmp_path, own_cache, monkeypatch, capfd):
    import os

    import doe.pipeline as pipeline

    parent, real = os.getpid(), pipeline.draw_workspace_maps

    def only_here(analysis, folder, svg=False):
        if os.getpid() != parent:
            raise RuntimeError("the second process fails")
        return real(analysis, folder, svg=svg)

    monkeypatch.setattr(pipeline, "draw_workspace_maps", only_here)
    study = _design_only(tmp_path)
    out = tmp_path / "one"
    assert main(["run", str(study), "--out", str(out), "--quiet", "--no-report"]) == 0
    notes = json.loads((out / "timings.json").read_text())["notes"]
    assert not any("beside the fit" in n for n in notes)  # drawn by the step itself, as without it
    assert all((out / "workspace" / n).is_file() for n in OUTPUTS)
    assert "the second process fails" not in capfd.readouterr().err  # nothing said of it: nothing lost


@pytest.mark.parametrize("name", ["..", ".hidden.png", "../escape.png", "sub/top.png", ""])
def test_a_maps_entry_naming_a_file_outside_its_folder_is_not_trusted(tmp_path, own_cache, name):
    key = "c" * 64
    cache.write_entry(cws.MAPS_KIND, key, {"files": [[name, 3]]}, b"abc")  # verifies: the digest is its own
    folder = tmp_path / "maps"
    folder.mkdir()
    drawn = []

    def draw():
        drawn.append(1)
        (folder / "top.png").write_bytes(b"png")
        return [folder / "top.png"]

    files, hit = cws.cached_maps(key, folder, draw)
    assert not hit and drawn and files == [folder / "top.png"]
    written = [p for p in tmp_path.rglob("*") if p.is_file() and own_cache not in p.parents]
    assert written == [folder / "top.png"]  # nothing beside it, above it or hidden
