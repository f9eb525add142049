"""Names that cannot collide in the tables, and every documented seed."""

from __future__ import annotations

import pytest


FRICTION = 'name = "friction"'


@pytest.mark.parametrize("name, needle", [
    ("peak_effort", "name of a response"),                 # results.csv: factor column = response column
    ("peak_effort_after_stop", "name of a response"),      # a response of the model, listed or not
    ("mass_coded", "'_coded'"),                            # design.csv: another factor's coded column
    ("friction_coded", "'_coded'"),
    ("run_id", "not run_id, status or reason"),
    ("status", "not run_id, status or reason"),
    ("reason", "not run_id, status or reason"),
    ("friction\\n", "identifier"),                         # a trailing newline (TOML escape)
    ("fric\\ttion", "identifier"),
    ("fric\\u0000tion", "identifier"),
])
def test_factor_names_that_would_clash_are_refused(study_file, refused, tmp_path, name, needle):
    study = study_file((FRICTION, f'name = "{name}"'))
    refused(["design", study, "--out", tmp_path / "out"], str(study), "[factors[0].name]", needle)


def test_study_name_with_a_trailing_newline_is_refused(study_file, refused, tmp_path):
    study = study_file(('name = "cable_lift_ccd"', 'name = "cable_lift_ccd\\n"'))
    refused(["design", study, "--out", tmp_path / "out"], "[study.name]", "folder-safe")


@pytest.mark.parametrize("seed", [2**32, 2**64])
def test_any_documented_seed_makes_the_design_and_the_workspace(study_file, tmp_path, seed, capsys):
    """A seed beyond 32 bits (`[study] seed = 4294967296`) makes the design and the workspace maps:
    every seeded generator takes it, the column placement's samples too."""
    from doe.cli import main

    study = study_file(("seed = 20261212", f"seed = {seed}"), design='type = "lhs"\nruns = 12')
    assert main(["design", str(study), "--out", str(tmp_path / "d")]) == 0
    if seed == 2**32:
        assert main(["workspace", str(study), "--out", str(tmp_path / "ws")]) == 0
        assert (tmp_path / "ws" / "workspace.json").is_file()


# -- inconsistencies found before simulating -------------------------------
def test_analysis_response_not_among_the_responses_is_refused(study_file, refused, tmp_path):
    study = study_file(('response = "peak_effort"', 'response = "peak_effort_typo"'))
    refused(["run", study, "--out", tmp_path / "out", "--quiet"], str(study), "[analysis.response]",
            "'peak_effort_typo'", "'peak_effort_motion'")


def test_analysis_response_the_model_has_but_the_study_does_not_list_is_refused(study_file, refused, tmp_path):
    study = study_file(('[[responses]]\nname = "peak_effort"\n', ""),
                       ('response = "peak_effort"', 'response = "peak_effort"'))
    refused(["run", study, "--out", tmp_path / "out", "--quiet"], "[analysis.response]", "'peak_effort'")


def test_no_dwell_with_an_after_stop_response_is_refused(study_file, refused, tmp_path):
    study = study_file(("dwell = 3.0", "dwell = 0.0"))
    refused(["run", study, "--out", tmp_path / "out", "--quiet"], "[trajectory.dwell]",
            "peak_effort_after_stop", "undefined")


def test_no_dwell_without_an_after_stop_response_is_fine(study_file, tmp_path):
    from doe.study import load_study

    study = study_file(("dwell = 3.0", "dwell = 0.0"), ('[[responses]]\nname = "peak_effort_after_stop"\n', ""))
    assert load_study(study).responses == ("peak_effort", "peak_effort_motion", "peak_effort_horizontal",
                                           "peak_effort_accelerating", "peak_effort_braking")
    # without the after-stop peak the declared maximum is incomplete: refinement fits the peak itself
    assert load_study(study).refine.kind == "gp"


def test_a_factor_that_fixed_values_override_is_refused(study_file, refused, tmp_path):
    study = study_file(('elbow = "right"', 'elbow = "right"\nfriction1 = 10.0\nfriction2 = 12.0'))
    refused(["design", study, "--out", tmp_path / "out"], "[factors[0].name]", "no effect",
            "friction1", "friction2")


def test_one_joint_fixed_leaves_the_factor_its_effect(study_file, tmp_path):
    from doe.study import load_study

    study = study_file(('elbow = "right"', 'elbow = "right"\nfriction1 = 10.0'))
    assert load_study(study).factor_names[0] == "friction"
