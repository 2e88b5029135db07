"""Browser views of a workspace (issue 12): Plotly figures, the standalone page, the explorer's parts.

Needs the ``viz`` extra (plotly; the explorer also dash): ``import handsynth`` does not.
"""

from .views import KINDS, WorkspaceViews, workspace_views

__all__ = ["KINDS", "WorkspaceViews", "workspace_views"]
