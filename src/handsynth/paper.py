"""The numbers the paper publishes, and the designs they belong to.

The package ships a copy of ``shared/reference/paper-numbers.toml`` (``data/``), so
nothing here needs the source tree at run time.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources

from .design import HandDesign, ManipulationParams

__all__ = ["PaperCase", "Comparison", "paper_numbers", "paper_cases", "published_case", "compare_with_paper",
           "format_comparison"]  # fmt: skip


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


@dataclass(frozen=True)
class Comparison:
    """Our workspace sizes beside the published ones for one :class:`PaperCase`."""

    case: PaperCase
    fa: int
    ua: int

    @property
    def fa_rel(self) -> float:
        """Relative difference of the fully actuated size, ``ours / paper - 1``."""
        return self.fa / self.case.fa - 1.0

    @property
    def ua_rel(self) -> float:
        """Relative difference of the under-actuated size, ``ours / paper - 1``."""
        return self.ua / self.case.ua - 1.0


def compare_with_paper(grid=None, options=None, *, engine: str | None = None, progress=None) -> list[Comparison]:
    """Evaluate every :func:`paper_cases` design at its published ``(Kr, Tr)``.

    Parameters
    ----------
    grid : PoseGrid, optional
        Default the paper grid.
    options : ModelOptions, optional
        Default the ``paper`` reading.
    engine : str, optional
        Default engine if None.
    progress : callable(done, total), optional
        Called after each design.
    """
    from .engines import ENGINES, workspace
    from .grid import PAPER_GRID

    out = []
    cases = paper_cases()
    for k, case in enumerate(cases):
        res = workspace(case.design, case.params, grid or PAPER_GRID, options, engine=engine or ENGINES[0])
        out.append(Comparison(case, res.fully_actuated, res.under_actuated))
        if progress is not None:
            progress(k + 1, len(cases))
    return out


def format_comparison(rows: list[Comparison]) -> str:
    """A plain-text table: design, published and our sizes, relative differences."""
    lines = [
        f"{'case':<11}{'Pr':>5}{'l':>6}{'Or':>5}{'alpha':>7}{'beta':>7}{'Kr':>4}{'Tr':>5}"
        f"{'FA paper':>10}{'FA ours':>9}{'diff':>8}{'UA paper':>10}{'UA ours':>9}{'diff':>8}"
    ]
    for r in rows:
        d, m = r.case.design, r.case.params
        lines.append(
            f"{r.case.label:<11}{d.Pr:>5g}{d.l:>6g}{d.Or:>5g}{d.alpha:>7.3f}{d.beta:>7.3f}{m.Kr:>4g}{m.Tr:>5g}"
            f"{r.case.fa:>10,}{r.fa:>9,}{r.fa_rel:>+8.1%}{r.case.ua:>10,}{r.ua:>9,}{r.ua_rel:>+8.1%}"
        )
    return "\n".join(lines)
