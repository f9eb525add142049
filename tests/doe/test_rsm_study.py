"""Study-file keys of the RSM additions: [analysis] model (and the hash rule for new keys)."""

from __future__ import annotations

import pytest

from doe.study import load_study
from doe.errors import StudyError


def test_analysis_model_is_read_and_checked(write_study):
    st = load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "first-order"')]))
    assert st.analysis.model == "first-order"
    assert load_study(write_study()).analysis.model == "quadratic"
    with pytest.raises(StudyError, match=r"\[analysis.model\].*'cubic'.*'quadratic', 'first-order', 'interaction'"):
        load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "cubic"')]))


def test_default_model_leaves_the_study_hash_alone(write_study):
    plain = load_study(write_study())
    explicit = load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "quadratic"')]))
    other = load_study(write_study(replace=[("target = 120.0", 'target = 120.0\nmodel = "interaction"')]))
    assert plain.hash() == explicit.hash() != other.hash()
