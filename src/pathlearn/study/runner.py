"""Running a study: in this process, or on a Dask cluster through a ``distributed.Client``.

The client ships each task to the workers as a small dict spec (:mod:`.jobs`): per robot one
identification task and, when eq4 or ours is studied, one training task; then one task per job,
which Dask runs where its robot's results are (or copies them there: a few kB of models and
filter coefficients). Training once per robot rather than once per job is what makes the grid
cheap: learning the training path takes about 20 times as long as running a path with its
feedforward (README, "Studies").
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from .jobs import evaluate, failed_row, identify_robot, robot_key, row_columns, train, training_key, warm_up
from .spec import job_key, read_spec
from .store import ResultsFolder, frame, require

__all__ = ["connect", "run"]

#: Scheduling priorities: training first (it unblocks a robot's eq4 and ours jobs), then the long
#: "learn" jobs, then the short feedforward runs that fill the gaps at the end.
PRIORITY = {"identify": 30, "train": 20, "learn": 10, "eq4": 0, "ours": 0}


def run(spec, client=None, *, out=None, progress: bool = True, summary: bool = True):
    """Run a study and return its table, one row per job.

    Parameters
    ----------
    spec : str or path of a study file, the dict it holds, or a :class:`~.spec.Study`
        (:func:`~.spec.read_spec`; the layout in :mod:`pathlearn.study.spec`).
    client : distributed.Client, optional
        Runs the jobs on its cluster (:func:`~pathlearn.study.connect` makes one). None: every job
        in this process, one after the other.
    out : str or path, optional
        The results folder (:mod:`.store`): each job's row is written there as it finishes, the
        jobs whose rows are there already are not run again, and at the end ``results.parquet``
        and (with ``summary``) ``summary.md`` and its figures. None: nothing is written.
    progress : bool
        A progress bar on stderr, advanced as jobs finish.
    summary : bool
        Write the Markdown summary and its figures into ``out``.

    Returns
    -------
    pandas.DataFrame, one row per job of the study in the grid's order
    (:attr:`~.spec.Study.jobs`), the columns of :func:`~.jobs.row_columns`: the axes, the
    figures, ``iterations``, wall times (s) and ``error`` (missing, ``<NA>``, for a job that
    succeeded; its figures are missing for one that failed). The same study gives the same
    rows on any number of workers, the ``*wall_s`` columns aside.

    Raises
    ------
    FileNotFoundError, FormatError, TypeError : a bad ``spec`` (:func:`~.spec.read_spec`)
    ImportError : pandas, pyarrow (with ``out``) or distributed (with a client) missing; the
        message says ``pip install pathlearn[study]``
    """
    study = read_spec(spec)
    require("pandas")
    columns = row_columns(study.measure)
    jobs = study.jobs
    keys = [job_key(job) for job in jobs]
    folder = None if out is None else ResultsFolder(out, columns)
    found = set() if folder is None else folder.finished() & set(keys)
    todo = [(key, job) for key, job in zip(keys, jobs) if key not in found]
    if folder is not None:
        folder.start(study)
    rows: dict[str, dict[str, Any]] = {}
    start = time.perf_counter()

    from tqdm.auto import tqdm

    with tqdm(total=len(jobs), initial=len(found), desc=f"study {study.name}", unit="job", disable=not progress, file=sys.stderr) as bar:
        failed = 0

        def finished(row: dict[str, Any]) -> None:
            nonlocal failed
            rows[row["key"]] = row
            if folder is not None:
                folder.write(row)
            failed += row["error"] is not None
            if failed:
                bar.set_postfix(failed=failed)
            bar.update(1)

        if todo:
            if client is None:
                _in_process(todo, finished)
            else:
                _on_cluster(client, todo, finished)
    elapsed = time.perf_counter() - start
    earlier = {} if folder is None else folder.read(found)
    table = frame([rows[key] if key in rows else earlier[key] for key in keys], columns)
    if folder is not None:
        folder.write_results(table)
        if summary:
            from .summary import write_summary

            workers = "this process" if client is None else f"{len(client.nthreads())} Dask workers"
            write_summary(table, folder.out, study=study, ran=len(todo), found=len(found), elapsed_s=elapsed, where=workers)
    return table


def _in_process(todo: list[tuple[str, dict]], finished: Callable[[dict], None]) -> None:
    """Every job in this process, in the grid's order, each robot identified and trained once."""
    warm_up()
    identified: dict[str, Any] = {}
    trained: dict[str, Any] = {}
    for _, job in todo:
        rk = robot_key(job)
        if rk not in identified:
            identified[rk] = identify_robot(job["robot"], job["learning"])
        tk = None
        if job["method"] != "learn":
            tk = training_key(job)
            if tk not in trained:
                trained[tk] = train(job["robot"], job["learning"], job["training"], identified[rk])
        finished(evaluate(job, identified[rk], None if tk is None else trained[tk]))


def _on_cluster(client, todo: list[tuple[str, dict]], finished: Callable[[dict], None]) -> None:
    """Every job on ``client``'s cluster; rows handed to ``finished`` as the jobs finish."""
    distributed = require("distributed")
    from ._dask import WarmUp

    client.register_plugin(WarmUp(), name=WarmUp.name)
    identified: dict[str, Any] = {}
    trained: dict[str, Any] = {}
    futures = {}
    for key, job in todo:
        rk = robot_key(job)
        if rk not in identified:
            identified[rk] = client.submit(
                identify_robot, job["robot"], job["learning"], key=f"pathlearn-identify-{rk}", pure=False, priority=PRIORITY["identify"]
            )
        training = None
        if job["method"] != "learn":
            tk = training_key(job)
            if tk not in trained:
                trained[tk] = client.submit(
                    train, job["robot"], job["learning"], job["training"], identified[rk], key=f"pathlearn-train-{tk}", pure=False, priority=PRIORITY["train"]
                )
            training = trained[tk]
        future = client.submit(evaluate, job, identified[rk], training, key=f"pathlearn-job-{key}", pure=False, priority=PRIORITY[job["method"]])
        futures[future] = job
    identified.clear()  # the scheduler keeps what the jobs still need, and forgets it after
    trained.clear()
    try:
        for future in distributed.as_completed(list(futures), loop=client.loop):
            job = futures.pop(future)
            if future.status == "finished":
                finished(future.result())
            else:  # the task could not run (a worker died, the cluster failed): recorded, the study goes on
                exc = future.exception()
                finished(failed_row(job, f"the cluster: {type(exc).__name__}: {' '.join(str(exc).split())}"))
            future.release()
    finally:
        if futures:  # interrupted: stop what is queued
            client.cancel(list(futures))


@contextmanager
def connect(*, workers: int | None = None, scheduler: str | None = None, timeout: float = 10.0) -> Iterator:
    """A ``distributed.Client`` of a new local cluster of ``workers`` processes (one thread each;
    default one per core), or of the running scheduler at the address ``scheduler``
    (``"tcp://host:8786"``): ``with connect(workers=2) as client: run(spec, client)``. On leaving,
    it closes the client and the cluster it started (a scheduler's cluster goes on).

    Raises
    ------
    ValueError : both given, a bad ``workers``, a scheduler that does not answer in ``timeout`` s
    ImportError : distributed missing (the message says ``pip install pathlearn[study]``)
    """
    distributed = require("distributed")
    if scheduler is not None:
        if workers is not None:
            raise ValueError("workers: not with scheduler (the scheduler's cluster has its own workers)")
        try:
            client = distributed.Client(scheduler, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"scheduler: cannot connect to {scheduler}: {' '.join(str(exc).split())}") from None
        with client:
            yield client
        return
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    # every task goes to a worker as soon as it is ready, ordered there by PRIORITY: with the
    # default root-task queuing the identification of the later robots waits behind the jobs
    # of the first ones, and a worker idles at the end (bench_study.py: 13 % of its time)
    with require("dask").config.set({"distributed.scheduler.worker-saturation": "inf"}):
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    with cluster:
        with distributed.Client(cluster, set_as_default=False) as client:
            yield client
