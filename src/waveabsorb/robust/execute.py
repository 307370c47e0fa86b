"""Running the chunks: in this process, on a local Dask cluster, or on an existing
``dask.distributed`` scheduler — Dask's own machinery, nothing home-made.

* ``serial``: one chunk after another here (for debugging, and for the smallest runs);
* ``processes`` (the default): a ``distributed.LocalCluster`` of one single-threaded
  worker process per core, started and stopped by the campaign;
* ``tcp://host:port``: a ``distributed.Client`` on that scheduler.

Results are written as each chunk finishes (``as_completed``), so an interrupted run keeps
every finished chunk. The evaluation is deterministic, so the three give the same numbers.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from waveabsorb.robust.evaluate import Campaign, evaluate_chunk
from waveabsorb.robust.sampling import Chunk

CONNECT_TIMEOUT_S = 5.0
_ADDRESS = re.compile(r"^[a-z][a-z0-9+.-]*://\S+$")


def run_chunks(
    campaign: Campaign,
    pending: list[Chunk],
    client,
    done: Callable[[int, dict], None],
) -> None:
    """Evaluate ``pending`` chunks and hand each result to ``done(index, columns)``: here,
    one after another (``client`` ``None``), or on the ``distributed.Client`` given
    (:func:`connect`)."""
    if not pending:
        return
    if client is None:
        for chunk in pending:
            done(chunk.index, evaluate_chunk(campaign, chunk.first, chunk.values))
        return
    from distributed import as_completed

    remote = client.scatter(campaign, broadcast=True)
    futures = {
        client.submit(evaluate_chunk, remote, c.first, c.values, pure=False): c.index
        for c in pending
    }
    for future in as_completed(futures):
        done(futures[future], future.result())


def check_scheduler(scheduler: str) -> str:
    """``serial``, ``processes`` or an address ``SCHEME://HOST:PORT``, else a ValueError."""
    if scheduler in ("serial", "processes"):
        return scheduler
    if _ADDRESS.match(str(scheduler)):
        from urllib.parse import urlsplit

        try:
            _ = urlsplit(scheduler).port  # a port beyond 65535, a bracket left open
        except ValueError as exc:
            raise ValueError(f"scheduler {scheduler!r} is no address ({exc})") from None
        return scheduler
    raise ValueError(
        f"scheduler {scheduler!r} is not serial, processes or a scheduler's address tcp://HOST:PORT"
    )


@contextmanager
def connect(scheduler: str, tasks: int) -> Iterator:
    """The client to run ``tasks`` chunks on: ``None`` for ``serial`` or no task, else a
    :func:`dask_client`. Opened before a campaign touches its folder, so a scheduler that
    cannot be reached leaves nothing behind."""
    check_scheduler(scheduler)
    if scheduler == "serial" or tasks == 0:
        yield None
        return
    with dask_client(scheduler, tasks) as client:
        yield client


@contextmanager
def dask_client(scheduler: str, tasks: int) -> Iterator:
    """A ``distributed.Client``: on a ``LocalCluster`` of one single-threaded worker process
    per core (at most ``tasks``) for ``"processes"``, started and stopped here; otherwise on
    the scheduler at that address. Both are closed on leaving."""
    from distributed import Client, LocalCluster

    cluster = None
    if scheduler == "processes":
        workers = max(1, min(os.cpu_count() or 1, tasks))
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValueError(
                f"scheduler {scheduler!r} cannot be reached ({type(exc).__name__}): give a "
                "running dask scheduler's tcp://host:port, 'processes' or 'serial'"
            ) from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
