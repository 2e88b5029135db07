"""The Dask cluster a sweep or an optimization runs on.

By default a local cluster: a scheduler in this process and one worker *process* a
core, each started as ``python -m dask spec`` (Dask's own worker entry point) in a session
of its own. Unlike multiprocessing's ``spawn`` (what ``LocalCluster`` uses), that never
imports the user's ``__main__`` again, so ``handsynth.sweep.run(...)`` works in a plain
script without an ``if __name__ == "__main__":`` guard, and Ctrl-C reaches this process
alone. ``--scheduler`` connects to a running cluster instead (:func:`connect`). Either
way, a worker that leaves mid-run is reported on stderr (:func:`watch_workers`); the
scheduler runs its tasks again on the others.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import sys
import threading
from collections.abc import Iterator
from typing import Any

from ..design import ParameterError

__all__ = ["connect", "cluster", "n_workers", "watch_workers", "SCHEDULER_TIMEOUT", "WORKER_START_TIMEOUT"]

SCHEDULER_TIMEOUT = 10.0
"""Seconds to wait for a ``--scheduler`` to answer before giving up."""
WORKER_START_TIMEOUT = 120.0
"""Seconds the local cluster's workers are given to start and connect."""
WORKER_DEATH_TIMEOUT = "60s"
"""A local worker whose scheduler is gone (this process was killed) exits after this long."""


def connect(address: str, timeout: float = SCHEDULER_TIMEOUT) -> Any:
    """A Dask client of the scheduler at ``address``, or :class:`ParameterError` in one line.

    The address is checked first (``tcp://host:port``); then the connection is given
    ``timeout`` seconds. Nothing listening, a server that is not a Dask scheduler (an HTTP
    server, say) and an unreachable host all end in the same one-line error.
    """
    from dask.distributed import Client
    from distributed.comm.addressing import parse_address, parse_host_port

    if not isinstance(address, str) or not address.strip():
        raise ParameterError(f"--scheduler = {address!r} is empty; give tcp://host:port")
    try:
        scheme, loc = parse_address(address, strict=False)
        if scheme in ("tcp", "tls"):
            host, port = parse_host_port(loc)
            if not host or not 0 < int(port) < 65536:
                raise ValueError("host or port")
    except (ValueError, TypeError):
        raise ParameterError(f"--scheduler = {address!r} is not an address like tcp://host:8786") from None
    # Client's own timeout covers the TCP connect but not the handshake: a server that
    # accepts and then says nothing (an HTTP server) would hold it forever. So the whole
    # connection gets ``timeout`` seconds, in a helper thread.
    box: dict[str, Any] = {}

    def attempt() -> None:
        try:
            box["client"] = Client(address, timeout=timeout, set_as_default=False)
        except BaseException as exc:  # noqa: BLE001 - reported below
            box["error"] = exc

    worker = threading.Thread(target=attempt, name="handsynth-connect", daemon=True)
    with _Quiet():  # distributed logs every failed try at length; the one line below says it all
        worker.start()
        worker.join(timeout + 2.0)
    if "client" in box:
        return box["client"]
    exc = box.get("error")
    why = (str(exc).splitlines()[0] if str(exc) else type(exc).__name__) if exc else "no handshake"
    raise ParameterError(f"--scheduler = {address!r}: no Dask scheduler answered within {timeout:g} s ({why[:120]})")


def n_workers(client: Any) -> int:
    """Workers of a Dask cluster (1 when it cannot tell)."""
    try:
        return max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:  # noqa: BLE001 - only a batch size depends on it
        return 1


class _Quiet:
    """distributed's loggers at CRITICAL for a while (they log every failed try at length)."""

    NAMES = ("distributed", "distributed.client", "distributed.comm", "distributed.deploy", "distributed.scheduler")

    def __enter__(self) -> None:
        self.loggers = [logging.getLogger(n) for n in self.NAMES]
        self.levels = [lg.level for lg in self.loggers]
        for lg in self.loggers:
            lg.setLevel(logging.CRITICAL)

    def __exit__(self, *exc: object) -> None:
        for lg, level in zip(self.loggers, self.levels, strict=True):
            lg.setLevel(level)


def _worker_class() -> type:
    from distributed.deploy.subprocess import SubprocessWorker

    class DetachedWorker(SubprocessWorker):
        """Dask's ``SubprocessWorker`` (``python -m dask spec``), started in a session of its
        own with no standard input: a Ctrl-C in the terminal reaches the client alone, which
        closes the cluster."""

        async def _start(self) -> None:
            import json

            spec = json.dumps({"cls": self.worker_class, "opts": {**self.worker_kwargs}})
            cmd = [sys.executable, "-m", "dask", "spec", self.scheduler, "--spec", spec]
            self.process = await asyncio.create_subprocess_exec(
                *cmd, stdin=asyncio.subprocess.DEVNULL, start_new_session=True
            )

    return DetachedWorker


@contextlib.contextmanager
def watch_workers(client: Any, stream: Any = None) -> Iterator[list[str]]:
    """Report on ``stream`` (stderr) each worker that leaves the cluster unexpectedly while
    the block runs; yields the list of their addresses.

    Listens to the scheduler's own event log (topic ``all``, action ``remove-worker``), so
    it sees a worker killed or lost on any cluster, local or remote.
    """
    lost: list[str] = []

    def on_event(event: tuple[float, Any]) -> None:
        msg = event[1] if isinstance(event, tuple) and len(event) == 2 else None
        if not isinstance(msg, dict) or msg.get("action") != "remove-worker" or msg.get("expected"):
            return
        address = str(msg.get("worker", "?"))
        lost.append(address)
        tasks = len(msg.get("processing-tasks") or ())
        again = f"its {tasks} task(s) in flight run again on the others" if tasks else "it had no task in flight"
        print(f"handsynth: Dask worker {address} was lost; {again}", file=stream or sys.stderr, flush=True)

    try:
        client.subscribe_topic("all", on_event)
    except Exception:  # noqa: BLE001 - an old or foreign scheduler: run without the report
        yield lost
        return
    try:
        yield lost
    finally:
        with contextlib.suppress(Exception):
            client.unsubscribe_topic("all")


@contextlib.contextmanager
def cluster(client: Any, workers: int | None, engine: str) -> Iterator[tuple[Any, int | None]]:
    """The Dask client to compute on, and the engine threads each task may use.

    ``client`` itself if given (threads: Numba's default); else a local cluster on
    loopback of ``workers`` worker processes (default one a core), closed on exit, whose
    tasks share the cores (``cores // workers`` threads each). The fast engine's kernels
    are compiled (or loaded) here first, so that workers find them in the cache instead of
    compiling them side by side. Workers lost while the block runs are reported.
    """
    if engine == "fast":
        from ..engines.fast_engine import warm_up

        warm_up()
    if client is not None:
        with watch_workers(client):
            yield client, None
        return
    from dask.distributed import Client, Scheduler, SpecCluster

    cores = os.cpu_count() or 1
    n = workers or cores
    worker_class = _worker_class()
    options = {"nthreads": 1, "host": "127.0.0.1", "death_timeout": WORKER_DEATH_TIMEOUT,
               "silence_logs": logging.WARNING}  # fmt: skip
    spec = {i: {"cls": worker_class, "options": {"worker_class": "distributed.Worker", "worker_kwargs": options}}
            for i in range(n)}  # fmt: skip
    scheduler = {
        "cls": Scheduler,
        "options": {"host": "127.0.0.1", "port": 0, "dashboard": False, "dashboard_address": "127.0.0.1:0"},
    }
    with _Quiet():
        local = SpecCluster(workers=spec, scheduler=scheduler, silence_logs=logging.WARNING, name="handsynth")
    try:
        own = Client(local, set_as_default=False)
        try:
            own.wait_for_workers(n, timeout=WORKER_START_TIMEOUT)
            with watch_workers(own):
                yield own, max(1, cores // n)
        finally:
            with _Quiet():
                own.close()
    finally:
        with _Quiet():  # the workers are killed: none says it lost its scheduler
            local.close()
