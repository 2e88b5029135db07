"""Shared fixtures: designs and poses used by several test files."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import settings

from handsynth import HandDesign, ModelOptions, get_grid
from handsynth.model.kinematics import solve_fingers

from .dask_processes import free_port

# CI runs every property test on the same examples: a red run can be rerun and debugged.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


HEAVY_FIXTURES = {"dask_processes", "client", "explorer", "explorer_results"}
"""Fixtures that start other processes: a Dask cluster (a scheduler and two workers), the
explorer's server, Chromium."""
HEAVY_FILES = {"test_browser.py", "test_explorer_http.py", "test_robustness.py", "test_store.py"}
ONE_WORKER_FILES = {"test_report.py"}
"""Files whose module-scoped fixtures write a whole report (about 40 s): one worker runs them."""


def pytest_collection_modifyitems(config, items):
    """Under ``pytest -n 2 --dist loadgroup`` (``make test``): every test that starts processes of
    its own (a cluster, the explorer, a browser) runs in one xdist worker, one after the other, so
    that on two cores they do not fight each other; the other worker takes the rest. The session
    fixtures (the cluster, the explorer) are then started once, in that worker."""
    for item in items:
        if HEAVY_FIXTURES & set(getattr(item, "fixturenames", ())) or item.path.name in HEAVY_FILES:
            item.add_marker(pytest.mark.xdist_group("processes"))
        elif item.path.name in ONE_WORKER_FILES:  # module fixtures that take a while: built once
            item.add_marker(pytest.mark.xdist_group(item.path.stem))


@pytest.fixture(scope="session")
def dask_processes(tmp_path_factory):
    """A Dask cluster as users run one: ``dask scheduler`` and two ``dask worker`` processes
    on loopback, shared by the sweep and optimizer tests (tests/dask_processes.py)."""
    pytest.importorskip(
        "distributed", reason="the Dask cluster tests need distributed (the base install has it; pip install -e .)"
    )
    from .dask_processes import DaskProcesses

    cluster = DaskProcesses(tmp_path_factory.mktemp("dask-logs"), n_workers=2)
    yield cluster
    cluster.close()


@pytest.fixture(scope="session")
def client(dask_processes):
    """The client of :func:`dask_processes`: never the process's default client, so code that
    looks for a default one fails here as it would for a user."""
    return dask_processes.client


@pytest.fixture(scope="session")
def explorer_results(tmp_path_factory):
    """The folder the test explorer's results browser may open (``--results``)."""
    return tmp_path_factory.mktemp("explorer-results")


@pytest.fixture(scope="session")
def explorer(explorer_results):
    """``handsynth explore`` on the coarse grid, started as users start it (a subprocess on a
    free loopback port, ``--results`` one folder): ``(url, process)``."""
    import subprocess
    import sys
    import time
    import urllib.request

    pytest.importorskip(
        "dash", reason="Dash (the viz extra) is not installed: pip install -e '.[viz]' (make test installs it)"
    )
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "handsynth", "explore", "--port", str(port), "--grid", "coarse",
                             "--results", str(explorer_results)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)  # fmt: skip
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 120
    try:
        while True:
            if proc.poll() is not None:
                raise AssertionError(f"explorer exited: {proc.stdout.read()[-2000:]}")
            try:
                with urllib.request.urlopen(url, timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.25)
        yield url, proc
    finally:
        proc.terminate()
        proc.wait(timeout=20)


@pytest.fixture
def symmetric() -> HandDesign:
    return HandDesign(Pr=1.5, l=0.5, Or=0.5, alpha=math.pi / 3, beta=math.pi / 3)


@pytest.fixture
def skewed() -> HandDesign:
    """A non-symmetric hand (alpha != beta), still mirror-symmetric about y = 0."""
    return HandDesign(Pr=1.25, l=0.45, Or=0.4, alpha=1.2, beta=0.9)


def kinematic_poses(design: HandDesign, n: int = 200, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Up to ``n`` kinematic poses of the coarse grid, picked at random (seeded)."""
    grid = get_grid("coarse")
    p, R = grid.poses(0, grid.n_poses)
    kin = np.flatnonzero(solve_fingers(design, ModelOptions(), p, R).kinematic)
    rng = np.random.default_rng(seed)
    pick = rng.choice(kin, size=min(n, len(kin)), replace=False)
    return p[pick], R[pick]


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """``handsynth ARGV`` in this process: (exit code, stdout, stderr)."""
    from handsynth.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err
