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
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from waveabsorb.robust.evaluate import Campaign, evaluate_chunk
from waveabsorb.robust.sampling import Chunk

CONNECT_TIMEOUT_S = 5.0


def run_chunks(
    campaign: Campaign,
    pending: list[Chunk],
    scheduler: str,
    done: Callable[[int, dict], None],
) -> None:
    """Evaluate ``pending`` chunks and hand each result to ``done(index, columns)``."""
    if not pending:
        return
    if scheduler == "serial":
        for chunk in pending:
            done(chunk.index, evaluate_chunk(campaign, chunk.first, chunk.values))
        return
    from distributed import as_completed

    with dask_client(scheduler, len(pending)) as client:
        remote = client.scatter(campaign, broadcast=True)
        futures = {
            client.submit(evaluate_chunk, remote, c.first, c.values, pure=False): c.index
            for c in pending
        }
        for future in as_completed(futures):
            done(futures[future], future.result())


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
