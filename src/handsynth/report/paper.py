"""The numbers the paper publishes, against the engines (the numbers and their designs live in
:mod:`handsynth.hands.published`, re-exported here).

The package ships a copy of ``shared/reference/paper-numbers.toml`` (``data/``), so
nothing here needs the source tree at run time.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..hands.published import PaperCase, paper_cases, paper_numbers, published_case  # noqa: F401 - re-exported

__all__ = ["PaperCase", "Comparison", "paper_numbers", "paper_cases", "published_case", "compare_with_paper",
           "format_comparison"]  # fmt: skip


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
    from ..engines import ENGINES, workspace
    from ..grid import PAPER_GRID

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
