"""The shipped studies and the annotated example load, design, and are documented key by key."""

from __future__ import annotations

import tomllib

import pytest

from doe_cases import REPO
from doe.runner import prepare_design
from doe.designs import DESIGNS, option_names

STUDIES = sorted((REPO / "studies").glob("*.toml"))


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.name)
def test_shipped_study_loads_and_designs(path):
    plan = prepare_design(path)
    assert len(plan.table) >= 2
    assert plan.table.run_id.tolist() == list(range(1, len(plan.table) + 1))


def _keys(tree, prefix=""):
    for k, v in tree.items():
        yield k
        if isinstance(v, dict) and k not in ("model", "trajectory"):
            yield from _keys(v)
        if isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                yield from _keys(item)


def test_every_key_of_the_annotated_example_is_documented():
    example = tomllib.loads((REPO / "studies" / "annotated_example.toml").read_text())
    doc = (REPO / "docs" / "study_files.md").read_text()
    for key in set(_keys(example)) - {"friction", "mass"}:  # limit-check table entries
        assert f"`{key}`" in doc or f"[{key}]" in doc or f"[[{key}]]" in doc, key
    for option in {o for t in DESIGNS for o in option_names(t)} | set(DESIGNS):
        assert f"`{option}`" in doc or f'"{option}"' in doc, option
