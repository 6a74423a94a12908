"""Parallel EvalSim rollouts: this process and `workers - 1` forked ones.

A rollout is Drake's step around a good deal of Python (the push controller, the stop rules), so
threads share one GIL and gained little on 2 cores (a run of the 30-obstacle scene: 1.3 CPU
seconds a second). A RolloutPool forks its worker processes the first time a batch has more than
one job; they inherit the planner as it is then (its EvalSim diagrams included: nothing is
rebuilt or pickled but the jobs and their results). The calling process runs the first job of
every batch itself, unless that job was `start`ed in a worker ahead of the batch (then it runs the
second). Rollouts restore clean contexts, so a job's result does not depend on the
process that ran it. A pool lives for one `Pichs.plan` call (a context manager: its processes
end with it). Forking is Linux-only here (macOS frameworks are not fork-safe), and a daemonic
process may not have children (a Dask worker runs its jobs in one): elsewhere the jobs of a batch
run in threads (`can_fork`).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import sys
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor

_PLANNER = None  # a worker process's planner (inherited through fork)


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)
FORK = sys.platform.startswith("linux")  # worker processes by fork; else threads


def can_fork() -> bool:
    """Whether this process may fork worker processes: on Linux, unless it is itself a daemonic
    process (a Dask worker's, any multiprocessing daemon: Python refuses to start their children)."""
    return FORK and not mp.current_process().daemon


def _adopt(planner) -> None:
    global _PLANNER
    _PLANNER = planner


def _job(args: tuple):
    return _PLANNER.rollout_job(*args)


class RolloutPool:
    """`map(jobs)`: `planner.rollout_job(*job)` for every job, results in order, in parallel."""

    def __init__(self, planner, workers: int):
        self._planner, self._workers = planner, int(workers)
        self._ex: Executor | None = None
        self._fork = False  # the workers are forked processes (else threads): set with them

    def __enter__(self) -> RolloutPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """End the worker processes (if any were started)."""
        if self._ex is not None:
            self._ex.shutdown(wait=True, cancel_futures=True)
            self._ex = None

    def _executor(self) -> Executor:
        if self._ex is None:
            self._fork = can_fork()
            self._ex = ProcessPoolExecutor(self._workers - 1, mp_context=mp.get_context("fork"),
                                           initializer=_adopt, initargs=(self._planner,)) if self._fork else \
                ThreadPoolExecutor(self._workers - 1)
        return self._ex

    def _submit(self, job: tuple) -> Future:
        ex = self._executor()
        return ex.submit(_job, job) if self._fork else ex.submit(lambda: self._planner.rollout_job(*job))

    def start(self, job: tuple) -> Future | None:
        """Run `job` in a worker from now on, while the caller prepares the rest of its batch (the
        search builds the other lanes' candidates meanwhile); give the handle to `map` as `started`
        with the job first in the batch. None when the pool has no worker process (`map` then runs
        it): worker threads would run the rollout beside the caller's candidate building, which
        shares the planner's caches, and under one GIL they would gain nothing."""
        if self._workers <= 1:
            return None
        self._executor()  # decides whether the workers are processes
        return self._submit(job) if self._fork else None

    def map(self, jobs: list[tuple], started: Future | None = None) -> list:
        """The results of `jobs` in order; `started`: the handle `start` gave for jobs[0]."""
        if started is not None:  # jobs[0] runs in a worker: this process takes jobs[1]
            futures = [self._submit(j) for j in jobs[2:]]
            mine = [self._planner.rollout_job(*jobs[1])] if len(jobs) > 1 else []
            return [started.result()] + mine + [f.result() for f in futures]
        if len(jobs) <= 1 or self._workers <= 1:
            return [self._planner.rollout_job(*j) for j in jobs]
        futures = [self._submit(j) for j in jobs[1:]]
        first = self._planner.rollout_job(*jobs[0])
        return [first] + [f.result() for f in futures]
