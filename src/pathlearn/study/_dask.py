"""What a study needs of ``distributed`` beyond the client: the workers' warm-up.

Imported only when a study runs on a cluster, so that ``pathlearn.study`` loads without Dask.
"""

from __future__ import annotations

import asyncio

from distributed import WorkerPlugin

from .jobs import warm_up


class WarmUp(WorkerPlugin):
    """On every worker, now and joining later: compile (or load from numba's cache) the kernels
    a job uses before its first job (:func:`~.jobs.warm_up`), in a thread so that the worker
    keeps answering the scheduler meanwhile (compiling takes half a minute on a fresh machine)."""

    name = "pathlearn-warm-up"

    async def setup(self, worker) -> None:
        await asyncio.to_thread(warm_up)
