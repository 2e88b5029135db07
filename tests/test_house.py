"""The package's own structure: floors that import only downward, no import cycle between its
modules, and the compiled kernels' cache kept in step with the helpers they compile in.

Every import counts: at module level, inside functions and under ``if TYPE_CHECKING:`` (an
annotation is a dependency too: it is what a reader must know first)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "handsynth"

FLOORS = (
    ("base", ("handsynth._version", "handsynth._extras", "handsynth.design", "handsynth.expr", "handsynth.io",
              "handsynth.progress", "handsynth.grid")),
    ("hands", ("handsynth.hands",)),
    ("model", ("handsynth.model",)),
    ("engines", ("handsynth.engines",)),
    ("manipulate", ("handsynth.manipulate",)),
    ("uses", ("handsynth.sweep", "handsynth.optimize", "handsynth.interop", "handsynth.report", "handsynth.viz")),
    ("front", ("handsynth", "handsynth._presenters", "handsynth.__main__", "handsynth.cli")),
)  # fmt: skip
"""The floors, lowest first: a module imports its own floor's modules and those below, never
one above. ``handsynth`` is the package's ``__init__`` alone."""


def _modules(package: Path = PACKAGE) -> dict[str, Path]:
    out = {}
    for f in package.rglob("*.py"):
        parts = list(f.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _imports(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the package modules it imports, anywhere in it. ``from . import sub`` imports
    the submodule, not the package's ``__init__``; a module's import of its own package's
    ``__init__`` (which Python runs first anyway) is left out."""
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, f in mods.items():
        pkg = m if f.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)] if node.level else []
                target = ".".join(base + ([node.module] if node.module else [])) if node.level else node.module
                subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods]
                if len(subs) < len(node.names) and target in mods:
                    graph[m].add(target)
                graph[m].update(subs)
            elif isinstance(node, ast.Import):
                graph[m].update(a.name for a in node.names if a.name in mods)
        graph[m].discard(m)
        graph[m] = {t for t in graph[m] if not (mods[t].name == "__init__.py" and m.startswith(t + "."))}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        path.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                return path[path.index(w) :] + [w]
            if w not in state and (found := visit(w)):
                return found
        state[v] = 2
        path.pop()
        return None

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found
    return None


def _floor(module: str) -> int:
    """The floor of ``module``: its longest prefix among :data:`FLOORS` (``handsynth`` only itself)."""
    best, length = None, -1
    for k, (_, prefixes) in enumerate(FLOORS):
        for pre in prefixes:
            hit = module == pre if pre == "handsynth" else module == pre or module.startswith(pre + ".")
            if hit and len(pre) > length:
                best, length = k, len(pre)
    if best is None:
        raise AssertionError(f"{module} is on no floor: add it to FLOORS")
    return best


def _upward(graph: dict[str, set[str]]) -> list[str]:
    return [f"{m} ({FLOORS[_floor(m)][0]}) -> {t} ({FLOORS[_floor(t)][0]})"
            for m in sorted(graph) for t in sorted(graph[m]) if _floor(t) > _floor(m)]  # fmt: skip


def test_no_import_cycle_between_modules():
    found = _cycle(_imports(_modules()))
    assert found is None, " -> ".join(found)


def test_imports_only_go_downward():
    assert _upward(_imports(_modules())) == []


def test_the_engines_import_neither_viz_report_nor_manipulate():
    graph = _imports(_modules())
    bad = [f"{m} -> {t}" for m in graph if m.startswith("handsynth.engines") for t in graph[m]
           if t.split(".")[1] in ("viz", "report", "manipulate", "cli", "sweep", "optimize", "interop")]  # fmt: skip
    assert bad == []


def test_a_planted_cycle_and_an_upward_import_are_found():
    """The checks above on today's graph with one import planted: ``engines.result`` drawing its
    plot through ``report.workspace_plot`` (which imports it back), as it did before issue 27."""
    graph = _imports(_modules())
    assert "handsynth.engines.result" in graph["handsynth.report.workspace_plot"]
    graph["handsynth.engines.result"].add("handsynth.report.workspace_plot")
    assert _cycle(graph) is not None
    assert _upward(graph) == ["handsynth.engines.result (engines) -> handsynth.report.workspace_plot (uses)"]


def test_the_cycle_detector_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_annotation_and_function_imports_count(tmp_path):
    """An import under ``if TYPE_CHECKING:`` or inside a function is an edge of the graph."""
    pkg = tmp_path / "handsynth"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .b import X\n")
    (pkg / "b.py").write_text("def f():\n    from . import a\n")
    graph = _imports(_modules(pkg))
    assert graph["handsynth.a"] == {"handsynth.b"} and graph["handsynth.b"] == {"handsynth.a"}
    assert _cycle(graph) == ["handsynth.a", "handsynth.b", "handsynth.a"]


def test_every_kernel_module_drops_its_cache_when_a_helper_it_compiles_in_changes():
    """Numba keys a kernel's cache to its own file: a kernel module that imports another's
    compiled helpers must name it in ``_numba_cache._COMPILED_WITH``, or a stale cache would load
    after the helper (the pose routine, the contact model) changed."""
    from handsynth.engines._numba_cache import _COMPILED_WITH

    compiled = {"pose_kernel", "fast_kernels", "stability_kernels", "manipulation_kernels"}
    graph = _imports(_modules())
    for name in compiled:
        deps = {t.rsplit(".", 1)[1] for t in graph[f"handsynth.engines.{name}"]} & compiled
        assert deps == set(_COMPILED_WITH.get(name, ())), name
