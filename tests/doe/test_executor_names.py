"""The executor (what runs the work) by its name: [execution] executor and --executor, backend as the old name."""

from __future__ import annotations

import pytest

from doe.cli import main
from doe.cli_values import ArgumentError, fmt, parse_sets
from doe.study import load_study

EXECUTION = "[execution]\n"


def _with_execution(write_study, body: str):
    return write_study(replace=[("[analysis]", EXECUTION + body + "\n[analysis]")])


def test_executor_key_is_read(write_study):
    assert load_study(_with_execution(write_study, 'executor = "local"')).execution.executor == "local"
    assert load_study(write_study()).execution.executor == "local"  # the default


def test_backend_is_accepted_as_the_old_name(write_study):
    s = load_study(_with_execution(write_study, 'backend = "dask"\nscheduler = "tcp://h:1"'))
    assert s.execution.executor == "dask" and s.execution.scheduler == "tcp://h:1"


@pytest.mark.parametrize("command", ["run", "design"])
def test_backend_and_executor_together_are_refused_naming_the_key(command, write_study, tmp_path,
                                                                  monkeypatch, capsys):
    path = _with_execution(write_study, 'executor = "local"\nbackend = "local"')
    monkeypatch.chdir(tmp_path)
    assert main([command, str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"doe {command}: error: {path}: [execution.backend]: 'backend' is the old name "
                   "of 'executor'; give only executor")
    assert not (tmp_path / "reports").exists()


def test_unknown_executor_lists_the_allowed_ones(write_study, capsys):
    path = _with_execution(write_study, 'executor = "slurm"')
    assert main(["design", str(path)]) == 2
    assert "[execution.executor]: found 'slurm'; allowed: 'local', 'dask'" in capsys.readouterr().err


def test_dask_executor_without_scheduler_is_refused_before_any_folder(write_study, tmp_path, capsys):
    path = _with_execution(write_study, 'executor = "dask"')
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    assert capsys.readouterr().err.strip() == (
        "doe run: error: the dask executor needs the address of a running scheduler: "
        "--scheduler tcp://HOST:PORT (or [execution] scheduler)")
    assert not out.exists()


@pytest.mark.parametrize("option", ["--executor", "--backend"])
def test_executor_option_and_its_old_name_choose_dask(option, write_study, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(write_study()), "--out", str(out), "--quiet", option, "dask"]) == 2
    assert "the dask executor needs the address of a running scheduler" in capsys.readouterr().err
    assert not out.exists()


def test_executor_and_backend_options_together_are_refused(write_study, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(write_study()), "--out", str(out), "--quiet",
                 "--executor", "local", "--backend", "local"]) == 2
    assert capsys.readouterr().err.strip() == (
        "doe run: error: --backend is the old name of --executor; give only --executor")
    assert not out.exists()


# -- the one --set parser and the one formatter every command uses --------------------------------

def test_set_parser_reads_numbers_vectors_and_words():
    got = parse_sets(["friction=-2.5", "mass=30", "a=1e-3", "start=[1.3, -1.2, 1]", "elbow=left"])
    assert got == {"friction": -2.5, "mass": 30.0, "a": 0.001, "start": [1.3, -1.2, 1], "elbow": "left"}
    assert isinstance(got["mass"], float)
    assert parse_sets(["x=-7"], numbers_only=True) == {"x": -7.0}


@pytest.mark.parametrize("items, numbers_only, message", [
    (["mass=1", "mass=2"], False, "--set gives 'mass' twice"),
    (["mass"], False, "--set 'mass': expected NAME=VALUE"),
    (["=3"], False, "--set '=3': expected NAME=VALUE"),
    (["mass=nan"], False, "--set mass must be finite, got 'nan'"),
    (["start=[1, x]"], False, "--set start must be a vector of finite numbers"),
    (["mass=ten"], True, "--set mass must be a number, got 'ten'"),
])
def test_set_parser_refuses_with_one_line(items, numbers_only, message):
    with pytest.raises(ArgumentError) as exc:
        parse_sets(items, numbers_only=numbers_only)
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_formatter_numbers_vectors_and_points():
    assert fmt(1.23456) == "1.235"
    assert fmt([0.0, -0.6, 2.3]) == "[0.000, -0.600, 2.300]"
    assert fmt({"friction": 10.0, "mass": 30.5}, "g") == "friction = 10, mass = 30.5"
    assert fmt(146.40551, "10.3f") == "   146.406"
