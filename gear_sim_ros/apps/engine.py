"""A small map interface over Dask distributed: run ``fn`` on many items, results as they come.

The dataset command (:mod:`.dataset`) runs its cases through it, and any other
batch of independent jobs (a study's sweeps) can too::

    for out in run_map(simulate, cases, workers=2):       # a local cluster, 2 processes
        print(out.key, out.result if out.ok else out.error)

* ``workers=N`` (default: this machine's core count) starts a Dask
  ``LocalCluster`` of N worker processes with one thread each (the work is the
  compiled kernel: more threads per process would only share the cores),
  bound to 127.0.0.1, with no dashboard;
* ``scheduler="tcp://HOST:8786"`` uses an existing cluster instead (its workers
  must have this package installed: they import ``fn`` by name);
* ``workers=0`` runs the items one after the other in this process, without
  Dask (debugging, or a machine without the ``dataset`` extra).

``warm`` is run once in every worker process before its first item (a Dask
worker plugin: workers that join later run it too), so a compiled kernel is
loaded before the first item, not inside it. Items are submitted in the order
given; outcomes arrive in completion order. A failing item is an outcome with
its error (one line), never an exception of the map: the other items go on.

Needs ``dask`` and ``distributed`` (the ``dataset`` extra) unless ``workers=0``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from ..errors import GearSimError

#: the Dask setting that the local cluster unsets (see Engine.__enter__)
PRE_SPAWN_TRIM = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"
#: how long an existing cluster may take to offer its first worker
WAIT_FOR_WORKERS_S = 60.0


class EngineError(GearSimError):
    """The engine cannot start (no Dask installed, no scheduler, no worker)."""


@dataclass
class Outcome:
    """One item done: ``result`` if ``ok``, else ``error`` (one line)."""

    index: int              # position in the items given
    key: str
    result: object = None
    error: str | None = None
    wall_s: float = 0.0     # since the map started

    @property
    def ok(self) -> bool:
        return self.error is None


def one_line(e: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0] if text else ''}".rstrip(": ")[:500]


def _require_dask() -> None:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise EngineError("Dask distributed is not installed: pip install "
                          "'gear_sim_ros[dataset]' (or use --workers 0 to run in this "
                          "process)") from None


@contextlib.contextmanager
def sigint_ignored(sigterm: bool = False) -> Iterator[None]:
    """SIGINT ignored in this process for the block (the main thread only; elsewhere a
    no-op). Ctrl-C reaches every process of the terminal's group: the local workers,
    started while SIGINT is ignored, inherit that (and Python then installs no
    KeyboardInterrupt of its own in them), so only this process stops on it, and
    shuts the cluster down, instead of each worker printing a traceback. The dataset
    writes its manifest under it, so a second Ctrl-C cannot cut it short.

    ``sigterm``: SIGTERM is held too (never inherited: workers must stay stoppable)
    and, if one came, its handler runs after the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    came: list[int] = []
    old_term = signal.signal(signal.SIGTERM, lambda signum, _f: came.append(signum)) \
        if sigterm else None
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
            if came and callable(old_term):
                old_term(came[0], None)


def check_scheduler(address: str) -> None:
    """Refuse a scheduler address that is malformed or does not answer, in a few
    seconds (Dask's own connect waits 20 s): one EngineError line."""
    import socket
    from urllib.parse import urlsplit
    u = urlsplit(address)
    try:
        port = u.port
    except ValueError:
        port = None
    if u.scheme not in ("tcp", "tls") or not u.hostname or port is None:
        raise EngineError(f"--scheduler = {address!r} is not allowed: an address "
                          "tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786) is needed")
    try:
        socket.create_connection((u.hostname, port), timeout=3.0).close()
    except OSError as e:
        raise EngineError(f"--scheduler {address}: cannot connect ({e.strerror or e}); is "
                          f"a scheduler running there (dask scheduler --host {u.hostname} "
                          f"--port {port})?") from None


def _warm_plugin(fn: Callable[[], object]) -> Any:
    from distributed.diagnostics.plugin import WorkerPlugin

    class WarmUp(WorkerPlugin):
        """Runs ``fn`` once in each worker process, before its first task."""

        name = "gear-sim-warm-up"

        def __init__(self, fn: Callable[[], object]) -> None:
            self.fn = fn

        def setup(self, worker: Any) -> None:
            self.fn()

    return WarmUp(fn)


class Engine:
    """A started engine (``with Engine(...) as e: e.map(...)``); times its start-up.

    ``startup_s``: starting the cluster (or connecting to it) and ``warm_s``
    the warm-up on every worker, both measured by ``__enter__``.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None,
                 warm: Callable[[], object] | None = None) -> None:
        if scheduler is None:
            workers = (os.cpu_count() or 1) if workers is None else int(workers)
            if workers < 0:
                raise EngineError(f"workers = {workers} is not allowed: must be >= 0 "
                                  "(0: in this process)")
        self.workers, self.scheduler, self.warm = workers, scheduler, warm
        self.client: Any = None
        self.cluster: Any = None
        self.startup_s = self.warm_s = 0.0
        self.n_workers = 0

    @property
    def in_process(self) -> bool:
        return self.scheduler is None and self.workers == 0

    def describe(self) -> str:
        if self.in_process:
            return "this process (no Dask)"
        if self.scheduler:
            return f"Dask cluster at {self.scheduler}, {self.n_workers} worker(s)"
        return f"local Dask cluster of {self.n_workers} worker process(es), one thread each"

    def __enter__(self) -> Engine:
        t0 = time.perf_counter()
        if self.in_process:
            if self.warm:
                try:
                    self.warm()
                except Exception as e:
                    raise EngineError(f"the warm-up failed: {one_line(e)}") from e
            self.warm_s = time.perf_counter() - t0
            self.n_workers = 1
            return self
        _require_dask()
        import logging

        from distributed import Client, LocalCluster
        try:
            if self.scheduler:
                try:
                    self.client = Client(self.scheduler, timeout="20s")
                except OSError as e:
                    raise EngineError(f"--scheduler {self.scheduler}: cannot connect "
                                      f"({one_line(e)})") from None
                try:
                    self.client.wait_for_workers(1, timeout=WAIT_FOR_WORKERS_S)
                except TimeoutError:
                    raise EngineError(f"--scheduler {self.scheduler}: no worker connected "
                                      f"within {WAIT_FOR_WORKERS_S:g} s (start one: dask "
                                      f"worker {self.scheduler} --nthreads 1)") from None
            else:
                import dask
                # Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536, which turns
                # off glibc's adaptive mmap threshold: every large numpy array is then a
                # fresh mmap, and the integrator ran 5-10 % slower in a worker than here
                with dask.config.set({PRE_SPAWN_TRIM: None}), sigint_ignored():
                    # no dashboard; the scheduler's plain HTTP server (health,
                    # metrics) would still try port 8787 first: any free loopback port
                    self.cluster = LocalCluster(
                        n_workers=self.workers, threads_per_worker=1, processes=True,
                        host="127.0.0.1", dashboard_address=None,
                        scheduler_kwargs={"dashboard": False,
                                          "dashboard_address": "127.0.0.1:0"},
                        silence_logs=logging.CRITICAL)
                self.client = Client(self.cluster)
            self.n_workers = len(self.client.scheduler_info()["workers"])
            self.startup_s = time.perf_counter() - t0
            if self.warm:
                t1 = time.perf_counter()
                try:
                    self.client.register_plugin(_warm_plugin(self.warm))
                except Exception as e:      # a broken install on a worker, for one
                    raise EngineError(f"the warm-up failed on a worker: {one_line(e)}") \
                        from e
                self.warm_s = time.perf_counter() - t1
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        client, cluster, self.client, self.cluster = self.client, self.cluster, None, None
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

    def map(self, fn: Callable[..., Any], items: Iterable[Any],
            keys: Iterable[str] | None = None, args: tuple = ()) -> Iterator[Outcome]:
        """``fn(item, *args)`` for every item; outcomes in completion order."""
        items = list(items)
        keys = [str(k) for k in keys] if keys is not None else [str(i) for i in
                                                                  range(len(items))]
        if len(keys) != len(items) or len(set(keys)) != len(keys):
            raise ValueError("keys must be unique, one per item")
        t0 = time.perf_counter()
        if self.in_process:
            for i, (item, key) in enumerate(zip(items, keys, strict=True)):
                try:
                    out = Outcome(i, key, result=fn(item, *args))
                except Exception as e:          # the run goes on; the caller reports it
                    out = Outcome(i, key, error=one_line(e))
                out.wall_s = time.perf_counter() - t0
                yield out
            return
        from distributed import as_completed
        # a token per map: two runs on one cluster never share a task by its key
        token = uuid.uuid4().hex[:8]
        futures, pending = {}, set()
        for i, (item, key) in enumerate(zip(items, keys, strict=True)):
            f = self.client.submit(fn, item, *args, key=f"{key}-{token}", pure=False)
            futures[f.key] = (i, key)
            pending.add(f)
        try:
            for f in as_completed(list(pending)):
                pending.discard(f)
                i, key = futures[f.key]
                if f.status == "finished":
                    out = Outcome(i, key, result=f.result())
                else:
                    out = Outcome(i, key, error=one_line(f.exception()))
                f.release()
                out.wall_s = time.perf_counter() - t0
                yield out
        finally:
            # stopped early (Ctrl-C, a consumer that breaks): drop what is left
            if pending and self.client is not None:
                self.client.cancel(list(pending), force=True)


def run_map(fn: Callable[..., Any], items: Iterable[Any], *, keys: Iterable[str] | None = None,
            workers: int | None = None, scheduler: str | None = None,
            warm: Callable[[], object] | None = None, args: tuple = (),
            progress: Callable[[Outcome, int, int], object] | None = None) -> Iterator[Outcome]:
    """Start an engine, map ``fn`` over ``items``, stop it; ``progress(outcome, done,
    total)`` after each item. See the module's text for the arguments."""
    items = list(items)
    with Engine(workers, scheduler, warm) as engine:
        for done, out in enumerate(engine.map(fn, items, keys, args), 1):
            if progress is not None:
                progress(out, done, len(items))
            yield out
