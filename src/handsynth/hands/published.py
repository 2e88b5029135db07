"""The numbers the paper publishes and the designs they belong to (no evaluation here:
:mod:`handsynth.report.paper` compares them with the engines; a result's own view looks them up).

The package ships a copy of ``shared/reference/paper-numbers.toml`` (``data/``), so
nothing here needs the source tree at run time.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources

from ..design import HandDesign, ManipulationParams

__all__ = ["PaperCase", "paper_numbers", "paper_cases", "published_case"]


@dataclass(frozen=True)
class PaperCase:
    """A design with its published workspace sizes.

    Attributes
    ----------
    label : str
        E.g. ``table3[7]``, ``table5[0]``, ``symmetric``.
    design : HandDesign
    params : ManipulationParams
        The published ``(Kr, Tr)`` of its best under-actuated hand.
    fa, ua : int
        Published fully and under-actuated sizes.
    """

    label: str
    design: HandDesign
    params: ManipulationParams
    fa: int
    ua: int


@cache
def paper_numbers() -> dict:
    """The parsed ``paper-numbers.toml``."""
    text = resources.files("handsynth").joinpath("data/paper-numbers.toml").read_text()
    return tomllib.loads(text)


def published_case(design: object, params: ManipulationParams) -> tuple[PaperCase | None, bool]:
    """The paper's case whose geometry ``design`` is (to 1e-9), if any, and whether ``params``
    are its published ``Kr, Tr`` too (its under-actuated count is for those): ``(case, same)``.
    ``(None, False)`` for a general hand or an unpublished geometry."""
    if not isinstance(design, HandDesign):
        return None, False
    mine = [design.Pr, design.l, design.Or, design.alpha, design.beta]
    for case in paper_cases():
        d = case.design
        if all(abs(a - b) <= 1e-9 for a, b in zip([d.Pr, d.l, d.Or, d.alpha, d.beta], mine, strict=True)):
            same = abs(case.params.Kr - params.Kr) <= 1e-9 and abs(case.params.Tr - params.Tr) <= 1e-9
            return case, same
    return None, False


def paper_cases() -> list[PaperCase]:
    """Table 3's ten rows, Table 5's four and the symmetric hand of §5.4, in that order."""
    num = paper_numbers()
    third = math.pi / 3
    cases = [
        PaperCase(
            f"table3[{k}]",
            HandDesign(Pr=row["pr"], l=row["l"], Or=row["or"], alpha=third, beta=third),
            ManipulationParams(Kr=row["kr"], Tr=row["tr"]),
            row["fa"],
            row["ua"],
        )
        for k, row in enumerate(num["table3"])
    ]
    cases += [
        PaperCase(
            f"table5[{k}]",
            HandDesign(Pr=1.5, l=row["l"], Or=0.5, alpha=row["alpha"], beta=row["beta"]),
            ManipulationParams(Kr=7.0, Tr=row["tr"]),
            row["fa"],
            row["ua"],
        )
        for k, row in enumerate(num["table5"])
    ]
    s = num["symmetric"]
    cases.append(
        PaperCase(
            "symmetric",
            HandDesign(Pr=s["pr"], l=s["l"], Or=s["or"], alpha=s["alpha"], beta=s["beta"]),
            ManipulationParams(Kr=s["kr"], Tr=s["tr"]),
            s["fa"],
            s["ua"],
        )
    )
    return cases
