import hashlib
from importlib import resources
from pathlib import Path

from handsynth.report.paper import paper_cases, paper_numbers

SHARED = Path(__file__).resolve().parents[2] / "shared" / "reference" / "paper-numbers.toml"
SHA256 = "d0fc71d1ad7e4ad1b575cfd534721e24c079594dd367817531468b72b5f7d158"
"""Of shared/reference/paper-numbers.toml when it was copied into the package (2026-12)."""


def test_shipped_numbers_are_the_shared_reference():
    """The package's copy is the project's reference: byte for byte where ../shared is
    beside the checkout, by its recorded digest where it is not (an sdist, a CI clone)."""
    shipped = resources.files("handsynth").joinpath("data/paper-numbers.toml").read_bytes()
    if SHARED.exists():
        assert shipped == SHARED.read_bytes()
    assert hashlib.sha256(shipped).hexdigest() == SHA256


def test_cases_cover_tables_3_5_and_symmetric_hand():
    cases = paper_cases()
    labels = [c.label for c in cases]
    assert len(cases) == 15 and labels[-1] == "symmetric"
    assert sum(lab.startswith("table3") for lab in labels) == 10
    # §5.4 of the paper: the symmetric hand's 83,566 fully and 38,749 under-actuated poses
    assert cases[-1].fa == paper_numbers()["symmetric"]["fa"] == 83566
    assert cases[-1].ua == 38749
    assert all(c.ua < c.fa for c in cases)
