from pathlib import Path

import pytest

from handsynth.paper import paper_cases, paper_numbers

SHARED = Path(__file__).resolve().parents[2] / "shared" / "reference" / "paper-numbers.toml"


def test_shipped_numbers_are_the_shared_reference():
    if not SHARED.exists():
        pytest.skip("../shared is not beside this checkout")
    from importlib import resources

    shipped = resources.files("handsynth").joinpath("data/paper-numbers.toml").read_text()
    assert shipped == SHARED.read_text()


def test_cases_cover_tables_3_5_and_symmetric_hand():
    cases = paper_cases()
    labels = [c.label for c in cases]
    assert len(cases) == 15 and labels[-1] == "symmetric"
    assert sum(lab.startswith("table3") for lab in labels) == 10
    assert cases[-1].fa == paper_numbers()["symmetric"]["fa"] == 83566
    assert all(c.ua < c.fa for c in cases)
