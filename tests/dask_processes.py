"""A Dask cluster started as users start one: ``dask scheduler`` and ``dask worker``
processes on loopback, with a client that is never the process's default."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

DASK = str(Path(sys.executable).with_name("dask"))


WORKER_DEATH_TIMEOUT = 20
"""Seconds a test worker retries a scheduler that is gone before it exits (issue 39 item 37)."""


def die_with_parent() -> None:
    """In the child, before it runs: SIGKILL when the process that started it dies (Linux's
    ``PR_SET_PDEATHSIG``), so a killed test run leaves no scheduler or worker behind; in a
    session of its own (``start_new_session``) a Ctrl-C still reaches only the test run. Not
    SIGTERM: dask closes gracefully on it, and with the suite's other tests running a worker was
    still closing 30 s after its parent died (it holds nothing a kill loses)."""
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class DaskProcesses:
    """``dask scheduler`` and ``n`` ``dask worker --no-nanny`` processes (one thread each), each
    dying with the process that started it (:func:`die_with_parent`), the workers also when
    their scheduler has been gone :data:`WORKER_DEATH_TIMEOUT` s."""

    def __init__(self, logs: Path, n_workers: int = 2) -> None:
        from dask.distributed import Client

        self.logs = Path(logs)
        self.logs.mkdir(parents=True, exist_ok=True)
        self.address = f"tcp://127.0.0.1:{free_port()}"
        port = self.address.rsplit(":", 1)[1]
        self.scheduler = self._start("scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard")
        self.workers: list[subprocess.Popen] = []
        deadline = time.monotonic() + 60
        while True:  # the scheduler is up once it accepts connections
            try:
                self.client = Client(self.address, timeout=5, set_as_default=False)
                break
            except OSError:
                if time.monotonic() > deadline or self.scheduler.poll() is not None:
                    raise
                time.sleep(0.2)
        for _ in range(n_workers):
            self.add_worker()

    def _start(self, *argv: str) -> subprocess.Popen:
        log = open(self.logs / f"{argv[0]}-{time.monotonic_ns()}.log", "w")  # noqa: SIM115 - closed with the process
        return subprocess.Popen([DASK, *argv], stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, preexec_fn=die_with_parent)  # fmt: skip

    def add_worker(self) -> subprocess.Popen:
        """Start one more worker and wait until the scheduler has it."""
        n = len(self.client.scheduler_info()["workers"])
        proc = self._start("worker", self.address, "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1",
                           "--death-timeout", str(WORKER_DEATH_TIMEOUT))  # fmt: skip
        self.workers.append(proc)
        self.client.wait_for_workers(n + 1, timeout=60)
        return proc

    def worker_pids(self) -> list[int]:
        return sorted(self.client.run(os.getpid).values())

    def kill_worker(self) -> int:
        """SIGKILL the oldest living worker; returns its pid."""
        proc = next(p for p in self.workers if p.poll() is None)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        return proc.pid

    def close(self) -> None:
        self.client.close()
        for proc in [*self.workers, self.scheduler]:
            if proc.poll() is None:
                proc.terminate()
        for proc in [*self.workers, self.scheduler]:
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
