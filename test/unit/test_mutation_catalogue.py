"""The mutation catalogues (bench/mutants_*.py) still apply to the code: every edit's old text
occurs exactly once in its file, in order, so that a change of the code that moves a mutated
line fails here, in the suite, instead of stopping bench/mutations.py later."""
import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _runner():
    spec = importlib.util.spec_from_file_location("_mutation_runner", REPO / "bench" /
                                                  "mutations.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


RUNNER = _runner()
CATALOGUE, _ = RUNNER.load_catalogues(REPO / "bench")


def test_every_catalogue_is_there_and_not_empty():
    names = {entry[0] for entry in CATALOGUE}
    assert names == set(RUNNER.CATALOGUES)
    assert len(CATALOGUE) >= 190


@pytest.mark.parametrize("entry", CATALOGUE, ids=[f"{e[0]}:{e[1]}" for e in CATALOGUE])
def test_each_mutation_applies_once_to_todays_code(entry):
    _, mid, _, edits, _ = entry
    assert RUNNER.apply_edits(REPO, edits, write=False) == [], mid
