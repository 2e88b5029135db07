"""How a workspace result draws itself: the engines' :class:`~handsynth.engines.result.WorkspaceResult`
has ``plot()`` and ``figure()``, whose drawing lives above the engines; imported by
:mod:`handsynth` so that they are registered before any result exists."""

from __future__ import annotations

from .engines.result import register_presenter
from .report.workspace_plot import plot_result
from .viz.figures import result_figure

register_presenter("plot", plot_result)
register_presenter("figure", result_figure)
